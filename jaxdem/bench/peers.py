"""The same scene in an established DEM code: YADE's JCFpm bonded-sphere cylinder under
unconfined compression (``../shared/peers/yade_ucs_jcfpm.py``), and its jaxdem twin.

Both codes start from the same spheres: YADE packs them (``MODE=pack``, not timed) into a
``sample.spheres`` file; jaxdem reads that file, applies the same cylinder cut, bonds the same
pairs (YADE's interaction-radius rule), takes the same platen layers and loads them at the
same strain rate. :func:`run_peer_comparison` runs YADE's compression and jaxdem's (float64 and
float32) one after the other on one pinned core and returns benchmark records.

How JCFpm maps onto jaxdem's parallel bond and point contact (per pair, radii R_i, R_j):

* JCFpm stiffness k_n = 2E R_i R_j/(R_i + R_j), k_s = 0.4 k_n for a bond and for a plain
  contact. jaxdem's bond carries ``bond_share`` × (k_n, k_s) and the point contact of a bonded
  pair ``contact_share`` × (k_n, k_s). They act in parallel, while JCFpm's bond replaces the
  contact as long as it lives, so no split reproduces JCFpm both before and after a bond
  breaks: the shares sum to 1 (a bonded pair in compression has JCFpm's k_n), and the bond's
  0.8 (contact 0.2) was calibrated on the quick cylinder against YADE's E50, peak stress and
  strain at the peak; 1.0/0.0, the exact intact pair, is not taken because it leaves a
  broken pair with no contact at all (docs/design_notes.md).
  A free contact has 0.5 (K_i + K_j) with K_i = E R_i (jaxdem stores per-particle contact
  stiffnesses and means them): k_n exactly for equal radii, at most 14 % above it over the
  radii of the packing.
* tensile strength σ_t: the bond breaks at σ_t A, A = π min(R_i, R_j)² (JCFpm's F_n,max; β = ∞,
  brittle); cohesion c: the bond breaks in shear at c A (JCFpm adds F_n tan φ to it).
* JCFpm has no bending or twisting resistance: jaxdem's bond moments get a vanishing
  stiffness and the moment term of the failure test is off (moment factor 0).
* friction μ = tan φ on every point contact; local (Cundall) damping 0.7 as YADE's
  NewtonIntegrator; density 2630 kg/m³.
* platens: the sphere layers YADE's ``uniaxialTestFeatures`` returns (centres within 2.2 R of
  either end) are moved axially at ± ½ ε̇ L₀ from the first step, every other degree of
  freedom held (YADE 2023.02a's UniaxialStrainer gives the layers their full speed at once:
  its ``initAccelTime`` ramp is not taken, checked on the installed package); L₀ (the
  distance between the first sphere of each layer), the strain and the stress (mean of the
  two layers' axial reactions over π R_cyl²) are measured as the UniaxialStrainer measures
  them (checked: the same layers and L₀ on a packing). The test stops where YADE's recorder
  stops it.
* time step: ``dt_rule='own'`` (default) 0.8 × jaxdem's critical estimate of these springs
  (PFC's min √(m/Σk)); ``'peer'`` YADE's time step, 0.8 × its estimate √2 · min √(m/K_axis),
  larger than jaxdem's (docs/design_notes.md) and accepted up to √2 × jaxdem's estimate, the
  bound jaxdem's ``critical_time_step`` docstring gives as guaranteed stable (it bypasses the
  refusal of a ``dt`` above jaxdem's estimate in ``build_scene``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import platform
import resource
import shutil
import subprocess
import time

import jax
import jax.numpy as jnp
import numpy as np
from scipy.spatial import cKDTree

from jaxdem.common.validation import check_range
from jaxdem.engine.chunks import compiled_chunk
from jaxdem.engine.loop import run
from jaxdem.engine.scene import Scene, build_scene, contact_pairs
from jaxdem.engine.stability import spectral_time_step
from jaxdem.labtests.loading import SPECTRAL_SAFETY, SPECTRAL_SAFETY_MAX
from jaxdem.physics.integrator import critical_time_step, node_stiffness
from jaxdem.physics.materials import Material, Strength
from jaxdem.physics.particles import make_particles, prescribe

SCENE = "yade-ucs-cylinder"
DT_RULES = ("own", "peer", "spectral")  # build_peer_scene's time-step rules
PEER = "yade 2023.02a JCFpm"
SCRIPT_NAME = "yade_ucs_jcfpm.py"


class PeerUnavailable(RuntimeError):
    """YADE is not installed and could not be installed, or its run failed."""


@dataclasses.dataclass(frozen=True)
class UcsSpec:
    """The settings of the YADE script (its ``P``; SI units), shared by both codes.

    ``nperi`` the spheres of YADE's periodic packing (the cylinder is cut from it); the
    default scales the script's 8,800 for the full 38 × 76 mm cylinder with the sample's
    bounding box. ``pack_stress_tol``: the packing's relative stress tolerance (absolute:
    that × SIG0), which the script means to set (its ``relStressTol=1e-3, absStressTol=1e-3 *
    SIG0`` sit inside a comment, so PeriTriaxController keeps its default 3e-5, 0.03 Pa of the
    1 kPa goal, and the pack runs far longer than it needs: docs/design_notes.md); None runs
    the script as it is.
    """

    radius_cyl: float = 19e-3
    height: float = 76e-3
    rmin: float = 0.80e-3
    rmax: float = 1.66e-3
    seed: int = 1
    rho: float = 2630.0
    young: float = 50e9
    kskn: float = 0.4
    tens: float = 30e6
    coh: float = 30e6
    frict: float = 0.5
    intr: float = 1.0
    damp: float = 0.7
    rate: float = 0.5
    dt_safety: float = 0.8
    stop_frac: float = 0.8
    maxsteps: int = 400_000
    rec: int = 200
    nperi: int | None = None
    accel_steps: int = 0
    boundary_factor: float = 2.2
    pack_stress_tol: float | None = None

    def periodic_count(self) -> int:
        """Spheres of YADE's periodic packing for this sample."""
        if self.nperi is not None:
            return int(self.nperi)
        box = (2 * self.radius_cyl) ** 2 * self.height / ((2 * 19e-3) ** 2 * 76e-3)
        return max(200, int(math.ceil(8800 * box * (1.0 if box >= 1 else 1.05))))

    def env(self) -> dict[str, str]:
        """The script's environment overrides for these settings."""
        keys = dict(RADIUS_CYL=self.radius_cyl, HEIGHT=self.height, RMIN=self.rmin,
                    RMAX=self.rmax, SEED=self.seed, RHO=self.rho, YOUNG=self.young,
                    KSKN=self.kskn, TENS=self.tens, COH=self.coh, FRICT=self.frict,
                    INTR=self.intr, DAMP=self.damp, RATE=self.rate, DT_SAFETY=self.dt_safety,
                    STOP_FRAC=self.stop_frac, MAXSTEPS=self.maxsteps, REC=self.rec,
                    NPERI=self.periodic_count())
        return {k: repr(v) if isinstance(v, float) else str(v) for k, v in keys.items()}

    def pack_key(self) -> str:
        """A file-name key of everything the packing depends on."""
        tol = "" if self.pack_stress_tol is None else f"_tol{self.pack_stress_tol:g}"
        return (f"D{2e3 * self.radius_cyl:g}xH{1e3 * self.height:g}mm_r{1e3 * self.rmin:g}-"
                f"{1e3 * self.rmax:g}mm_seed{self.seed}_n{self.periodic_count()}{tol}")


