"""The checks of each command, run after parsing and before any compute: flags that do not
apply (refused when given, not ignored), flags that depend on each other, the files to read
(read here, their errors translated) and the files to write. Each raises
:class:`jaxdem.common.refusal.Refusal`, which the command line prints as one line.

The order: the numbers' ranges (argparse, :mod:`jaxdem.cli.options`), then the flags against
each other, then the files read, then the files written; all before any compute.
"""

from __future__ import annotations

import argparse
import math
import os

from jaxdem.cli.options import BEAM_THICKNESS_MM, SWEEP_DISK_THICKNESS_MM, THICKNESS
from jaxdem.common.kinds import ASSEMBLY_VARIABLES, CURVE_VARIABLES, describe_kind, file_kind
from jaxdem.common.refusal import Refusal, check_input, check_output, number_text, open_netcdf


def given(args: argparse.Namespace, dest: str) -> bool:
    """Whether the user gave the flag stored in ``dest``."""
    return dest in getattr(args, "given", set())


def _flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def read_assembly(path: str, name: str = "--assembly"):
    """The assembly in ``path``, or :class:`Refusal` for a missing, unreadable or truncated
    file, a file that is not an assembly (a result or map file) and a failed genesis."""
    from jaxdem.specimens.assembly import load

    ds = open_netcdf(path, name, "assembly")
    missing = [v for v in ASSEMBLY_VARIABLES if v not in ds.variables]
    if missing or "density_kg_m3" not in ds.attrs:
        what = ", ".join(missing) if missing else "density_kg_m3 attribute"
        raise Refusal(f"{name} {path} is not an assembly: it has no {what} ({describe_kind(ds)}); "
                      f"give a file written by jaxdem genesis", name)
    pos, rad, bonds = (ds[v] for v in ASSEMBLY_VARIABLES)
    if pos.ndim != 2 or pos.shape[1] not in (2, 3) or rad.shape != pos.shape[:1] \
            or bonds.ndim != 2 or bonds.shape[1] != 2:
        raise Refusal(f"{name} {path} is not an assembly: position {pos.shape}, radius "
                      f"{rad.shape}, bonds {bonds.shape} (expected [n, 2 or 3], [n], [m, 2])",
                      name)
    if bonds.shape[0] == 0:
        raise Refusal(f"{name} {path} has no bonds: a bonded test needs a bonded specimen",
                      name)
    if int(ds.attrs.get("equilibrium_reached", 1)) == 0:
        raise Refusal(f"{name} {path} records equilibrium_reached = 0: its genesis did not "
                      f"reach the isotropic stress; make the specimen again (jaxdem genesis)",
                      name)
    try:
        return load(path)
    except (OSError, KeyError, ValueError) as e:
        raise Refusal(f"{name} {path} cannot be read as an assembly ({e})", name) from None


def _dim_of_assembly(args: argparse.Namespace, a) -> None:
    """``--dim`` beside ``--assembly`` is accepted only when it says the file's dimension."""
    if given(args, "dim") and args.dim != a.dim:
        raise Refusal(f"--dim {args.dim} does not apply beside --assembly {args.assembly}, "
                      f"a {a.dim}D specimen; drop --dim", "--dim")
    args.dim = a.dim


def _not_beside_assembly(args: argparse.Namespace, dests: tuple[str, ...],
                         what: str = "specimen") -> None:
    for dest in dests:
        if given(args, dest):
            raise Refusal(f"{_flag(dest)} does not apply beside --assembly (the {what} is "
                          f"read from {args.assembly}); give one or the other", _flag(dest))


def _multiple(args: argparse.Namespace, dest: str, every: int, every_flag: str) -> None:
    """A run stops only at a record (jaxdem.engine.loop.run): a step count given that is not a
    multiple of the record interval would run another number of steps than asked."""
    n = getattr(args, dest)
    if given(args, dest) and n % every:
        lo = max(every, n - n % every)
        raise Refusal(f"{_flag(dest)} {n} is not a multiple of {every_flag} ({every} steps): "
                      f"a run stops only at a record; give {lo} or {lo + every} steps",
                      _flag(dest))


def _outputs(args: argparse.Namespace, outs: list[tuple[str, str | None]],
             inputs: tuple[str, ...] = ()) -> None:
    """Every file to write: writable, not an existing file without --force, none the same
    as another or as a file read."""
    seen: dict[str, str] = {}
    for path in inputs:
        seen.setdefault(os.path.realpath(path), "input")
    for name, path in outs:
        if path is None:
            continue
        check_output(path, name, force=getattr(args, "force", False))
        real = os.path.realpath(path)
        if real in seen:
            other = seen[real]
            raise Refusal(f"{name} {path} is also " + ("a file read by this command"
                          if other == "input" else f"given as {other}") +
                          "; give another file", name)
        seen[real] = name


def _specimen(args: argparse.Namespace, genesis: bool = False) -> None:
    """The specimen flags of uniaxial, triaxial, beta-sweep, envelope and genesis."""
    args.specimen = None
    if not genesis and args.assembly is not None:
        _not_beside_assembly(args, ("width_mm", "height_mm", "diameter_mm", "save_assembly"))
        args.specimen = read_assembly(args.assembly)
        _dim_of_assembly(args, args.specimen)
        return
    if args.dim == 2 and given(args, "diameter_mm"):
        raise Refusal("--diameter-mm applies only to a 3D cylinder (--dim 3); a 2D specimen "
                      "is --width-mm x --height-mm", "--diameter-mm")
    if args.dim == 3 and given(args, "width_mm"):
        raise Refusal("--width-mm applies only to a 2D rectangle (--dim 2); a 3D cylinder is "
                      "--diameter-mm x --height-mm", "--width-mm")
    if args.height_mm is None:
        args.height_mm = 120.0 if args.dim == 2 else 80.0
    h = args.height_mm * 1e-3
    if args.dim == 2:
        _size(args, 2, (args.width_mm * 1e-3, h), "--width-mm x --height-mm")
    else:
        d = args.diameter_mm * 1e-3
        _size(args, 3, (d * math.sqrt(math.pi) / 2, d * math.sqrt(math.pi) / 2, h),
              "--diameter-mm x --height-mm")


