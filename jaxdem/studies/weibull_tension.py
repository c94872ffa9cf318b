"""The Weibull direct-tension size series of the thesis' Section 3.7.3, width × sample, as one
xarray Dataset.

The thesis makes one rectangular parent assembly (200 × 400 mm), gives its bonds normal
strengths drawn from Weibull's law (Eq. 29: σ̄_c = σ̄ [−ln(1 − α)]^(1/m), σ̄ = 110 MPa,
m = 1.5), crops test samples of aspect H/W = 2 and several widths (40–180 mm) out of it at
random locations and pulls each in direct tension with β → ∞ and Table 2.1's
micro-parameters; the UTS shows no statistically significant size effect. Here:

* the parent is a 2D rectangle made by the genesis (:func:`jaxdem.specimens.genesis
  .make_assembly`), taken from the shipped specimens when one of its size and seed ships
  (``rect2d_60x120mm_seed0.nc``), else from a folder cache (:func:`cached_parent`);
* a member is (width W, sample k); its window W × 2W is placed uniformly where it fits in
  the parent (:func:`jaxdem.specimens.assembly.random_crop`: the particles whose centres lie
  in the window, the bonds between them, the positions and so the contacts' locked-in
  overlaps as the genesis left them), its lower corner recorded as the sample's origin;
* σ̄_c is drawn per bond of each sample from Eq. 29 (the thesis draws the normal strength
  only; τ̄_c keeps Table 2.2's 320 ± 32 MPa for β = ∞, set high so that bonds break in
  tension); the crop position and the draws come from seeds derived from (seed, W, k)
  (:func:`sample_seeds`), so a series is reproducible member by member;
* each sample is pulled by its grips (:class:`jaxdem.labtests.uniaxial.Uniaxial`, MODEL.md
  §14.3, :func:`jaxdem.labtests.uniaxial.default_loading`); the samples of one width are
  padded to one size (:func:`jaxdem.specimens.disks.pad`) and run as one batched program
  (:func:`jaxdem.labtests.runner.run_tests`), every finished member written at once,
  atomically, to ``OUT.parts/`` and skipped when the series is run again
  (:func:`jaxdem.studies.maps.saved_members`, :func:`jaxdem.studies.maps.interruptible`);
* the size effect is tested two ways (:func:`size_effect_test`): the slope of the
  least-squares line log UTS = a + b log W over all samples, with its 95 % confidence
  interval and the p-value of b = 0, and a one-way ANOVA of UTS across the widths.

Whether the thesis' samples inherit the parent's bond strengths or draw their own is not
stated; drawing per sample keeps the samples independent (overlapping crops would otherwise
share bonds and strengths), which the two tests assume, and gives every sample's bonds the
same law either way.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Iterable

import numpy as np

from jaxdem.common.compiled import release_compiled_programs
from jaxdem.common.netcdf import write_netcdf
from jaxdem.common.provenance import provenance
from jaxdem.common.validation import check_range
from jaxdem.engine.loop import union_spec
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.runner import run_tests, stage_scene
from jaxdem.labtests.setup import Setup, thesis_strengths
from jaxdem.labtests.uniaxial import Uniaxial, default_loading
from jaxdem.physics.materials import Strength
from jaxdem.specimens.assembly import Assembly, load, random_crop, save
from jaxdem.specimens.disks import pad
from jaxdem.specimens.genesis import make_assembly
from jaxdem.specimens.shipped import shipped_dir
from jaxdem.studies.maps import (
    _load,
    _part,
    _readable,
    default_batch_size,
    interruptible,
    padded_records,
    saved_members,
    scalar_records,
    settings,
)

#: Section 3.7.3: the parent assembly [m], Eq. 29's scale σ̄ [Pa] and shape m, H/W.
THESIS_PARENT = (0.2, 0.4)
THESIS_SCALE = 110e6
THESIS_SHAPE = 1.5
ASPECT = 2.0
#: the widths of Fig. 3.57 [m]: 40–180 mm (the thesis does not list its steps; 20 mm here).
THESIS_WIDTHS = tuple(w * 1e-3 for w in range(40, 181, 20))
#: a window keeps this far [m] inside the parent's nominal sides (one largest diameter of
#: the genesis' default radii, 0.8–1.66 mm): the parent's particles lie within its box.
MARGIN = 2 * 1.66e-3
SETTINGS_ATTR = "sweep_settings"


@dataclasses.dataclass(frozen=True)
class WeibullMember:
    """One sample of the series: ``width`` W [m] (height 2W) and ``sample`` k (0, 1, …)."""

    width: float
    sample: int

    @property
    def key(self) -> str:
        return f"W{round(self.width * 1e3, 3):g}mm_sample{self.sample}"


def plan(widths: Iterable[float], samples: int) -> list[WeibullMember]:
    """The members of a series, every value checked before any compute.

    Args:
        widths: sample widths W [m], each in [0.01, 10], distinct.
        samples: samples per width, in [1, 10000].

    Returns:
        The members, width by width (ascending), sample by sample.
    """
    widths = [float(w) for w in widths]
    for w in widths:
        check_range("width [m]", w, 0.01, 10.0)
    check_range("samples", samples, 1, 10_000)
    if not widths:
        raise ValueError("a series needs at least one width")
    if len(set(widths)) != len(widths):
        raise ValueError(f"widths must be distinct, got {widths}")
    return [WeibullMember(w, k) for w in sorted(widths) for k in range(int(samples))]


def window_problem(parent_size: tuple[float, float], width: float) -> str | None:
    """Why a W × 2W window would not fit the parent (``MARGIN`` inside its sides), or None.

    Args:
        parent_size: the parent's nominal (width, height) [m].
        width: the sample width W [m].

    Returns:
        A sentence in mm, or None.
    """
    pw, ph = parent_size
    if width + MARGIN > pw or ASPECT * width + MARGIN > ph:
        most = min(pw, (ph - MARGIN) / ASPECT + MARGIN) - MARGIN
        return (f"a {width * 1e3:g} x {ASPECT * width * 1e3:g} mm sample does not fit in the "
                f"{pw * 1e3:g} x {ph * 1e3:g} mm parent (widths up to {most * 1e3:.4g} mm, "
                f"{MARGIN * 1e3:g} mm inside its sides)")
    return None


def sample_seeds(seed: int, member: WeibullMember) -> tuple[int, int]:
    """The seeds of a member's crop position and of its bond-strength draws.

    Args:
        seed: the series' seed.
        member: the member.

    Returns:
        (crop seed, strength seed), each in [0, 2³¹ − 1], from one
        ``numpy.random.SeedSequence`` of (seed, W in µm, k): independent streams per member,
        the same on every run.
    """
    check_range("seed", seed, 0, 2**31 - 1)
    words = np.random.SeedSequence([int(seed), round(member.width * 1e6),
                                    int(member.sample)]).generate_state(2)
    return int(words[0] & 0x7FFFFFFF), int(words[1] & 0x7FFFFFFF)


def parent_file(directory: str | os.PathLike, width: float, height: float, seed: int) -> str:
    """Where the parent rectangle of (W, H, seed) is kept: ``rect2d_<W>x<H>mm_seed<k>.nc``
    (the shipped specimens' names)."""
    name = f"rect2d_{round(width * 1e3, 3):g}x{round(height * 1e3, 3):g}mm_seed{seed}.nc"
    return os.path.join(os.fspath(directory), name)


def cached_parent(directory: str | os.PathLike, width: float, height: float, seed: int,
                  progress: bool = False, **genesis) -> Assembly:
    """The parent rectangle W × H of ``seed``: the shipped one of that name, else the one in
    ``directory``, else made by the genesis in the box [0, W] × [0, H] and saved there
    atomically.

    Args:
        directory: the folder of made parents (created when one is made).
        width: W [m] along x.
        height: H [m] along y.
        seed: the packing seed.
        progress: show the genesis' progress.
        **genesis: further keywords of :func:`jaxdem.specimens.genesis.make_assembly`
            (a shipped parent is used only without them).

    Returns:
        The parent assembly (``info['file']``: the file it was read from or saved to).
    """
    check_range("parent width [m]", width, 0.0, 100.0, low_open=True)
    check_range("parent height [m]", height, 0.0, 100.0, low_open=True)
    path = parent_file(shipped_dir(), width, height, seed)
    if genesis or not os.path.exists(path):
        path = parent_file(directory, width, height, seed)
    if os.path.exists(path):
        a = load(path)
    else:
        os.makedirs(os.fspath(directory), exist_ok=True)
        a = make_assembly((width, height), seed=seed, progress=progress, **genesis)
        save(a, path)
    a.info["file"] = os.path.basename(path)
    return a


def crop(parent: Assembly, member: WeibullMember, seed: int) -> Assembly:
    """The member's sample: the parent's particles whose centres lie in a W × 2W window
    placed uniformly where it fits in the parent's bounds, with the bonds between them.

    Args:
        parent: the parent assembly (2D).
        member: the member (W, k).
        seed: the series' seed (:func:`sample_seeds`).

    Returns:
        The sample (``info``: ``lo``, ``hi`` the window's corners [m], ``crop_seed``).
    """
    if parent.dim != 2:
        raise ValueError(f"the Weibull series crops 2D samples; the parent is {parent.dim}D")
    crop_seed, _ = sample_seeds(seed, member)
    return random_crop(parent, (member.width, ASPECT * member.width), crop_seed)


def strengths(scale: float = THESIS_SCALE, shape: float = THESIS_SHAPE
              ) -> tuple[Strength, Strength]:
    """The (normal, shear) bond strength laws of the series.

    Args:
        scale: Eq. 29's scale σ̄ [Pa] (thesis 110 MPa).
        shape: Eq. 29's shape m (thesis 1.5).

    Returns:
        (Weibull σ̄_c of Eq. 29, Table 2.2's Gaussian τ̄_c = 320 ± 32 MPa for β = ∞).
    """
    check_range("weibull scale [Pa]", scale, 0.0, 1e12, low_open=True)
    check_range("weibull shape", shape, 0.0, 1e3, low_open=True)
    return Strength.weibull(scale, shape), thesis_strengths(math.inf, 2)[1]


def series_settings(loading: Loading, parent: Assembly, scale: float, shape: float,
                    seed: int) -> dict:
    """Every setting that defines a member's run besides its key: the Brazilian map's
    (:func:`jaxdem.studies.maps.settings`: dim 2, the genesis, every loading knob), the test,
    the parent (file, particle and bond counts), Eq. 29's scale and shape, the aspect and the
    series' seed.

    Returns:
        A JSON-able dict.
    """
    out = settings(2, loading, "genesis")
    out.update(test="weibull-tension", parent=str(parent.info.get("file", "")),
               parent_particles=parent.n_particles, parent_bonds=parent.n_bonds,
               weibull_scale_pa=float(scale), weibull_shape=float(shape), aspect=ASPECT,
               seed=int(seed))
    return out


def member_setups(parent: Assembly, members: list[WeibullMember], loading: Loading,
                  scale: float, shape: float, seed: int
                  ) -> tuple[list[Setup], list[Assembly], object]:
    """The set-ups of one width's members, padded to one size, each at its own time step.

    Args:
        parent: the parent assembly.
        members: members of one width.
        loading: the loading.
        scale: Eq. 29's σ̄ [Pa].
        shape: Eq. 29's m.
        seed: the series' seed.

    Returns:
        (set-ups, the unpadded samples, the neighbor setting shared by the batch): β = ∞, the
        strength seed of :func:`sample_seeds`, each sample's own time step (that of the
        sample alone: the padding's ghosts are left out of it).
    """
    if len({m.width for m in members}) != 1:
        raise ValueError("member_setups: give the members of one width")
    laws = strengths(scale, shape)
    samples = [crop(parent, m, seed) for m in members]
    n_max = max(a.n_particles for a in samples)
    m_max = max(a.n_bonds for a in samples)
    ragged = len({(a.n_particles, a.n_bonds) for a in samples}) > 1
    n_pad = n_max + (2 if ragged else 0)
    padded = [pad(a, n_pad, m_max) if ragged else (a, 0, 0) for a in samples]
    test = Uniaxial("tension")
    probes = [stage_scene(test, Setup(p, strengths=laws, loading=loading, ghosts=gh,
                                      padded_bonds=ex))[0] for p, gh, ex in padded]
    # each sample's own time step (the batch's ghosts left out: that of the sample alone)
    spec = None if probes[0].config.neighbors is None else union_spec(
        [sc.config.neighbors for sc in probes])
    setups = [Setup(p, beta=math.inf, strengths=laws, seed=sample_seeds(seed, m)[1],
                    loading=loading, dt=float(sc.params.dt), ghosts=gh, padded_bonds=ex)
              for m, (p, gh, ex), sc in zip(members, padded, probes, strict=True)]
    return setups, samples, spec


def run_members(members: list[WeibullMember], parent: Assembly, loading: Loading,
                scale: float, shape: float, seed: int, batch_size: int,
                progress: bool = False, devices: int = 1, on_done=None,
                series: list[WeibullMember] | None = None) -> list:
    """Run members width by width, each width's samples as padded batches of at most
    ``batch_size`` (one compiled program per width).

    Padding is that of every member of the width in ``series`` (default the members
    themselves) and each sample runs at its own time step, so a member resumed alone runs as
    it would have in the whole series.

    Args:
        members: the members to run.
        parent: the parent assembly.
        loading: the loading (:func:`jaxdem.labtests.uniaxial.default_loading` 'tension').
        scale: Eq. 29's σ̄ [Pa].
        shape: Eq. 29's m.
        seed: the series' seed.
        batch_size: members per batched call.
        progress: show the runs' progress.
        devices: shard each batch over this many local devices.
        on_done: ``on_done(member, dataset)`` as each batch finishes.
        series: all members of the series (a superset of ``members``).

    Returns:
        The members' result Datasets, in order, each with the attributes ``origin_m`` (the
        window's lower corner [m], JSON), ``window_m`` (its W and H), ``crop_seed`` and the
        settings as the JSON attribute ``sweep_settings``.
    """
    stamp = json.dumps(series_settings(loading, parent, scale, shape, seed))
    series = list(members) if series is None else list(series)
    out: dict[WeibullMember, object] = {}
    for w in sorted({m.width for m in members}):
        release_compiled_programs()  # the last width's programs (other shapes) are not needed
        width = sorted({m for m in series + list(members) if m.width == w},
                       key=lambda m: m.sample)
        setups, samples, spec = member_setups(parent, width, loading, scale, shape, seed)
        run = [k for k, m in enumerate(width) if m in members]
        group = [width[k] for k in run]

        def done(k: int, ds, group=group, run=run, samples=samples, setups=setups) -> None:
            a, s = samples[run[k]], setups[run[k]]
            ds.attrs.update(origin_m=json.dumps([float(v) for v in a.info["lo"]]),
                            window_m=json.dumps([group[k].width, ASPECT * group[k].width]),
                            crop_seed=int(a.info["crop_seed"]),
                            padded_particles=s.specimen.n_particles,
                            padded_bonds=s.specimen.n_bonds)
            ds.attrs[SETTINGS_ATTR] = stamp
            out[group[k]] = ds
            if on_done is not None:
                on_done(group[k], ds)

        run_tests(Uniaxial("tension"), [setups[k] for k in run], progress=progress,
                  devices=devices, neighbors=spec, batch_size=batch_size, on_done=done)
    return [out[m] for m in members]


VARIABLES = ("step", "axial_stress", "axial_strain", "n_broken")
ATTRIBUTES = ("peak_stress_pa", "origin_m", "stopped_by", "steps")


def _member_readable(path: str) -> tuple[bool, object]:
    return _readable(path, VARIABLES, ATTRIBUTES)


def sweep(members: list[WeibullMember], out: str, parent: Assembly,
          scale: float = THESIS_SCALE, shape: float = THESIS_SHAPE, seed: int = 0,
          loading: Loading | None = None, batch_size: int | None = None,
          progress: bool = False, devices: int | None = None):
    """Run the series and write it to ``out`` (netCDF); returns its Dataset (:func:`combine`).

    Widths run smallest first, each in batches of ``batch_size`` (default
    :func:`jaxdem.studies.maps.default_batch_size`) sharded over ``devices`` local devices
    (default all). Resume, refusal of parts of other settings (:func:`series_settings`),
    reruns of unreadable parts and interruption are the Brazilian map's
    (:func:`jaxdem.studies.maps.sweep`).

    Args:
        members: :func:`plan`'s members.
        out: the dataset file.
        parent: the parent assembly (:func:`cached_parent`).
        scale: Eq. 29's σ̄ [Pa].
        shape: Eq. 29's m.
        seed: the series' seed (crop positions and strength draws, :func:`sample_seeds`).
        loading: default :func:`jaxdem.labtests.uniaxial.default_loading` ('tension').
        batch_size: members per batched call.
        progress: show progress.
        devices: local devices a batch is sharded over.

    Returns:
        The series' Dataset.

    Raises:
        ValueError: bad arguments, a window that does not fit the parent, or saved members
            of other settings (before any compute).
        jaxdem.studies.maps.SweepInterrupted: on Ctrl-C or SIGTERM.
    """
    if batch_size is not None:
        check_range("batch_size", batch_size, 1, 100_000)
    if not members:
        raise ValueError("sweep: give at least one member (plan)")
    strengths(scale, shape)
    lo, hi = parent.bounds()
    for w in sorted({m.width for m in members}):
        if np.any(np.array([w, ASPECT * w]) > hi - lo):
            raise ValueError(f"width [m] {w:g}: the {w:g} x {ASPECT * w:g} m window does not "
                             f"fit in the parent's {(hi - lo).tolist()} m")
    loading = default_loading("tension") if loading is None else loading
    want = json.loads(json.dumps(series_settings(loading, parent, scale, shape, seed)))
    parts = out + ".parts"
    return interruptible(lambda: _sweep(members, out, parts, want, parent, scale, shape, seed,
                                        loading, batch_size, progress, devices),
                         members, out, parts)


def _sweep(members, out, parts, want, parent, scale, shape, seed, loading, batch_size,
           progress, devices):
    import jax

    done = saved_members(members, out, parts, want, readable=_member_readable)
    todo = [m for m in members if m not in done]
    t0 = time.perf_counter()
    for w in sorted({m.width for m in todo}):
        run_members([m for m in todo if m.width == w], parent, loading, scale, shape, seed,
                    default_batch_size() if batch_size is None else batch_size, progress,
                    jax.local_device_count() if devices is None else devices,
                    on_done=lambda m, ds: write_netcdf(ds, _part(parts, m)), series=members)
    ds = combine([_load(_part(parts, m)) for m in members], members)
    ds.attrs.update(wall_time_s=time.perf_counter() - t0, members_run=len(todo),
                    members_resumed=len(done), weibull_scale_pa=float(scale),
                    weibull_shape=float(shape), seed=int(seed),
                    parent=str(parent.info.get("file", "")),
                    parent_particles=parent.n_particles, parent_bonds=parent.n_bonds,
                    parent_size_m=repr((parent.bounds()[1] - parent.bounds()[0]).tolist()),
                    **{SETTINGS_ATTR: json.dumps(want)})
    write_netcdf(ds, out)
    return ds


def size_effect_test(widths: np.ndarray, uts: np.ndarray, level: float = 0.05) -> dict:
    """Whether the UTS depends on the sample width: a log–log regression and a one-way ANOVA.

    Args:
        widths: W [m] of each sample (one value per sample).
        uts: the samples' UTS [Pa] (NaN entries are left out).
        level: the significance level of both tests.

    Returns:
        ``slope`` b of log UTS = a + b log W (least squares over the samples,
        ``scipy.stats.linregress``), ``slope_ci95_low``/``high`` b ± t₀.₉₇₅(n − 2)·s_b,
        ``slope_p`` the two-sided p-value of b = 0, ``anova_f`` and ``anova_p`` of the
        one-way ANOVA across widths (``scipy.stats.f_oneway``), ``n_samples``, and
        ``size_effect`` 'significant' when either p is below ``level``, else 'not
        significant' (NaN and 'undetermined' where a test lacks samples: the regression needs
        three samples over two widths, the ANOVA two samples at two widths or more).
    """
    from scipy import stats

    check_range("level", level, 0.0, 1.0, low_open=True, high_open=True)
    w = np.asarray(widths, float).reshape(-1)
    s = np.asarray(uts, float).reshape(-1)
    if w.shape != s.shape:
        raise ValueError(f"widths and uts must have one value per sample, got {w.shape} and "
                         f"{s.shape}")
    ok = np.isfinite(s) & np.isfinite(w) & (s > 0) & (w > 0)
    w, s = w[ok], s[ok]
    out = dict(n_samples=int(len(s)), slope=math.nan, slope_stderr=math.nan,
               slope_ci95_low=math.nan, slope_ci95_high=math.nan, slope_p=math.nan,
               anova_f=math.nan, anova_p=math.nan, level=float(level))
    if len(s) >= 3 and len(np.unique(w)) >= 2:
        r = stats.linregress(np.log(w), np.log(s))
        t = stats.t.ppf(0.975, len(s) - 2)
        out.update(slope=float(r.slope), slope_stderr=float(r.stderr),
                   slope_ci95_low=float(r.slope - t * r.stderr),
                   slope_ci95_high=float(r.slope + t * r.stderr), slope_p=float(r.pvalue))
    groups = [s[w == v] for v in np.unique(w)]
    groups = [g for g in groups if len(g) >= 1]
    if len(groups) >= 2 and sum(len(g) for g in groups) > len(groups):
        f, p = stats.f_oneway(*groups)
        out.update(anova_f=float(f), anova_p=float(p))
    ps = [p for p in (out["slope_p"], out["anova_p"]) if math.isfinite(p)]
    out["size_effect"] = ("undetermined" if not ps else
                          "significant" if min(ps) < level else "not significant")
    return out


# member attribute -> (variable, units, long name)
SCALARS = {
    "peak_stress_pa": ("uts", "Pa", "unconfined tensile strength: the peak axial tensile "
                                    "stress P/(W t), t = 1 m"),
    "strain_at_peak": ("strain_at_peak", "1", "axial strain at the peak"),
    "young_modulus_pa": ("young_modulus", "Pa", "Young's modulus of the pre-peak curve"),
    "n_particles": ("n_particles", "1", "particles of the sample"),
    "n_bonds": ("n_bonds", "1", "bonds of the sample"),
    "n_broken_at_peak": ("n_broken_at_peak", "1", "N_b at the peak"),
    "width_m": ("measured_width", "m", "width of the sample's particles' bounding box"),
    "height_m": ("measured_height", "m", "height of the sample's particles' bounding box"),
    "crop_seed": ("crop_seed", "1", "seed of the window's position"),
    "seed": ("strength_seed", "1", "seed of the sample's bond-strength draws"),
    "steps": ("steps", "1", "steps run"),
    "dt_s": ("dt", "s", "the member's own time step"),
    "stepping_time_s": ("stepping_time", "s", "stepping time of the member's batch"),
}
HISTORIES = ("axial_stress", "axial_strain", "n_broken")


def combine(datasets: list, members: list[WeibullMember]):
    """One Dataset for the series: dimensions ``width``, ``sample`` (``record`` for the
    histories, padded with NaN and step −1; ``axis`` for the origin).

    Args:
        datasets: the members' result Datasets.
        members: the members, in the same order.

    Returns:
        The Dataset: ``uts`` [Pa] and the read-outs of :data:`SCALARS`, ``origin`` [m] the
        window's lower corner in the parent, ``stopped_by``; per width ``uts_mean``,
        ``uts_std`` (sample standard deviation, ddof 1), ``uts_cv`` (std/mean); the histories
        ``axial_stress``, ``axial_strain``, ``n_broken``; the attributes of
        :func:`size_effect_test` prefixed ``size_effect_`` (``size_effect_slope``,
        ``size_effect_slope_ci95_low``, …, ``size_effect_anova_p``, ``size_effect``).
    """
    import xarray as xr

    widths = sorted({m.width for m in members})
    samples = sorted({m.sample for m in members})
    dims = ("width", "sample")
    shape = (len(widths), len(samples))
    ix = {m: (widths.index(m.width), samples.index(m.sample)) for m in members}
    data = scalar_records(members, datasets, ix, shape, dims, SCALARS)
    origin = np.full(shape + (2,), np.nan)
    stopped = np.full(shape, "", dtype=object)
    for m, ds in zip(members, datasets, strict=True):
        origin[ix[m]] = np.asarray(json.loads(ds.attrs["origin_m"]), float)
        stopped[ix[m]] = ds.attrs["stopped_by"]
    data["origin"] = (dims + ("axis",), origin, {
        "units": "m", "long_name": "lower corner of the sample's window in the parent"})
    data["stopped_by"] = (dims, stopped, {"long_name": "what ended the member's run"})
    uts = data["uts"][1]
    rows = [r[np.isfinite(r)] for r in uts]
    mean = np.array([r.mean() if len(r) else np.nan for r in rows])
    std = np.array([r.std(ddof=1) if len(r) > 1 else np.nan for r in rows])
    data["uts_mean"] = ("width", mean, {"units": "Pa", "long_name": "mean UTS of the width"})
    data["uts_std"] = ("width", std, {"units": "Pa", "long_name": "sample standard deviation "
                                                                  "of the UTS (ddof 1)"})
    data["uts_cv"] = ("width", std / mean, {"units": "1", "long_name": "coefficient of "
                                                                       "variation std/mean"})
    data.update(padded_records(members, datasets, ix, shape, dims, HISTORIES, (), {}))
    w_of = np.repeat(np.asarray(widths), len(samples)).reshape(shape)
    test = size_effect_test(w_of, uts)
    first = datasets[0].attrs
    attrs = {k: first[k] for k in ("dim", "beta", "record_every", "max_steps", "stop_fraction",
                                   "ramp_steps", "platen_velocity_m_s", "dtype", "safety",
                                   "normal_strength", "shear_strength") if k in first}
    attrs.update(provenance(), n_members=len(members), test="weibull-tension",
                 aspect_h_over_w=ASPECT, thesis_section="3.7.3",
                 **{("size_effect" if k == "size_effect" else f"size_effect_{k}"): v
                    for k, v in test.items()})
    coords = {"width": ("width", np.asarray(widths), {"units": "m", "long_name": "sample "
                                                                                 "width W "
                                                                                 "(H = 2W)"}),
              "sample": ("sample", np.asarray(samples)), "axis": ["x", "y"]}
    return xr.Dataset(data, coords=coords, attrs=attrs)