FULL = UcsSpec()
#: the quick variant: a 20 × 40 mm cylinder of the same spheres (about 700 of them)
QUICK = UcsSpec(radius_cyl=10e-3, height=40e-3)


# ---------------------------------------------------------------------------------------------
# YADE side

def parse_result_line(text: str) -> dict:
    """The JSON of the last ``RESULT {json}`` line of a YADE script's output."""
    found = None
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("RESULT "):
            found = s[len("RESULT "):]
    if found is None:
        raise ValueError("no 'RESULT {json}' line in the output")
    return json.loads(found)


def ensure_yade() -> str:
    """Path of the ``yade`` executable.

    Returns:
        The path found on ``PATH``.

    Raises:
        PeerUnavailable: when YADE is not installed (``scripts/install_yade.sh`` in the
            repository installs the Debian package).
    """
    exe = shutil.which("yade")
    if exe is None:
        raise PeerUnavailable("yade is not installed: run scripts/install_yade.sh (the Debian "
                              "package 'yade', 2023.02a)")
    return exe


def default_script() -> pathlib.Path:
    """The shared YADE script: ``$JAXDEM_YADE_SCRIPT``, else ``shared/peers/`` found beside the
    working directory or the checkout this package runs from (``../shared`` of the repository).

    Returns:
        The script's path (which may not exist: :func:`run_yade` then refuses it).
    """
    env = os.environ.get("JAXDEM_YADE_SCRIPT")
    if env:
        return pathlib.Path(env)
    tail = pathlib.Path("shared") / "peers" / SCRIPT_NAME
    for base in (pathlib.Path.cwd(), *pathlib.Path.cwd().parents,
                 *pathlib.Path(__file__).resolve().parents):
        if (base / tail).is_file():
            return base / tail
    return tail


def peer_cache_dir() -> pathlib.Path:
    """Where packings and YADE's outputs are kept: ``$JAXDEM_PEER_CACHE`` or
    ``~/.cache/jaxdem/peers`` (outside the repository)."""
    d = os.environ.get("JAXDEM_PEER_CACHE")
    return pathlib.Path(d) if d else pathlib.Path.home() / ".cache" / "jaxdem" / "peers"