# XLA buffer bytes per particle of a scene in float64 (BENCHMARKS.md, jaxdem bench: 3,614-4,055
# in 2D, 17,979 in 3D), rounded up, and the porosity a made specimen has about (2D 0.2, 3D 0.4)
BYTES_PER_PARTICLE = {2: 4_500, 3: 20_000}
POROSITY = {2: 0.2, 3: 0.4}
LARGE = 200_000  # particles: warn that such a specimen takes hours here


def memory_bytes() -> int:
    """This machine's physical memory [bytes] (0 where it cannot be read)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 0


def _size(args: argparse.Namespace, dim: int, size_m: tuple[float, ...], flags: str) -> None:
    """A specimen to be made: refused when its scene would not fit in half of this machine's
    memory, with the estimate; a warning line when it is large."""
    import sys

    n = _particles(dim, size_m)
    need = n * BYTES_PER_PARTICLE[dim]
    have = memory_bytes()
    estimate = (f"about {n:,} particles and {need / 1e9:.3g} GB (about "
                f"{BYTES_PER_PARTICLE[dim] / 1e3:g} kB a particle, BENCHMARKS.md)")
    if have and need > 0.5 * have:
        raise Refusal(f"{flags}: the specimen would have {estimate}, more than half of this "
                      f"machine's {have / 1e9:.3g} GB; make it smaller", flags.split()[0])
    if n > LARGE and math.isfinite(n):
        print(f"jaxdem {args.command}: warning: {flags}: a large specimen, {estimate}; its "
              "genesis and test take hours here", file=sys.stderr)


def _particles(dim: int, size_m: tuple[float, ...]) -> int:
    from jaxdem.specimens.genesis import particle_count

    return particle_count(size_m, 0.8e-3, 1.66e-3, POROSITY[dim])


def _loading_steps(args: argparse.Namespace) -> None:
    _multiple(args, "max_steps", args.record_every, "--record-every")


def check_demo(args: argparse.Namespace) -> None:
    _multiple(args, "max_steps", 200, "the demo's record interval")


def _states(args: argparse.Namespace) -> list[tuple[str, str | None]]:
    """``--from-state`` read as a checkpoint before any compute; ``--save-state`` an output,
    with the checkpoints ``--save-state-every`` and ``--save-state-at-peak`` name from it
    (needing it; the step files refused where one exists, without --force)."""
    import glob

    from jaxdem.labtests.watch import peak_path, step_path

    if getattr(args, "from_state", None) is not None:
        ds = open_netcdf(args.from_state, "--from-state", "checkpoint")
        if "jaxdem_checkpoint" not in ds.attrs:
            raise Refusal(f"--from-state {args.from_state} is not a checkpoint (written by "
                          f"--save-state): it is {describe_kind(ds)}", "--from-state")
    save = getattr(args, "save_state", None)
    for dest in ("save_state_every", "save_state_at_peak"):
        if getattr(args, dest, None) and save is None:
            raise Refusal(f"{_flag(dest)} needs --save-state FILE (its checkpoints are named "
                          f"from FILE's stem)", _flag(dest))
    outs = [("--save-state", save)]
    if getattr(args, "save_state_every", None):
        _multiple(args, "save_state_every", args.record_every, "--record-every")
        old = sorted(glob.glob(glob.escape(step_path(save, 0)).replace(".step0.nc",
                                                                      ".step*.nc")))
        if old and not getattr(args, "force", False):
            raise Refusal(f"--save-state-every: {old[0]} exists (a checkpoint of an earlier "
                          f"run); give --force to overwrite, or another --save-state",
                          "--save-state-every")
    if getattr(args, "save_state_at_peak", False):
        outs.append(("--save-state-at-peak", peak_path(save)))
    return outs


def _onset(args: argparse.Namespace) -> None:
    """--softening-onset edge needs a softening bond (finite --beta)."""
    if getattr(args, "softening_onset", None) == "edge" and math.isinf(args.beta):
        raise Refusal("--softening-onset edge does not apply with --beta inf: a brittle bond "
                      "never softens; give a finite --beta in (0, inf)", "--softening-onset")


def check_uniaxial(args: argparse.Namespace) -> None:
    _onset(args)
    _specimen(args)
    _loading_steps(args)
    states = _states(args) if args.command in ("uniaxial", "triaxial") else []
    reads = tuple(p for p in (args.assembly, getattr(args, "from_state", None)) if p)
    _outputs(args, [("--out", args.out), ("--save-assembly", args.save_assembly), *states],
             inputs=reads)


check_triaxial = check_uniaxial


def check_genesis(args: argparse.Namespace) -> None:
    _specimen(args, genesis=True)
    _outputs(args, [("--out", args.out)])


def check_beta_sweep(args: argparse.Namespace) -> None:
    check_uniaxial(args)


def check_envelope(args: argparse.Namespace) -> None:
    for dest, what in (("compression_confining_mpa", "the UCS fixes sigma_c"),
                       ("tension_confining_mpa", "the UTS is sigma_t")):
        levels = getattr(args, dest)
        if 0.0 not in levels:
            raise Refusal(f"{_flag(dest)} must include 0 ({what}), got "
                          f"{','.join(number_text(v) for v in levels)} MPa", _flag(dest))
    check_uniaxial(args)


def _assembly_dir(args: argparse.Namespace) -> None:
    d = args.assembly_dir
    if not str(d).strip():
        raise Refusal("--assembly-dir must name a directory, got an empty string",
                      "--assembly-dir")
    if os.path.exists(d) and not os.path.isdir(d):
        raise Refusal(f"--assembly-dir {d} is a file, not a directory", "--assembly-dir")


def _thickness(args: argparse.Namespace, diameters: list[float]) -> None:
    if args.dim == 2 and given(args, "thickness_mm"):
        raise Refusal("--thickness-mm applies only to a 3D disk (--dim 3); a 2D disk has unit "
                      "thickness", "--thickness-mm")
    if args.dim == 3:
        d = min(diameters)
        if args.thickness_mm > d:
            raise Refusal(f"--thickness-mm must be in [{number_text(THICKNESS.lo)}, "
                          f"{number_text(d)}] mm (at most the diameter, "
                          f"--diameter-mm {number_text(d)}), got "
                          f"{number_text(args.thickness_mm)}", "--thickness-mm")


def _seating(args: argparse.Namespace) -> None:
    if args.seating_stress_mpa == 0 and given(args, "seating_max_steps"):
        raise Refusal("--seating-max-steps does not apply with --seating-stress-mpa 0 (no "
                      "seating stage)", "--seating-max-steps")
    _loading_steps(args)
    _multiple(args, "seating_max_steps", args.record_every, "--record-every")


def _is_disk(args: argparse.Namespace, a) -> None:
    """A Brazilian test loads a disk: the library's own criterion
    (:meth:`jaxdem.labtests.brazilian.Brazilian.check`), checked here so that the refusal names
    the flag and comes before the run (a rectangle is not read as a disk of its diagonal)."""
    from jaxdem.labtests.brazilian import not_a_disk

    why = not_a_disk(a)
    if why:
        raise Refusal(f"--assembly {args.assembly} is not a disk: {why}; give a disk "
                      f"(jaxdem brazilian --diameter-mm makes one)", "--assembly")


def _disk_size(args: argparse.Namespace, diameter_mm: float) -> None:
    d = diameter_mm * 1e-3
    side = d * math.sqrt(math.pi) / 2  # the square of the disk's area
    if args.dim == 2:
        _size(args, 2, (side, side), "--diameter-mm")
    else:
        _size(args, 3, (side, side, args.thickness_mm * 1e-3), "--diameter-mm")


def _rate(args: argparse.Namespace) -> None:
    """--wall-speed-m-per-s applies only to --loading quasi-static."""
    if given(args, "wall_speed_m_per_s") and args.loading != "quasi-static":
        raise Refusal(f"--wall-speed-m-per-s does not apply with --loading {args.loading} "
                      "(it sets the walls' speed); drop one of them", "--wall-speed-m-per-s")


def check_brazilian(args: argparse.Namespace) -> None:
    _onset(args)
    _rate(args)
    args.specimen = None
    if args.assembly is not None:
        _not_beside_assembly(args, ("diameter_mm", "thickness_mm", "packing", "assembly_dir"),
                             what="disk")
    else:
        _thickness(args, [args.diameter_mm])
        _assembly_dir(args)
        _disk_size(args, args.diameter_mm)
    _seating(args)
    if args.assembly is not None:
        args.specimen = read_assembly(args.assembly)
        _dim_of_assembly(args, args.specimen)
        _is_disk(args, args.specimen)
    reads = tuple(p for p in (args.assembly, args.from_state) if p)
    _outputs(args, [("--out", args.out), *_states(args)], inputs=reads)


BRAZILIAN_SWEEP_ONLY = ("dim", "thickness_mm", "wall_speed_m_per_s", "loading", "packing",
                        "seating_stress_mpa", "seating_max_steps", "diameter_mm", "workers",
                        "scheduler")
BENDING_SWEEP_ONLY = ("kind", "depth_mm", "lam", "load_width_mm", "load_speed_m_per_s",
                      "overhang_mm")
NOTCHED_SWEEP_ONLY = ("notch_depth_mm", "notch_width_mm", "normal_strength_mpa",
                      "strength_ratio", "length_mm", "span_mm", "nose_radius_mm",
                      "refine_level", "phi", "assembly")
WEIBULL_SWEEP_ONLY = ("widths_mm", "samples", "parent_width_mm", "parent_height_mm",
                      "parent_seed", "sample_seed", "weibull_scale_mpa", "weibull_shape",
                      "grip_speed_m_per_s")
SCRATCH_SWEEP_ONLY = ("cutter", "width_mm", "material", "speed_m_per_s", "distance_mm",
                      "window_mm", "length_mm", "height_mm", "prism_width_mm", "assembly")
# the flags each sweep reads among those of the others (the notched beam's H, dim, thickness)
SWEEP_FLAGS = {"brazilian": BRAZILIAN_SWEEP_ONLY, "bending": BENDING_SWEEP_ONLY,
               "notched-beam": NOTCHED_SWEEP_ONLY + ("dim", "thickness_mm", "depth_mm",
                                                     "load_speed_m_per_s"),
               "weibull-tension": WEIBULL_SWEEP_ONLY,
               "scratch": SCRATCH_SWEEP_ONLY + ("depth_mm",)}
# the common sweep flags a sweep has no use for, and why
NOT_SWEEP = {"weibull-tension": {"beta": "Section 3.7.3 runs beta = inf",
                                 "seeds": "give --samples (and --sample-seed, --parent-seed)",
                                 "wall_friction": "the samples are pulled by grips, not walls",
                                 "rigid_restraint": "the samples are held by their grips"},
             "scratch": {"beta": "the scratch materials are brittle (beta = inf)",
                         "stop_fraction": "a cut ends at --distance-mm",
                         "wall_friction": "the cutter's friction is Section 5.2's 0.5, the "
                                          "held faces are frictionless",
                         "rigid_restraint": "the prism is held by its faces"}}


def check_sweep(args: argparse.Namespace) -> None:
    """``sweep brazilian``, ``bending``, ``notched-beam``, ``weibull-tension`` or ``scratch``:
    the other sweeps' flags, and the common ones a sweep has no use for, refused when
    given."""
    mine = SWEEP_FLAGS[args.test]
    for owner, flags in SWEEP_FLAGS.items():
        for dest in flags:
            if owner != args.test and dest not in mine and given(args, dest):
                raise Refusal(f"{_flag(dest)} does not apply to sweep {args.test} (it is a "
                              f"flag of sweep {owner})", _flag(dest))
    for dest, why in NOT_SWEEP.get(args.test, {}).items():
        if given(args, dest):
            raise Refusal(f"{_flag(dest)} does not apply to sweep {args.test}: {why}",
                          _flag(dest))
    if args.test != "bending" and args.no_outer_supports:
        raise Refusal(f"--no-outer-supports does not apply to sweep {args.test} (it is a flag "
                      f"of sweep bending)", "--no-outer-supports")
    if args.beta is None:
        import math

        args.beta = {"bending": [math.inf], "notched-beam": [0.1],
                     "weibull-tension": [math.inf]}.get(
            args.test, [0.015, 0.1, math.inf])
    if args.test == "bending":
        _check_bending_sweep(args)
        return
    if args.test == "notched-beam":
        _check_notched_sweep(args)
        return
    if args.test == "weibull-tension":
        _check_weibull_sweep(args)
        return
    if args.test == "scratch":
        _check_scratch_sweep(args)
        return
    _rate(args)
    if given(args, "thickness_mm"):
        raise Refusal("--thickness-mm does not apply to a sweep: its 3D disks are made 10 mm "
                      "thick (jaxdem.studies.maps); run jaxdem brazilian for another "
                      "thickness", "--thickness-mm")
    args.thickness_mm = SWEEP_DISK_THICKNESS_MM
    if args.dim == 3:
        _thickness(args, args.diameter_mm)
    if args.scheduler is not None:
        if not args.scheduler.strip():
            raise Refusal("--scheduler must be an address (e.g. tcp://host:8786), got an "
                          "empty string", "--scheduler")
        if given(args, "workers"):
            raise Refusal("--workers does not apply beside --scheduler (the scheduler's "
                          "cluster runs the members); give one or the other", "--workers")
    if given(args, "cpu_devices") and (args.workers > 0 or args.scheduler is not None):
        raise Refusal("--cpu-devices applies only to a sweep run in this process (--workers 0,"
                      " no --scheduler)", "--cpu-devices")
    _assembly_dir(args)
    _disk_size(args, max(args.diameter_mm))
    _seating(args)
    _outputs(args, [("--out", args.out)])


def _check_bending_sweep(args: argparse.Namespace) -> None:
    """The layout fits at every kind and depth, --lambda and --load-width-mm and
    --no-outer-supports only beside the kinds they apply to, the largest beam fits in memory,
    the files."""
    from jaxdem.cli.options import SIDE
    from jaxdem.labtests.bending import friction_gap_problem
    from jaxdem.studies.bending_sweep import Layout, beam_length, layout_problem_at, member_walls

    if args.depth_mm is None:
        args.depth_mm = [25.0, 50.0]
    for d in args.depth_mm:  # the flag's parse range is wider: it holds depths of cut too
        if d not in SIDE:
            raise Refusal(f"--depth-mm {SIDE.must()} for sweep bending (a beam depth D), got "
                          f"{number_text(d)} (in {','.join(map(number_text, args.depth_mm))})",
                          "--depth-mm")
    kinds = args.kind
    if given(args, "lam") and "3pb-rebar" not in kinds:
        raise Refusal(f"--lambda applies only to --kind 3pb-rebar (S = 2 lambda D), not "
                      f"{','.join(kinds)}", "--lambda")
    if given(args, "load_width_mm") and not any(k.startswith("4pb") for k in kinds):
        raise Refusal(f"--load-width-mm applies only to the 4pb kinds, not "
                      f"{','.join(kinds)}", "--load-width-mm")
    if args.no_outer_supports and not any(k.startswith("4pb") for k in kinds):
        raise Refusal("--no-outer-supports applies only to the 4pb kinds (4pb, 4pb-notched)",
                      "--no-outer-supports")
    _overhang_applies(args, any(k.startswith("4pb") for k in kinds))
    _kinds_stop_fraction(args, kinds)
    layout = Layout(lam=args.lam, load_width=None if args.load_width_mm is None else
                    args.load_width_mm * 1e-3, outer_supports=not args.no_outer_supports,
                    outer_overhang=_overhang(args))
    for kind in kinds:
        for d_mm in args.depth_mm:
            why = layout_problem_at(kind, d_mm * 1e-3, layout)
            if why:
                name = "--load-width-mm" if given(args, "load_width_mm") else "--depth-mm"
                raise Refusal(f"{name}: {kind} at D {number_text(d_mm)} mm: {why}", name)
            why = friction_gap_problem(member_walls(kind, d_mm * 1e-3, layout)[0],
                                       d_mm * 1e-3, args.wall_friction)
            if why:
                raise Refusal(f"--no-outer-supports: {kind} at D {number_text(d_mm)} mm: "
                              f"{why}", "--no-outer-supports")
    big = max(args.depth_mm) * 1e-3
    _size(args, 2, (max(beam_length(k, big, layout) for k in kinds), big), "--depth-mm")
    _loading_steps(args)
    _assembly_dir(args)
    _outputs(args, [("--out", args.out)])


def _kinds_stop_fraction(args: argparse.Namespace, kinds: list[str]) -> None:
    """--stop-fraction not given: the kinds' default (labtests.bending
    .shared_default_loading), refused where the kinds' defaults differ."""
    from jaxdem.labtests.bending import shared_default_loading

    if given(args, "stop_fraction"):
        return
    try:
        args.stop_fraction = shared_default_loading(kinds).stop_fraction
    except ValueError as e:
        raise Refusal(f"--stop-fraction: give it: {e}", "--stop-fraction") from None