_PACK_WRAPPER = '''# written by jaxdem.bench.peers: the shared YADE script, with the packing's
# stress
# tolerances set
import os as _os
_PTC = PeriTriaxController
_REL = float(_os.environ["JAXDEM_PACK_REL_STRESS_TOL"])


def PeriTriaxController(**kw):
    kw.setdefault("relStressTol", _REL)
    kw.setdefault("absStressTol", _REL * abs(kw["goal"][0]))
    return _PTC(**kw)


_SCRIPT = _os.environ["JAXDEM_PEER_SCRIPT"]
exec(compile(open(_SCRIPT).read(), _SCRIPT, "exec"))
'''


def run_yade(mode: str, spec: UcsSpec, packfile: str | os.PathLike,
             workdir: str | os.PathLike, core: int | None = None, threads: int = 1,
             script: str | os.PathLike | None = None, tag: str = "run",
             timeout: float | None = None) -> dict:
    """Run the YADE script in ``mode`` ('pack', 'ucs', 'elastic', 'profile') with ``spec``'s
    settings, pinned to ``core`` (``taskset -c``), and return its RESULT record (with the
    command and the output's tail under ``_cmd`` and ``_log``)."""
    exe = ensure_yade()
    script = pathlib.Path(script) if script else default_script()
    if not script.is_file():
        raise PeerUnavailable(f"YADE script not found: {script}")
    workdir = pathlib.Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    # YADE runs the system Python: keep this process's virtual environment out of it (IPython
    # puts $VIRTUAL_ENV's site-packages on YADE's path, whose numpy-2 wheels break it)
    env = {k: v for k, v in os.environ.items()
           if k not in ("VIRTUAL_ENV", "VIRTUAL_ENV_PROMPT", "PYTHONPATH", "PYTHONHOME")}
    env.update(spec.env(), MODE=mode, TAG=tag, PACKFILE=str(pathlib.Path(packfile).resolve()),
               OUTDIR=str(workdir / "out"))
    if mode == "pack" and spec.pack_stress_tol is not None:
        # the script as it is, with PeriTriaxController's stress tolerances given
        wrapper = workdir / "pack_with_stress_tol.py"
        wrapper.write_text(_PACK_WRAPPER)
        env.update(JAXDEM_PEER_SCRIPT=str(script),
                   JAXDEM_PACK_REL_STRESS_TOL=repr(float(spec.pack_stress_tol)))
        script = wrapper
    cmd = [exe, f"-j{threads}", "-n", "-x", str(script)]
    if core is not None:
        taskset = shutil.which("taskset")
        if taskset is None:
            raise PeerUnavailable("taskset (util-linux) is needed to pin YADE to a core")
        cmd = [taskset, "-c", str(core)] + cmd
    log = workdir / f"yade_{mode}_{tag}.log"  # written as YADE runs (progress visible)
    with open(log, "w") as fh:
        p = subprocess.run(cmd, cwd=workdir, env=env, stdout=fh, stderr=subprocess.STDOUT,
                           text=True, timeout=timeout)
    out = log.read_text()
    try:
        res = parse_result_line(out)
    except ValueError as e:
        raise PeerUnavailable(f"YADE ({' '.join(cmd)}) exited {p.returncode} without a "
                              f"result:\n{out[-3000:]}") from e
    # names, not this machine's paths: the record is read on other machines
    shown = ["yade", *cmd[1:-1], pathlib.Path(cmd[-1]).name]
    res["_cmd"] = " ".join(f"{k}={v}" for k, v in spec.env().items()) + f" MODE={mode} " + \
        " ".join(shown)
    res["_log"] = out[-3000:]
    return res


def yade_packing(spec: UcsSpec, cache: str | os.PathLike | None = None,
                 core: int | None = None, script: str | os.PathLike | None = None
                 ) -> pathlib.Path:
    """YADE's packing for ``spec`` (``MODE=pack``, one thread, so it is deterministic),
    made once and kept in ``cache``; returns the ``sample.spheres`` path."""
    d = pathlib.Path(cache) if cache else peer_cache_dir()
    path = d / spec.pack_key() / "sample.spheres"
    if not path.is_file():
        run_yade("pack", spec, path, path.parent, core=core, script=script, tag="pack")
        if not path.is_file():
            raise PeerUnavailable(f"YADE's pack run wrote no {path}")
    return path


# ---------------------------------------------------------------------------------------------
# jaxdem side: the same spheres, bonds and platens