def _notched_beam_source(args: argparse.Namespace):
    """The notched beam's assembly (read, its dim taken) or the genesis folder, and the dim's
    flags (thickness in 3D only, the refined zone and its phi in 2D only); returns the assembly
    or None."""
    a = None
    if args.assembly is not None:
        _not_beside_assembly(args, ("depth_mm", "length_mm", "thickness_mm", "assembly_dir"),
                             what="beam")
        a = read_assembly(args.assembly)
        _dim_of_assembly(args, a)
    else:
        _assembly_dir(args)
    if args.dim == 2 and given(args, "thickness_mm"):
        raise Refusal("--thickness-mm applies only to a 3D beam (--dim 3); a 2D beam has "
                      "unit thickness", "--thickness-mm")
    if args.dim == 3 and args.refine_level:
        raise Refusal("--refine-level applies only to the 2D beam (Section A.4's refined "
                      "zone); give 0 or leave it out with --dim 3", "--refine-level")
    if args.refine_level is None:
        args.refine_level = 2 if args.dim == 2 else 0
    if given(args, "phi") and not args.refine_level:
        raise Refusal("--phi applies only with a refined zone (--refine-level above 0)",
                      "--phi")
    return a


def _check_notched_sweep(args: argparse.Namespace) -> None:
    """The beam (read or made), its dim's defaults (H, L, refined zone, bond strengths), every
    notch below H, the supports and cylinder on the beam, the largest beam in memory, the
    files."""
    if args.rigid_restraint:
        raise Refusal("--rigid-restraint does not apply to sweep notched-beam (the cylinder "
                      "and the supports have friction)", "--rigid-restraint")
    args.specimen = None
    if args.thickness_mm is None:
        args.thickness_mm = BEAM_THICKNESS_MM
    a = _notched_beam_source(args)
    if a is not None:
        lo, hi = a.bounds()
        length, depth, x_lo, dbar = (float(hi[0] - lo[0]), float(hi[1] - lo[1]),
                                     float(lo[0]), 2.0 * float(a.radius.mean()))
        args.specimen = a
    else:
        if given(args, "depth_mm") and len(args.depth_mm) != 1:
            raise Refusal(f"--depth-mm: sweep notched-beam takes one beam depth H, got "
                          f"{len(args.depth_mm)}", "--depth-mm")
        if args.length_mm is None:
            args.length_mm = 160.0 if args.dim == 2 else 104.0
        args.depth_mm = list(args.depth_mm) if given(args, "depth_mm") else \
            [60.0 if args.dim == 2 else 30.0]
        from jaxdem.cli.options import SIDE

        if args.depth_mm[0] not in SIDE:  # the flag's parse range holds depths of cut too
            raise Refusal(f"--depth-mm {SIDE.must()} for sweep notched-beam (the beam's depth "
                          f"H), got {number_text(args.depth_mm[0])}", "--depth-mm")
        length, depth, x_lo, dbar = (args.length_mm * 1e-3, args.depth_mm[0] * 1e-3, 0.0,
                                     GENESIS_MEAN_DIAMETER)
    if args.normal_strength_mpa is None:
        args.normal_strength_mpa = [5.0 if args.dim == 2 else 10.0]
    if args.strength_ratio is None:
        args.strength_ratio = [64.0 if args.dim == 2 else 10.0]
    if args.notch_depth_mm is None:
        args.notch_depth_mm = [round(0.1 * depth * 1e3, 6)]
    for a_mm in args.notch_depth_mm:
        if not a_mm * 1e-3 < depth:
            raise Refusal(f"--notch-depth-mm {number_text(a_mm)} must be below the depth H = "
                          f"{number_text(round(depth * 1e3, 3))} mm", "--notch-depth-mm")
    args.crack_mm = None  # the notches are checked above
    _notched_layout(args, length, depth, x_lo, dbar)
    _loading_steps(args)
    if args.specimen is None:
        size = (length, depth) + ((args.thickness_mm * 1e-3,) if args.dim == 3 else ())
        _size(args, args.dim, size, "--length-mm x --depth-mm" +
              (" x --thickness-mm" if args.dim == 3 else ""))
    _outputs(args, [("--out", args.out)],
             inputs=tuple(p for p in (args.assembly,) if p))


def _check_weibull_sweep(args: argparse.Namespace) -> None:
    """``sweep weibull-tension`` (the other sweeps' flags refused by check_sweep): every
    window fits the parent; the parent fits in memory; the steps, the folder and the files."""
    from jaxdem.studies.weibull_tension import window_problem

    parent = (args.parent_width_mm * 1e-3, args.parent_height_mm * 1e-3)
    for w in args.widths_mm:
        why = window_problem(parent, w * 1e-3)
        if why:
            raise Refusal(f"--widths-mm {number_text(w)} mm: {why}", "--widths-mm")
    _size(args, 2, parent, "--parent-width-mm x --parent-height-mm")
    _loading_steps(args)
    _assembly_dir(args)
    _outputs(args, [("--out", args.out)])


def _check_scratch_sweep(args: argparse.Namespace) -> None:
    """``sweep scratch`` (the other sweeps' flags refused by check_sweep): the loading's step
    flags default to the scratch test's (labtests.scratch.default_loading); the prism (read,
    or its size when made) and every cut inside it; the window within the cut; the files."""
    from jaxdem.labtests.scratch import default_loading
    from jaxdem.studies.scratch_sweep import Cut, cut_problem, plan, prism_box

    base = default_loading()
    for dest, v in (("ramp_steps", base.ramp_steps), ("record_every", base.record_every),
                    ("max_steps", base.max_steps)):
        if not given(args, dest):
            setattr(args, dest, v)
    if args.depth_mm is None:
        args.depth_mm = [5.0, 10.0]
    _loading_steps(args)
    args.specimen = None
    if args.assembly is not None:
        _not_beside_assembly(args, ("length_mm", "height_mm", "prism_width_mm",
                                    "assembly_dir"), what="prism")
        a = read_assembly(args.assembly)
        if a.dim != 3:
            raise Refusal(f"--assembly {args.assembly} is a {a.dim}D specimen: the scratch "
                          f"test is 3D (a prism, x along the cut, z up)", "--assembly")
        args.specimen = a
        box = prism_box(a)
    else:
        _assembly_dir(args)
        if args.length_mm is None:
            args.length_mm = 100.0
        box = (args.length_mm * 1e-3, args.prism_width_mm * 1e-3, args.height_mm * 1e-3)
        _size(args, 3, box, "--length-mm x --prism-width-mm x --height-mm")
    mm = lambda v: v * 1e-3  # noqa: E731
    members = plan([mm(d) for d in args.depth_mm], [mm(w) for w in args.width_mm],
                   args.material, args.seeds)
    length, width, height = (1e3 * v for v in box)
    for name, values, limit, what in (("--depth-mm", args.depth_mm, height, "below the "
                                       "prism's height"),
                                      ("--width-mm", args.width_mm, width, "at most the "
                                       "prism's width")):
        for v in values:
            if (v >= limit) if name == "--depth-mm" else (v > limit + 1e-9):
                raise Refusal(f"{name} {number_text(v)} is out of range: {what} "
                              f"{number_text(round(limit, 4))} mm", name)
    for m in members:
        t = m.sample.thickness
        if t is not None and not t * 1e3 < length:
            raise Refusal(f"--material {m.material}: the layer's thickness "
                          f"{number_text(round(t * 1e3, 4))} mm is out of range: below the "
                          f"prism's length {number_text(round(length, 4))} mm", "--material")
    distance = args.distance_mm if args.distance_mm is not None else 0.8 * length
    if not distance < length:
        raise Refusal(f"--distance-mm {number_text(distance)} is out of range: below the "
                      f"prism's length {number_text(round(length, 4))} mm", "--distance-mm")
    if args.window_mm[1] > distance + 1e-9:
        name = "--window-mm" if given(args, "window_mm") else "--distance-mm"
        raise Refusal(f"{name}: the window {number_text(args.window_mm[0])},"
                      f"{number_text(args.window_mm[1])} mm must end within the cut "
                      f"(distance {number_text(round(distance, 4))} mm)", name)
    cut = Cut(args.cutter, None if args.distance_mm is None else mm(args.distance_mm),
              (mm(args.window_mm[0]), mm(args.window_mm[1])))
    why = cut_problem(members, cut, box)
    if why:  # the same cuts, checked as the library checks them
        raise Refusal(f"--depth-mm, --width-mm, --distance-mm or --window-mm: {why}",
                      "--depth-mm")
    args.scratch_members, args.scratch_cut = members, cut
    reads = tuple(p for p in (args.assembly,) if p)
    _outputs(args, [("--out", args.out)], inputs=reads)