def read_spheres(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Centres [n, 3] and radii [n] [m] of a YADE ``SpherePack.save`` text file (``x y z r``
    per line, optionally a clump id; lines starting with '#' are skipped)."""
    rows = []
    for line in pathlib.Path(path).read_text().splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        v = s.split()
        if len(v) < 4:
            raise ValueError(f"{path}: expected 'x y z r' per line, got {line!r}")
        rows.append([float(x) for x in v[:4]])
    if not rows:
        raise ValueError(f"{path}: no spheres")
    a = np.asarray(rows, np.float64)
    if np.any(a[:, 3] <= 0):
        raise ValueError(f"{path}: radii must be > 0")
    return a[:, :3], a[:, 3]


def in_cylinder(position: np.ndarray, radius: np.ndarray, radius_cyl: float,
                height: float) -> np.ndarray:
    """Spheres wholly inside the cylinder of axis z from (0, 0, 0) to (0, 0, H) (YADE's
    ``inCylinder`` predicate with the sphere radius as padding): a mask."""
    z = position[:, 2]
    rho = np.hypot(position[:, 0], position[:, 1])
    return (z >= radius) & (z <= height - radius) & (rho <= radius_cyl - radius)


def bond_pairs(position: np.ndarray, radius: np.ndarray, intr: float = 1.0) -> np.ndarray:
    """Pairs (i < j, sorted) that YADE's ``Ig2_Sphere_Sphere_ScGeom`` with
    ``interactionDetectionFactor = intr`` creates at the bonding step:
    |x_j − x_i|² ≤ (intr (R_i + R_j))²; [m, 2]."""
    tree = cKDTree(position)
    cand = tree.query_pairs(2.0 * intr * float(radius.max()) * (1 + 1e-12),
                            output_type="ndarray")
    if cand.size == 0:
        return np.zeros((0, 2), np.int64)
    d = position[cand[:, 1]] - position[cand[:, 0]]
    d2 = np.einsum("ij,ij->i", d, d)
    keep = (intr * (radius[cand[:, 0]] + radius[cand[:, 1]])) ** 2 - d2 >= 0
    pairs = np.sort(cand[keep], axis=1).astype(np.int64)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def platen_layers(position: np.ndarray, radius: np.ndarray, factor: float = 2.2
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Masks of the bottom and top layers (YADE's ``negPosExtremeIds``): z − f R at or below
    the lowest sphere surface, z + f R at or above the highest."""
    z = position[:, 2]
    lo, hi = float((z - radius).min()), float((z + radius).max())
    return z - factor * radius <= lo, z + factor * radius >= hi


def jcfpm_stiffness(ri: np.ndarray, rj: np.ndarray, young: float, kskn: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """JCFpm's pair stiffnesses k_n = 2E R_i R_j/(R_i + R_j), k_s = (k_s/k_n) k_n [N/m]."""
    kn = 2.0 * young * ri * rj / (ri + rj)
    return kn, kskn * kn


@dataclasses.dataclass(frozen=True)
class PeerScene:
    """A jaxdem scene of the YADE test with what its read-outs need: ``length0`` L₀ (YADE's
    reference-particle distance), ``area`` π R_cyl², ``speed`` of each platen layer,
    ``bottom``/``top`` layer masks, ``keep`` the file's spheres kept by the cut."""

    scene: Scene
    length0: float
    area: float
    speed: float
    bottom: np.ndarray
    top: np.ndarray
    keep: np.ndarray
    dt_rule: str

    @property
    def n_particles(self) -> int:
        return self.scene.n_particles

    @property
    def n_bonds(self) -> int:
        return self.scene.n_bonds


def cylinder_assembly(position: np.ndarray, radius: np.ndarray, spec: UcsSpec
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cut and the bonds of the specimen: (positions, radii, bond pairs, kept mask)."""
    keep = in_cylinder(position, radius, spec.radius_cyl, spec.height)
    if not keep.any():
        raise ValueError("no sphere lies inside the cylinder")
    x, r = position[keep], radius[keep]
    return x, r, bond_pairs(x, r, spec.intr), keep


def build_peer_scene(spheres: str | os.PathLike | tuple[np.ndarray, np.ndarray],
                     spec: UcsSpec = FULL, dtype=jnp.float64, bond_share: float = 0.8,
                     contact_share: float = 0.2, dt_rule: str = "own",
                     peer_dt: float | None = None, bending: float = 1e-9,
                     spectral_safety: float = SPECTRAL_SAFETY) -> PeerScene:
    """The jaxdem twin of the YADE compression test from a ``sample.spheres`` file (or
    (centres, radii)); see the module docstring for the mapping. ``bending`` the bond's
    bending/twist stiffness as a fraction of the parallel bond's (JCFpm has none; a zero
    would make the failure test's rotation 0/0). ``dt_rule`` 'own' (the spec's safety × PFC's
    estimate), 'peer' (``peer_dt``) or 'spectral' (``spectral_safety`` × the spectral limit
    2/ω_max of these springs, :func:`jaxdem.engine.stability.spectral_time_step`)."""
    if dt_rule not in DT_RULES:
        raise ValueError(f"dt_rule must be one of {DT_RULES}, got {dt_rule!r}")
    check_range("bond_share", bond_share, 0.0, math.inf, low_open=True)
    check_range("contact_share", contact_share, 0.0, math.inf)
    check_range("bending", bending, 0.0, 1.0, low_open=True)
    if dt_rule == "peer" and not peer_dt:
        raise ValueError("dt_rule='peer' needs peer_dt [s]")
    pos, rad = read_spheres(spheres) if not isinstance(spheres, tuple) else spheres
    x, r, pairs, keep = cylinder_assembly(np.asarray(pos, float), np.asarray(rad, float), spec)
    if len(pairs) == 0:
        raise ValueError("no bonds: no two spheres touch")
    bottom, top = platen_layers(x, r, spec.boundary_factor)
    # UniaxialStrainer: L0 between the first body of each layer; each end at ½ ε̇ L0
    ib, it = int(np.argmax(bottom)), int(np.argmax(top))
    length0 = float(x[it, 2] - x[ib, 2])
    speed = 0.5 * spec.rate * length0
    area = math.pi * spec.radius_cyl**2
    p = make_particles(x, r, density=spec.rho, dtype=dtype)
    p = prescribe(p, bottom, (0.0, 0.0, speed))
    p = prescribe(p, top, (0.0, 0.0, -speed))
    n = len(r)
    probes = np.zeros((2, n, 3))
    probes[0, top, 2] = 0.5  # ½ (Σ F_z on the top layer − Σ F_z on the bottom one)
    probes[0, bottom, 2] = -0.5
    probes[1, it, 2] = 1.0  # L − L0
    probes[1, ib, 2] = -1.0
    mu = math.tan(spec.frict)
    mat = Material(contact_modulus=spec.young, contact_stiffness_ratio=1.0 / spec.kskn,
                   friction=mu, bond_modulus=spec.young, bond_stiffness_ratio=1.0 / spec.kskn,
                   radius_multiplier=1.0, density=spec.rho, moment_factor=0.0)
    sc = build_scene(p, pairs, material=mat, beta=math.inf,
                     normal_strength=Strength.gaussian(spec.tens, 0.0),
                     shear_strength=Strength.gaussian(spec.coh, 0.0), seed=0, walls=(),
                     damping=spec.damp, ramp_steps=spec.accel_steps,
                     records=("step", "probe_disp", "probe_force", "bond_counts"),
                     record_every=spec.rec, probes=probes, free_contacts=True)
    # per-pair JCFpm stiffnesses in place of the material's (host arrays, then the params)
    i, j = pairs[:, 0], pairs[:, 1]
    kn, ks = jcfpm_stiffness(r[i], r[j], spec.young, spec.kskn)
    bp = sc.params.bonds
    area_b = np.asarray(bp.area, np.float64)
    kn_a, ks_a = bond_share * kn, bond_share * ks
    kn_c, ks_c = contact_share * kn, contact_share * ks
    kbar = kn_a / area_b
    inertia = np.pi * np.minimum(r[i], r[j]) ** 4 / 4.0
    kn_i = bending * kbar * inertia
    ks_j = bending * spec.kskn * kbar * 2.0 * inertia
    d1 = spec.tens * area_b / kn_a  # tensile break at σ_t A
    kself = spec.young * r  # a free pair: ½ (E R_i + E R_j)
    # critical step of these springs, by the rule of jaxdem.engine.scene.build_scene
    kt_b = np.maximum(kn_c + kn_a, ks_c + ks_a)
    kt, kr = node_stiffness(n, i, j, kt_b, kn_i + ks_j + (ks_c + ks_a) * r[i] ** 2,
                            kn_i + ks_j + (ks_c + ks_a) * r[j] ** 2)
    touching = contact_pairs(x, r, 0.0)
    if len(touching):
        keys = set(map(tuple, pairs.tolist()))
        free = np.array([t not in keys for t in map(tuple, touching.tolist())], bool)
        fi, fj = touching[free, 0], touching[free, 1]
        kf = 0.5 * (kself[fi] + kself[fj])
        a, b = node_stiffness(n, fi, fj, kf, spec.kskn * kf * r[fi] ** 2,
                              spec.kskn * kf * r[fj] ** 2)
        kt, kr = kt + a, kr + b
    m = np.asarray(sc.state.particles.mass, np.float64)
    inert = np.asarray(sc.state.particles.inertia, np.float64)
    dt_crit = critical_time_step(m, inert, kt, kr)
    f = lambda v: jnp.asarray(v, dtype)  # noqa: E731
    bp = bp.set(kn_c=f(kn_c), ks_c=f(ks_c), kn_a=f(kn_a), ks_a=f(ks_a), kn_i=f(kn_i),
                ks_j=f(ks_j), d1=f(d1))
    prm = sc.params.set(bonds=bp, kn_self=f(kself), ks_self=f(spec.kskn * kself))
    if dt_rule == "spectral":
        check_range("spectral_safety", spectral_safety, 0.0, SPECTRAL_SAFETY_MAX,
                    low_open=True)
        dt_crit = spectral_time_step(sc.config, prm, sc.state)
        dt = spectral_safety * dt_crit
    else:
        dt = spec.dt_safety * dt_crit if dt_rule == "own" else float(peer_dt)
        if dt > math.sqrt(2.0) * dt_crit:
            raise ValueError(f"dt = {dt!r} s is above √2 × the critical step {dt_crit!r} s, "
                             "the bound that is guaranteed stable")
    prm = prm.set(dt=f(dt))
    info = dict(sc.info, dt=dt, dt_crit=dt_crit, dt_rule=dt_rule, bond_share=bond_share,
                contact_share=contact_share, mapping="JCFpm per-pair stiffness")
    sc = dataclasses.replace(sc, params=prm, dt_crit=dt_crit, info=info)
    return PeerScene(sc, length0, area, speed, bottom, top, keep, dt_rule)


def ucs_curves(ps: PeerScene, rec: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Step, axial strain and stress (compression positive, as the YADE script records them)
    and broken bonds per record."""
    return dict(step=np.asarray(rec["step"], np.int64),
                strain=-rec["probe_disp"][:, 1] / ps.length0,
                stress=rec["probe_force"][:, 0] / ps.area,
                broken=np.asarray(rec["bond_counts"][:, 2], np.int64))


def first_stop(stress: np.ndarray, strain: np.ndarray, broken: np.ndarray, n_bonds: int,
               fraction: float = 0.8) -> tuple[int | None, int]:
    """(the first record where the YADE recorder stops the test, the peak record before it):
    past a peak above 1 MPa, beyond its strain, the stress below ``fraction`` of it and more
    than 1 % of the bonds broken. (None, peak index) if no record qualifies."""
    s = np.asarray(stress, float)
    if s.size == 0:
        return None, 0
    run_max = np.maximum.accumulate(s)
    # index of the first record reaching each running maximum (strictly greater updates)
    new = np.concatenate([[True], s[1:] > run_max[:-1]])
    at = np.maximum.accumulate(np.where(new, np.arange(s.size), 0))
    e = np.asarray(strain, float)
    ok = ((run_max > 1e6) & (e > e[at]) & (s < fraction * run_max)
          & (np.asarray(broken) > 0.01 * n_bonds))
    hit = np.nonzero(ok)[0]
    if hit.size == 0:
        return None, int(at[-1])
    return int(hit[0]), int(at[hit[0]])


def secant_modulus(strain: np.ndarray, stress: np.ndarray, k_peak: int) -> float:
    """E50 as the YADE script computes it: 0.3 σ_peak over the strain between 20 % and 50 % of
    the peak on the pre-peak branch [Pa]."""
    s, e = np.asarray(stress[:k_peak + 1]), np.asarray(strain[:k_peak + 1])
    if s.size < 2:
        return math.nan
    e1 = np.interp(0.2 * s[-1], s, e)
    e2 = np.interp(0.5 * s[-1], s, e)
    return float(0.3 * s[-1] / (e2 - e1)) if e2 > e1 else math.nan


def _cpu_probe() -> tuple[float, float, float]:
    """(wall s, this process's CPU s, busy CPU s of the whole machine)."""
    with open("/proc/stat") as fh:
        v = [int(x) for x in fh.readline().split()[1:]]
    busy = (sum(v[:8]) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return time.time(), ru.ru_utime + ru.ru_stime, busy


def _other_load(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    """Cores kept busy by other processes between two probes."""
    wall = max(b[0] - a[0], 1e-9)
    return max(0.0, ((b[2] - a[2]) - (b[1] - a[1])) / wall)


def run_jaxdem_ucs(ps: PeerScene, spec: UcsSpec, chunk_records: int = 10) -> dict:
    """Run the jaxdem twin to YADE's stop and return its figures (the throughput over the
    whole run's stepping time, compilation apart; the time to the peak as the steps to the
    peak at that mean step time; ``cpu_s`` this process's CPU time over the run, which on a
    loaded machine gives ``particle_steps_per_cpu_s``)."""
    sc = ps.scene
    n_bonds = sc.n_bonds

    def stop(rec: dict) -> bool:
        c = ucs_curves(ps, rec)
        return first_stop(c["stress"], c["strain"], c["broken"], n_bonds, spec.stop_frac)[0] \
            is not None

    # compile first, so that the CPU time measured over the run is the stepping's
    _, compile_s = compiled_chunk(sc.config, chunk_records, sc.params, sc.state)
    c0 = _cpu_probe()
    # a peer time step may exceed the estimate (up to √2 of it, checked in build_peer_scene)
    res = run(sc, spec.maxsteps, stop=stop, chunk_records=chunk_records, check_dt=False)
    c1 = _cpu_probe()
    cpu_s = c1[1] - c0[1]
    c = ucs_curves(ps, res.records)
    k_stop, k_peak = first_stop(c["stress"], c["strain"], c["broken"], n_bonds, spec.stop_frac)
    step_s = res.wall_time_s / max(res.steps, 1)
    steps_to_peak = int(c["step"][k_peak])
    last = k_stop if k_stop is not None else len(c["step"]) - 1
    return dict(steps=res.steps, wall_s=res.wall_time_s, compile_s=compile_s + res.compile_s,
                step_ms=1e3 * step_s, cpu_s=cpu_s,
                particle_steps_per_s=sc.n_particles * res.steps / res.wall_time_s,
                particle_steps_per_cpu_s=sc.n_particles * res.steps / max(cpu_s, 1e-9),
                bond_steps_per_s=n_bonds * res.steps / res.wall_time_s,
                peak_stress_pa=float(c["stress"][k_peak]),
                strain_at_peak=float(c["strain"][k_peak]), steps_to_peak=steps_to_peak,
                time_to_peak_s=steps_to_peak * step_s,
                e50_pa=secant_modulus(c["strain"], c["stress"], k_peak),
                stopped_by_criterion=k_stop is not None,
                steps_to_stop=int(c["step"][last]), broken_at_stop=int(c["broken"][last]),
                dt_s=float(sc.params.dt), dt_crit_s=float(sc.dt_crit),
                free_contacts=0 if res.state.free is None else int(res.state.free.count),
                neighbor_builds=(0 if res.state.free is None
                                 else int(res.state.free.n_builds)),
                other_load_cores=_other_load(c0, c1),
                cpu_self_per_wall=(c1[1] - c0[1]) / max(c1[0] - c0[0], 1e-9))


# ---------------------------------------------------------------------------------------------
# the comparison

def _pin_process(core: int) -> None:
    """Confine every thread of this process (XLA's pool included, even when it already
    runs) and the threads it starts later to ``core``."""
    cores = {core}
    try:
        tids = [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        tids = [0]
    for t in tids:
        try:
            os.sched_setaffinity(t, cores)
        except OSError:
            pass
    os.sched_setaffinity(0, cores)


def _machine() -> str:
    return (f"{platform.machine()} {platform.processor() or 'cpu'}, {os.cpu_count()} cores, "
            f"{jax.devices()[0].device_kind}")


def run_peer_comparison(quick: bool = False, core: int | None = None,
                        script: str | os.PathLike | None = None,
                        cache: str | os.PathLike | None = None,
                        dtypes: tuple = (jnp.float64, jnp.float32), dt_rule: str = "own",
                        dt_rules: tuple[str, ...] | None = None,
                        spectral_safety: float = SPECTRAL_SAFETY,
                        own_safety: float | None = None,
                        bond_share: float = 0.8, contact_share: float = 0.2,
                        pack_stress_tol: float | None = None,
                        json_path: str | None = None) -> list[dict]:
    """YADE's JCFpm compression and jaxdem's twin (float64 and float32) one after the other
    on one pinned ``core`` (default: the first this process may use), in this process run;
    every thread of this process stays pinned to that core afterwards.

    ``quick`` uses the 20 × 40 mm cylinder (:data:`QUICK`) instead of the 38 × 76 mm one.
    YADE's packing is made once (not timed) and cached (:func:`peer_cache_dir`);
    ``pack_stress_tol`` see :class:`UcsSpec` (1e-3 stops the packing where the script means
    it to stop; None, the default, runs the script as it is, which can take hours). Returns one
    record per dtype: jaxdem's figures, YADE's under ``peer_*`` and their ratios
    ``dt_rules`` runs jaxdem once per time-step rule (:func:`build_peer_scene`) against the
    one YADE run (default: ``dt_rule`` alone), the spectral one at ``spectral_safety`` and
    PFC's ('own') at ``own_safety`` (default: the spec's 0.8).
    (``speedup``: particle-steps/s over YADE's; ``time_to_peak_speedup``: YADE's time to
    the peak over jaxdem's; ``peak_stress_ratio``: jaxdem's peak over YADE's).
    """
    spec = dataclasses.replace(QUICK if quick else FULL, pack_stress_tol=pack_stress_tol)
    # jaxdem's own settings: YADE keeps the spec's safety factor and step limit
    jspec = spec if own_safety is None else dataclasses.replace(
        spec, dt_safety=own_safety,
        maxsteps=int(math.ceil(spec.maxsteps * max(1.0, spec.dt_safety / own_safety))))
    if core is None:
        core = min(os.sched_getaffinity(0))
    _pin_process(core)
    load0 = os.getloadavg()
    packfile = yade_packing(spec, cache, core=core, script=script)
    work = packfile.parent
    t0 = time.perf_counter()
    peer = run_yade("ucs", spec, packfile, work, core=core, threads=1, script=script,
                    tag="ucs")
    peer_wall = time.perf_counter() - t0
    peer_steps_to_peak = int(peer["iter_at_peak"]) - 1  # O.iter counts the bonding step
    peer_time_to_peak = peer["wall_s"] * peer_steps_to_peak / peer["steps"]
    out = []
    rules = dt_rules or (dt_rule,)
    for dtype, rule in ((d, r) for r in rules for d in dtypes):
        ps = build_peer_scene(packfile, jspec, dtype=dtype, bond_share=bond_share,
                              contact_share=contact_share, dt_rule=rule,
                              spectral_safety=spectral_safety,
                              peer_dt=peer["dt"])
        res = run_jaxdem_ucs(ps, jspec)
        rec = dict(
            scene=SCENE, dim=3, dtype=jnp.dtype(dtype).name, beta=math.inf, batch=1,
            quick=quick, n_particles=ps.n_particles, n_bonds=ps.n_bonds,
            steps=res["steps"], seconds=res["wall_s"], steps_per_s=res["steps"] / res["wall_s"],
            particle_steps_per_s=res["particle_steps_per_s"],
            particle_steps_per_s_median=res["particle_steps_per_s"],
            bond_steps_per_s=res["bond_steps_per_s"], compile_s=res["compile_s"],
            free_contacts=res["free_contacts"], neighbor_builds=res["neighbor_builds"],
            step_ms=res["step_ms"], dt_s=res["dt_s"], dt_rule=rule,
            dt_crit_s=res["dt_crit_s"], steps_to_peak=res["steps_to_peak"],
            time_to_peak_s=res["time_to_peak_s"], peak_stress_pa=res["peak_stress_pa"],
            strain_at_peak=res["strain_at_peak"], e50_pa=res["e50_pa"],
            stopped_by_criterion=res["stopped_by_criterion"],
            broken_at_stop=res["broken_at_stop"], bond_share=bond_share,
            contact_share=contact_share,
            peer=PEER, peer_particle_steps_per_s=peer["particle_steps_per_s"],
            peer_n_particles=peer["N"], peer_n_bonds=peer["bonds0"], peer_steps=peer["steps"],
            peer_wall_s=peer["wall_s"], peer_step_ms=peer["step_ms"], peer_dt_s=peer["dt"],
            peer_steps_to_peak=peer_steps_to_peak, peer_time_to_peak_s=peer_time_to_peak,
            peer_peak_stress_pa=1e6 * peer["peak_MPa"], peer_strain_at_peak=peer["strain_at_peak"],
            peer_e50_pa=(1e9 * peer["E50_GPa"] if peer.get("E50_GPa") else math.nan),
            peer_stopped_by_criterion=peer["stopped_by_criterion"],
            peer_broken_at_stop=peer["broken_bonds_exact"], peer_threads=peer["threads"],
            peer_other_load_cores=peer.get("other_load_cores"),
            peer_process_wall_s=peer_wall, peer_command=peer["_cmd"],
            cpu_s=res["cpu_s"], particle_steps_per_cpu_s=res["particle_steps_per_cpu_s"],
            cpu_self_per_wall=res["cpu_self_per_wall"],
            peer_cpu_s=peer.get("cpu_self_s"), peer_cpu_self_per_wall=peer.get("cpu_self_per_wall"),
            peer_particle_steps_per_cpu_s=(peer["N"] * peer["steps"] / peer["cpu_self_s"]
                                           if peer.get("cpu_self_s") else math.nan),
            speedup=res["particle_steps_per_s"] / peer["particle_steps_per_s"],
            speedup_cpu=(res["particle_steps_per_cpu_s"] * peer["cpu_self_s"]
                         / (peer["N"] * peer["steps"]) if peer.get("cpu_self_s") else math.nan),
            time_to_peak_speedup=peer_time_to_peak / res["time_to_peak_s"],
            peak_stress_ratio=res["peak_stress_pa"] / (1e6 * peer["peak_MPa"]),
            other_load_cores=res["other_load_cores"], core=core,
            loadavg_start=list(load0), loadavg_end=list(os.getloadavg()),
            machine=_machine(), packfile=f"{packfile.parent.name}/{packfile.name}",
            pack_stress_tol=pack_stress_tol)
        out.append(rec)
        print(f"{SCENE} {rec['dtype']:8s} dt {rule} {rec['dt_s']:.4g} s "
              f"n={rec['n_particles']} bonds={rec['n_bonds']} "
              f"jaxdem {rec['particle_steps_per_s']:.3e} p-steps/s, peak "
              f"{rec['peak_stress_pa'] / 1e6:.1f} MPa at step {rec['steps_to_peak']} "
              f"({rec['time_to_peak_s']:.1f} s) | yade {rec['peer_particle_steps_per_s']:.3e}"
              f" p-steps/s, peak {rec['peer_peak_stress_pa'] / 1e6:.1f} MPa at step "
              f"{peer_steps_to_peak} ({peer_time_to_peak:.1f} s) | speedup "
              f"{rec['speedup']:.2f}x, time-to-peak {rec['time_to_peak_speedup']:.2f}x",
              flush=True)
    if json_path:
        tmp = json_path + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(out, fh, indent=1, default=float)
        os.replace(tmp, json_path)
    return out