def check_merge(args: argparse.Namespace) -> None:
    seen = set()
    args.map_datasets = []
    for path in args.maps:
        check_input(path, "MAP", "map file")
        real = os.path.realpath(path)
        if real in seen:
            raise Refusal(f"MAP {path} is given twice; give each map once", "MAP")
        seen.add(real)
        ds = open_netcdf(path, "MAP", "map file")
        if not ("beta" in ds.dims and "diameter" in ds.dims):
            raise Refusal(f"MAP {path} is not a map file: it has no beta and diameter "
                          f"dimensions ({describe_kind(ds)})", "MAP")
        args.map_datasets.append(ds)
    _outputs(args, [("--out", args.out)], inputs=tuple(args.maps))


PLOT_SUFFIXES = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff",
                 "webp", "pgf", "raw", "rgba")


def check_plot(args: argparse.Namespace) -> None:
    ds = open_netcdf(args.file, "FILE", "result file")
    kind = file_kind(ds)
    curves = CURVE_VARIABLES.get(ds.attrs.get("test"), CURVE_VARIABLES["uniaxial"])
    if kind == "other" or (kind == "result" and not set(curves) <= set(ds.variables)):
        raise Refusal(f"FILE {args.file} is not a file jaxdem plot draws (a result of "
                      f"uniaxial, triaxial, brazilian, notched-beam or scratch, a map of sweep, an "
                      f"assembly, a beta-sweep summary or an envelope): it is "
                      f"{describe_kind(ds)}", "FILE")
    if kind != "map" and given(args, "mean_diameter_mm"):
        raise Refusal(f"--mean-diameter-mm applies only to a map file (jaxdem sweep): FILE "
                      f"{args.file} is {describe_kind(ds)}", "--mean-diameter-mm")
    args.plot_kind = kind
    args.dataset = ds
    if args.out is None:
        args.out = os.path.splitext(args.file)[0] + ".png"
        name = "--out (FILE with .png)"
    else:
        name = "--out"
    _outputs(args, [(name, args.out)], inputs=(args.file,))
    suffix = os.path.splitext(args.out)[1].lstrip(".").lower()
    if suffix and suffix not in PLOT_SUFFIXES:
        raise Refusal(f"{name} {args.out}: .{suffix} is not a figure format; use one of "
                      f"{', '.join('.' + s for s in PLOT_SUFFIXES[:6])}", "--out")


def check_export_vtk(args: argparse.Namespace) -> None:
    from jaxdem.plots.vtk import vtk_paths

    ds = open_netcdf(args.file, "FILE", "assembly or result file")
    kind = file_kind(ds)
    if not (kind == "assembly" or (kind == "result" and "crack_position" in ds.variables)):
        raise Refusal(f"FILE {args.file} is neither an assembly nor a test's result file: it "
                      f"is {describe_kind(ds)}", "FILE")
    if args.out_dir is not None and os.path.isfile(args.out_dir):
        raise Refusal(f"--out-dir {args.out_dir} is a file, not a folder", "--out-dir")
    if args.out_dir is not None and not os.path.isdir(args.out_dir):
        parent = os.path.dirname(os.path.abspath(args.out_dir))
        if not (os.path.isdir(parent) and os.access(parent, os.W_OK)):
            raise Refusal(f"--out-dir {args.out_dir}: its folder {parent} does not exist or is "
                          "not writable", "--out-dir")
        return  # a new folder: nothing in it to overwrite
    paths = vtk_paths(args.file, args.out_dir, kind)
    _outputs(args, [("--out-dir", p) for p in paths], inputs=(args.file,))


def check_calibrate(args: argparse.Namespace) -> None:
    """The three required targets given (--nu is optional), UTS below UCS; the specimen
    read; --out writable."""
    for dest in ("e_gpa", "ucs_mpa", "uts_mpa"):
        if getattr(args, dest) is None:
            raise Refusal(f"{_flag(dest)} is required: calibrate needs the targets --e-gpa, "
                          f"--ucs-mpa and --uts-mpa (and --nu when nu' is one)", _flag(dest))
    if args.uts_mpa >= args.ucs_mpa:
        raise Refusal(f"--uts-mpa {number_text(args.uts_mpa)} MPa must be below --ucs-mpa "
                      f"{number_text(args.ucs_mpa)} MPa", "--uts-mpa")
    if args.assembly is not None:
        args.specimen = read_assembly(args.assembly)
        _dim_of_assembly(args, args.specimen)
    else:
        args.specimen = None
    _outputs(args, [("--out", args.out)], inputs=tuple(p for p in (args.assembly,) if p))


def check_bench(args: argparse.Namespace) -> None:
    if args.peer_full and not (args.peer and args.quick):
        missing = " and ".join(f for f, on in (("--peer", args.peer), ("--quick", args.quick))
                               if not on)
        raise Refusal(f"--peer-full applies only with --quick --peer (without {missing} it "
                      f"changes nothing)", "--peer-full")
    for f, name in (("assembly_dir", "--assembly-dir"), ("map_out", "--map-out")):
        if given(args, f) and "map" not in args.parts:
            raise Refusal(f"{name} applies only with --parts including map", name)
    _outputs(args, [("--json", args.json), ("--markdown", args.markdown),
                    ("--map-out", args.map_out)])


def _bending_applies(args: argparse.Namespace) -> None:
    """The flags of one kind refused beside another."""
    kind = args.kind
    if given(args, "lam") and kind != "3pb-rebar":
        raise Refusal(f"--lambda applies only to --kind 3pb-rebar (S = 2 lambda D), not "
                      f"{kind}; give --span-mm", "--lambda")
    if given(args, "lam") and given(args, "span_mm"):
        raise Refusal("--lambda does not apply beside --span-mm (S = 2 lambda D); give one "
                      "or the other", "--lambda")
    for dest in ("notch_mm", "notch_width_mm"):
        if given(args, dest) and kind != "4pb-notched":
            raise Refusal(f"{_flag(dest)} applies only to --kind 4pb-notched, not {kind}",
                          _flag(dest))
    if args.no_outer_supports and kind == "3pb-rebar":
        raise Refusal("--no-outer-supports applies only to the four-point kinds (4pb, "
                      "4pb-notched)", "--no-outer-supports")
    _overhang_applies(args, kind != "3pb-rebar")


def _overhang_applies(args: argparse.Namespace, four_point: bool) -> None:
    """``--overhang-mm`` needs a four-point kind with its outer supports."""
    if args.overhang_mm is None:
        return
    if not four_point:
        raise Refusal("--overhang-mm applies only to the 4pb kinds (4pb, 4pb-notched): the "
                      "beam beyond their outer supports", "--overhang-mm")
    if args.no_outer_supports:
        raise Refusal("--overhang-mm does not apply beside --no-outer-supports (there is no "
                      "outer support to overhang)", "--overhang-mm")


def _bending_layout(args: argparse.Namespace, length: float, depth: float, x_lo: float,
                    dbar: float) -> None:
    """The stripes fit the beam and the notches leave a ligament (SI lengths)."""
    from jaxdem.labtests.bending import (
        NOTCH_FRACTION,
        friction_gap_problem,
        layout_problem,
        wall_layout,
    )

    if args.kind == "4pb-notched":
        a = args.notch_mm * 1e-3 if args.notch_mm is not None else NOTCH_FRACTION * depth
        if 2 * a >= depth:
            raise Refusal(f"--notch-mm {number_text(a * 1e3)} must be below D/2 = "
                          f"{number_text(0.5 * depth * 1e3)} mm (the two notches leave the "
                          f"ligament D - 2a)", "--notch-mm")
    span, w, ws = bending_sizes(args, depth, dbar)
    walls = wall_layout(args.kind, x_lo + 0.5 * length, length, span, w, ws, dbar,
                        not args.no_outer_supports, _overhang(args))
    why = layout_problem(walls, x_lo, x_lo + length)
    if why:
        name = "--assembly" if args.assembly is not None else "--length-mm"
        raise Refusal(f"{name}: {why} (L {number_text(round(length * 1e3, 3))} mm, S "
                      f"{number_text(round(span * 1e3, 3))} mm)", name)
    why = friction_gap_problem(walls, depth, args.wall_friction)
    if why:
        raise Refusal(f"--no-outer-supports: {why} (S {number_text(round(span * 1e3, 3))} mm, "
                      f"w {number_text(round(w * 1e3, 3))} mm, D "
                      f"{number_text(round(depth * 1e3, 3))} mm)", "--no-outer-supports")


def _overhang(args: argparse.Namespace) -> float | None:
    return None if args.overhang_mm is None else args.overhang_mm * 1e-3


def bending_sizes(args: argparse.Namespace, depth: float, dbar: float
                  ) -> tuple[float, float, float]:
    """(S, w, w_s) [m] of the flags for a beam of depth D and mean diameter d̄ [m]."""
    from jaxdem.labtests.bending import SPAN_4PB, SPAN_4PB_NOTCHED, WIDTH_4PB, default_width

    if args.span_mm is not None:
        span = args.span_mm * 1e-3
    elif args.kind == "3pb-rebar":
        span = 2.0 * args.lam * depth
    else:
        span = (SPAN_4PB if args.kind == "4pb" else SPAN_4PB_NOTCHED) * depth
    narrow = default_width(depth, dbar)
    w = args.load_width_mm * 1e-3 if args.load_width_mm is not None else \
        (WIDTH_4PB if args.kind == "4pb" else narrow)
    ws = args.support_width_mm * 1e-3 if args.support_width_mm is not None else narrow
    return span, w, ws


GENESIS_MEAN_DIAMETER = 2.46e-3  # [m] uniform radii 0.8-1.66 mm (the genesis' default)


def check_bending(args: argparse.Namespace) -> None:
    from jaxdem.labtests.bending import default_loading

    _bending_applies(args)
    if args.stop_fraction is None:
        args.stop_fraction = default_loading(args.kind).stop_fraction
    args.specimen = None
    if args.assembly is not None:
        _not_beside_assembly(args, ("depth_mm", "length_mm", "assembly_dir"), what="beam")
    else:
        _assembly_dir(args)
    _loading_steps(args)
    if args.assembly is not None:
        a = read_assembly(args.assembly)
        if a.dim != 2:
            raise Refusal(f"--assembly {args.assembly} is a {a.dim}D specimen: the bending "
                          f"tests are 2D (a beam along x)", "--assembly")
        lo, hi = a.bounds()
        _bending_layout(args, float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(lo[0]),
                        2.0 * float(a.radius.mean()))
        args.specimen = a
    else:
        from jaxdem.labtests.bending import default_length

        depth = args.depth_mm * 1e-3
        span, w, ws = bending_sizes(args, depth, GENESIS_MEAN_DIAMETER)
        if args.length_mm is None:
            args.length_mm = 1e3 * default_length(args.kind, depth, span, w, ws,
                                                  GENESIS_MEAN_DIAMETER, _overhang(args))
        _bending_layout(args, args.length_mm * 1e-3, depth, 0.0, GENESIS_MEAN_DIAMETER)
        _size(args, 2, (args.length_mm * 1e-3, depth), "--length-mm x --depth-mm")
    reads = tuple(p for p in (args.assembly, args.from_state) if p)
    _outputs(args, [("--out", args.out), *_states(args)], inputs=reads)


def check_scratch(args: argparse.Namespace) -> None:
    """The prism (read or to be made), the cut inside it, the files."""
    args.specimen = None
    if args.assembly is not None:
        _not_beside_assembly(args, ("length_mm", "height_mm", "prism_width_mm",
                                    "assembly_dir"), what="prism")
    else:
        _assembly_dir(args)
    _loading_steps(args)
    if args.assembly is not None:
        a = read_assembly(args.assembly)
        if a.dim != 3:
            raise Refusal(f"--assembly {args.assembly} is a {a.dim}D specimen: the scratch "
                          f"test is 3D (a prism, x along the cut, z up)", "--assembly")
        lo, hi = a.bounds()
        info = a.info
        box = [info[k] for k in ("length_m", "width_m", "height_m")] if \
            {"length_m", "width_m", "height_m"} <= set(info) else list(hi)
        length, width, height = (1e3 * float(v) for v in box)
        args.specimen = a
    else:
        length, width, height = args.length_mm, args.prism_width_mm, args.height_mm
        _size(args, 3, (length * 1e-3, width * 1e-3, height * 1e-3),
              "--length-mm x --prism-width-mm x --height-mm")
    if not args.depth_mm < height:
        raise Refusal(f"--depth-mm {args.depth_mm:g} is out of range: below the prism's "
                      f"height {height:g} mm", "--depth-mm")
    if args.width_mm is not None and args.width_mm > width + 1e-9:
        raise Refusal(f"--width-mm {args.width_mm:g} is out of range: at most the prism's "
                      f"width {width:g} mm", "--width-mm")
    if args.distance_mm is not None and not args.distance_mm < length:
        raise Refusal(f"--distance-mm {args.distance_mm:g} is out of range: below the prism's "
                      f"length {length:g} mm", "--distance-mm")
    _scratch_layer(args, length)
    reads = tuple(p for p in (args.assembly,) if p)
    _outputs(args, [("--out", args.out)], inputs=reads)


def _scratch_layer(args: argparse.Namespace, length: float) -> None:
    """The middle layer's flags only with --layer-material, and the layer inside the prism
    (``length`` [mm]); ``args.layer`` the :class:`jaxdem.specimens.layer.Layer` (SI) or None."""
    from jaxdem.specimens.layer import Layer

    args.layer = None
    if args.layer_material is None:
        for dest in ("layer_thickness_mm", "layer_centre_mm"):
            if given(args, dest):
                raise Refusal(f"{_flag(dest)} applies with --layer-material only",
                              _flag(dest))
        return
    t = args.layer_thickness_mm
    c = 0.5 * length if args.layer_centre_mm is None else args.layer_centre_mm
    if not (c - 0.5 * t >= 0.0 and c + 0.5 * t <= length):
        which = "--layer-centre-mm" if given(args, "layer_centre_mm") else \
            "--layer-thickness-mm"
        raise Refusal(f"the layer {c - 0.5 * t:g}-{c + 0.5 * t:g} mm (--layer-centre-mm "
                      f"{c:g}, --layer-thickness-mm {t:g}) is out of range: it must lie inside "
                      f"the prism's length 0-{length:g} mm", which)
    args.layer = Layer.centred(c * 1e-3, t * 1e-3)


def _notched_layout(args: argparse.Namespace, length: float, depth: float, x_lo: float,
                    dbar: float) -> None:
    """The supports fit the beam, the cylinder the span, the crack the depth (SI)."""
    from jaxdem.labtests.bending import default_width, layout_problem
    from jaxdem.labtests.notched_beam import CRACK_FRACTION, NOSE_FRACTION, SPAN_FRACTION

    span = args.span_mm * 1e-3 if args.span_mm is not None else SPAN_FRACTION * length
    crack = args.crack_mm * 1e-3 if args.crack_mm is not None else CRACK_FRACTION * depth
    nose = args.nose_radius_mm * 1e-3 if args.nose_radius_mm is not None else \
        NOSE_FRACTION * depth
    if crack >= depth:
        raise Refusal(f"--crack-mm {number_text(crack * 1e3)} must be below the depth H = "
                      f"{number_text(round(depth * 1e3, 3))} mm", "--crack-mm")
    if nose >= 0.5 * span:
        raise Refusal(f"--nose-radius-mm {number_text(nose * 1e3)} must be below S/2 = "
                      f"{number_text(round(0.5 * span * 1e3, 3))} mm", "--nose-radius-mm")
    offset = getattr(args, "notch_offset_mm", None)  # notched-beam only (one notch width)
    if offset is not None and not abs(offset * 1e-3) < (
            reach := 0.5 * span - 0.5 * (args.notch_width_mm or 0.0) * 1e-3):
        raise Refusal(f"--notch-offset-mm {number_text(offset)} must lie within "
                      f"+-{number_text(round(reach * 1e3, 3))} mm (S/2 less half the notch "
                      f"width)", "--notch-offset-mm")
    half = 0.5 * default_width(depth, dbar)
    xc = x_lo + 0.5 * length
    why = layout_problem([(xc - 0.5 * span, 1.0, half), (xc + 0.5 * span, 1.0, half)],
                         x_lo, x_lo + length)
    if why:
        name = "--span-mm" if args.span_mm is not None else (
            "--assembly" if args.assembly is not None else "--length-mm")
        raise Refusal(f"{name}: {why} (L {number_text(round(length * 1e3, 3))} mm, S "
                      f"{number_text(round(span * 1e3, 3))} mm)", name)


def check_notched_beam(args: argparse.Namespace) -> None:
    args.specimen = None
    a = _notched_beam_source(args)
    _loading_steps(args)
    if args.assembly is not None:
        lo, hi = a.bounds()
        _notched_layout(args, float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(lo[0]),
                        2.0 * float(a.radius.mean()))
        args.specimen = a
    else:
        if args.length_mm is None:
            args.length_mm = 160.0 if args.dim == 2 else 104.0
        if args.depth_mm is None:
            args.depth_mm = 60.0 if args.dim == 2 else 30.0
        _notched_layout(args, args.length_mm * 1e-3, args.depth_mm * 1e-3, 0.0,
                        GENESIS_MEAN_DIAMETER)
        size = (args.length_mm * 1e-3, args.depth_mm * 1e-3)
        if args.dim == 3:
            size += (args.thickness_mm * 1e-3,)
        _size(args, args.dim, size, "--length-mm x --depth-mm" +
              (" x --thickness-mm" if args.dim == 3 else ""))
    _outputs(args, [("--out", args.out)],
             inputs=tuple(p for p in (args.assembly,) if p))


CHECKS = {"demo": check_demo, "uniaxial": check_uniaxial, "triaxial": check_triaxial,
          "genesis": check_genesis, "beta-sweep": check_beta_sweep, "envelope": check_envelope,
          "brazilian": check_brazilian, "sweep": check_sweep, "merge": check_merge,
          "plot": check_plot, "export-vtk": check_export_vtk, "bench": check_bench,
          "calibrate": check_calibrate, "bending": check_bending, "scratch": check_scratch,
          "notched-beam": check_notched_beam}


def check(args: argparse.Namespace) -> None:
    """Run the checks of ``args.command``."""
    CHECKS[args.command](args)
