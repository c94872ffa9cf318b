"""What each command does, once its flags have passed the checks (:mod:`jaxdem.cli.checks`):
the specimen, the loading in SI, the run, the summary printed and the file written."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time


def _cache() -> None:
    """XLA's persistent compilation cache in ``$JAXDEM_CACHE`` (default
    ~/.cache/jaxdem-xla), every program kept however short its compile: the hundreds of small
    eager programs of a run's set-up (scene building, batch stacking, imports) then load from
    it on the next run (docs/engine_notes.md, "Time to the answer")."""
    import jax

    path = os.environ.get("JAXDEM_CACHE", os.path.join(os.path.expanduser("~"), ".cache",
                                                       "jaxdem-xla"))
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)


def cmd_demo(args: argparse.Namespace) -> int:
    """Unconfined compression of a small bonded 2D block between two platens."""
    import numpy as np

    from jaxdem.engine.loop import load_below, run
    from jaxdem.engine.scene import build_scene
    from jaxdem.physics.materials import Strength, scaled_strength
    from jaxdem.physics.particles import make_particles
    from jaxdem.physics.walls import Wall
    from jaxdem.specimens.genesis import install_bonds, pack_box

    w, h = args.width_mm * 1e-3, args.height_mm * 1e-3
    x, r = pack_box((w, h), seed=args.seed)
    pairs = install_bonds(x, r)
    v = args.platen_speed_m_per_s
    walls = [Wall.plane((0.0, 0.0), (0.0, 1.0), velocity=(0.0, v)),
             Wall.plane((0.0, h), (0.0, -1.0), velocity=(0.0, -v))]
    sigma = scaled_strength(50e6, args.beta)
    sc = build_scene(make_particles(x, r), pairs, beta=args.beta,
                     normal_strength=Strength.gaussian(sigma, 0.1 * sigma), seed=args.seed,
                     walls=walls, ramp_steps=2000, record_every=200,
                     records=("step", "wall_load", "wall_position", "bond_counts"))
    print(f"{sc.n_particles} disks, {sc.n_bonds} bonds, dt = {float(sc.params.dt):.3e} s "
          f"(critical {sc.dt_crit:.3e} s), beta = {args.beta}")
    t0 = time.perf_counter()
    res = run(sc, args.max_steps, stop=load_below(0.7, min_peak=1.0), progress=True)
    load = 0.5 * (res.records["wall_load"][:, 0] + res.records["wall_load"][:, 1])
    gap = res.records["wall_position"][:, 1, 1] - res.records["wall_position"][:, 0, 1]
    strain = (h - gap) / h
    stress = load / w  # 2D, unit thickness
    k = int(np.argmax(stress))
    counts = res.records["bond_counts"]
    summary = dict(n_particles=sc.n_particles, n_bonds=sc.n_bonds, steps=res.steps,
                   peak_stress_mpa=float(stress[k] / 1e6), strain_at_peak=float(strain[k]),
                   broken_at_end=int(counts[-1, 2]), ever_softened_at_end=int(counts[-1, 1]),
                   stopped_by=res.stopped_by, compile_s=res.compile_s,
                   wall_time_s=time.perf_counter() - t0)
    print(json.dumps(summary, indent=1))
    return 0


def _assembly(args: argparse.Namespace):
    """The specimen: read from ``--assembly`` or made by the genesis (and saved with
    ``--save-assembly``): a W × H rectangle (2D) or a D × H cylinder (3D), each in its own
    container (:func:`jaxdem.specimens.genesis.make_assembly`)."""
    from jaxdem.specimens.assembly import load, save
    from jaxdem.specimens.genesis import make_assembly

    if getattr(args, "specimen", None) is not None:  # read by the checks
        return args.specimen
    if args.assembly:
        return load(args.assembly)
    h = args.height_mm * 1e-3
    if args.dim == 2:
        a = make_assembly((args.width_mm * 1e-3, h), seed=args.seed, progress=True)
    else:
        d = args.diameter_mm * 1e-3
        a = make_assembly((d, d, h), seed=args.seed, container="disk", progress=True)
    if args.save_assembly:
        save(a, args.save_assembly)
    return a


def _time_step(args: argparse.Namespace) -> dict:
    """The Loading keywords of --time-step: the spectral rule comes with its own safety factor
    (:data:`jaxdem.labtests.loading.SPECTRAL_SAFETY`), PFC's keeps the test's."""
    from jaxdem.labtests.loading import SPECTRAL_SAFETY

    if args.time_step == "spectral":
        return dict(time_step="spectral", safety=SPECTRAL_SAFETY)
    return dict(time_step="pfc")


def _loading(args: argparse.Namespace, mode: str | None = None):
    """The loading of a uniaxial test: :func:`jaxdem.labtests.uniaxial.default_loading` of ``mode``
    with the flags given; ``mode`` None (a β sweep of both modes) gives None (each mode's
    default) unless --platen-speed-m-per-s is given."""
    import dataclasses

    from jaxdem.labtests.loading import Loading
    from jaxdem.labtests.uniaxial import default_loading

    speed = args.platen_speed_m_per_s
    if mode is None and speed is None:
        base = None
    else:
        base = default_loading(mode) if mode is not None else Loading()
        base = dataclasses.replace(base, velocity=base.velocity if speed is None else speed)
    kw = dict(ramp_steps=args.ramp_steps, stop_fraction=args.stop_fraction,
              max_steps=args.max_steps, record_every=args.record_every,
              **_time_step(args))
    if base is None:
        return None if all(getattr(Loading(), k) == v for k, v in kw.items()) else \
            dataclasses.replace(Loading(), **kw)
    return dataclasses.replace(base, **kw)


def _material(args: argparse.Namespace):
    """Table 2.1's micro-parameters with the bond law's variant of --softening-onset."""
    from jaxdem.physics.materials import Material

    return Material(softening_onset=args.softening_onset)


def _write(ds, path: str | None) -> None:
    """Write a result (atomically) when a path was given, and say so."""
    from jaxdem.common.netcdf import write_netcdf

    if path:
        write_netcdf(ds, path)
        print(f"wrote {path}")


def _watch(args: argparse.Namespace):
    """The loading's checkpoints, estimate line and time limit
    (:class:`jaxdem.labtests.watch.Watch`) from --save-state-every, --save-state-at-peak and
    --max-minutes; the estimate is printed."""
    from jaxdem.labtests.watch import Watch

    minutes = getattr(args, "max_minutes", None)
    return Watch(save_every=getattr(args, "save_state_every", None),
                 save_at_peak=bool(getattr(args, "save_state_at_peak", False)),
                 time_limit_s=None if minutes is None else 60.0 * minutes,
                 say=lambda line: print(f"{args.jx_prog}: {line}", flush=True))


def _finished(args: argparse.Namespace, ds) -> int:
    """Exit status of a single run written to --out: 1, with one line on stderr, for a run
    the time limit stopped (its records kept, ``incomplete = 1``), else 0."""
    why = str(ds.attrs.get("stopped_by", ""))
    if not why.startswith("time limit"):
        return 0
    where = f"what it recorded is in {args.out} (incomplete = 1)" if args.out else \
        "give --out to keep what it recorded"
    print(f"{args.jx_prog}: stopped by --max-minutes {args.max_minutes:g}: "
          f"{why.removeprefix('time limit: ')}; {where}", file=sys.stderr, flush=True)
    return 1


def _report(ds, path: str | None) -> None:
    a = ds.attrs
    print(f"{a['test']} beta={a['beta']} seed={a['seed']}: peak {a['peak_stress_pa'] / 1e6:.2f} "
          f"MPa, E {a['young_modulus_pa'] / 1e9:.2f} GPa, nu {a['poisson_ratio']:.3f}, "
          f"{a['n_particles']} particles, {a['n_bonds']} bonds, {a['steps']} steps, "
          f"{a['n_broken_at_peak']} broken at peak, {a['wall_time_s']:.1f} s")
    _write(ds, path)


def cmd_uniaxial(args: argparse.Namespace) -> int:
    """Unconfined compression or direct tension (``--confining-mpa`` > 0: confined)."""
    from jaxdem.labtests.uniaxial import uniaxial

    ds = uniaxial(_assembly(args), mode=args.mode, beta=args.beta, seed=args.seed,
                  material=_material(args),
                  loading=_loading(args, args.mode), confining=args.confining_mpa * 1e6,
                  progress=True, save_state=args.save_state, from_state=args.from_state,
                  watch=_watch(args))
    _report(ds, args.out)
    return _finished(args, ds)


def cmd_genesis(args: argparse.Namespace) -> int:
    """Make a bonded specimen and save it."""
    args.save_assembly = args.out
    args.assembly = None
    args.specimen = None
    a = _assembly(args)
    print(f"{a.n_particles} particles, {a.n_bonds} bonds, coordination {a.coordination():.2f}, "
          f"porosity {a.info.get('porosity', float('nan')):.3f}; wrote {args.out}")
    if int(a.info.get("equilibrium_reached", 1)) == 0:
        print(f"jaxdem genesis: warning: the genesis did not reach the isotropic stress "
              f"(equilibrium_reached = 0); the tests refuse {args.out} as --assembly",
              file=sys.stderr)
    return 0


def cmd_beta_sweep(args: argparse.Namespace) -> int:
    """UCS and UTS for every beta x seed, in batched calls of --batch-size members."""
    from jaxdem.studies.beta_sweep import beta_sweep

    betas = args.beta  # checked: distinct, each > 0
    summary, _ = beta_sweep(_assembly(args), betas, seeds=args.seeds,
                            loading=_loading(args), progress=True,
                            batch_size=args.batch_size)
    for b in betas:
        ucs = summary.peak_stress.sel(mode="compression", beta=b).mean().item() / 1e6
        uts = summary.peak_stress.sel(mode="tension", beta=b).mean().item() / 1e6
        print(f"beta={b:<8} UCS {ucs:8.2f} MPa  UTS {uts:7.2f} MPa  ratio {ucs / uts:6.2f}")
    _write(summary, args.out)
    return 0


def cmd_envelope(args: argparse.Namespace) -> int:
    """Confined compression and tension at several confinements; Hoek-Brown fit (Table 2.4)."""
    from jaxdem.studies.envelope import failure_envelope

    comp = tuple(c * 1e6 for c in args.compression_confining_mpa)
    tens = tuple(c * 1e6 for c in args.tension_confining_mpa)
    loading = _loading(args)  # None: failure_envelope's own default
    summary, _ = failure_envelope(_assembly(args), beta=args.beta, compression_confining=comp,
                                  tension_confining=tens, seed=args.seed, progress=True,
                                  **({} if loading is None else {"loading": loading}))
    for k in range(summary.sizes["test"]):
        c = summary.confining.values[k] / 1e6
        s3 = summary.sigma3.values[k] / 1e6
        s1 = summary.sigma1.values[k] / 1e6
        print(f"{summary['mode'].values[k]!s:12s} confining {c:6.1f} MPa: sigma3 {s3:8.2f} MPa,"
              f" sigma1 {s1:8.2f} MPa")
    at = summary.attrs
    print(f"Hoek-Brown: m {at['hb_m']:.2f}, s {at['hb_s']:.3f}, "
          f"sigma_c {at['hb_sigma_c_pa'] / 1e6:.2f} MPa; phi {at['friction_angle_deg']:.2f} deg;"
          f" sigma_t {at['sigma_t_pa'] / 1e6:.2f} MPa; ratio {at['strength_ratio']:.2f}")
    _write(summary, args.out)
    return 0


def _brazilian_loading(args: argparse.Namespace):
    """The loading of --loading (quasi-static: --wall-speed-m-per-s; the thesis' rate, at a
    constant speed or strain rate) with the other loading flags."""
    import dataclasses

    from jaxdem.labtests.brazilian import default_loading, thesis_loading

    if args.loading == "quasi-static":
        base = dataclasses.replace(default_loading(), velocity=args.wall_speed_m_per_s)
    else:
        base = thesis_loading(constant_strain_rate=args.loading == "thesis-strain-rate")
    return dataclasses.replace(
        base, ramp_steps=args.ramp_steps,
        stop_fraction=args.stop_fraction, max_steps=args.max_steps,
        record_every=args.record_every, seating_stress=args.seating_stress_mpa * 1e6,
        confine_steps=args.seating_max_steps, wall_friction=args.wall_friction,
        rigid_restraint=bool(args.rigid_restraint), **_time_step(args))


def cmd_brazilian(args: argparse.Namespace) -> int:
    """One Brazilian test: a disk of --diameter-mm between two flat walls."""
    from jaxdem.labtests.brazilian import brazilian
    from jaxdem.specimens.disks import cached_disk

    loading = _brazilian_loading(args)
    a = args.specimen if args.specimen is not None else cached_disk(
        args.assembly_dir, args.dim, args.diameter_mm * 1e-3, args.seed, args.packing,
        thickness=args.thickness_mm * 1e-3)
    ds = brazilian(a, beta=args.beta, seed=args.seed, loading=loading, progress=True,
                   material=_material(args),
                   save_state=args.save_state, from_state=args.from_state, watch=_watch(args))
    at = ds.attrs
    print(f"brazilian {at['dim']}D D={at['diameter_m'] * 1e3:.0f} mm beta={at['beta']} "
          f"seed={at['seed']}: BTS peak {at['bts_peak_pa'] / 1e6:.2f} MPa, initiation "
          f"{at['bts_initiation_pa'] / 1e6:.2f} MPa, scenario {at['scenario']}, strain rate "
          f"{at['strain_rate_per_s']:.3g}/s, kinetic/work at the peak "
          f"{at['kinetic_energy_fraction_at_peak']:.2g}, "
          f"{at['n_particles']} particles, {at['steps']} steps, {at['wall_time_s']:.1f} s")
    _write(ds, args.out)
    return _finished(args, ds)


def _swept(attrs: dict, out: str) -> int:
    """The closing line of a sweep: members, wall time, how many resumed, the file."""
    print(f"{attrs['n_members']} members in {attrs['wall_time_s']:.0f} s "
          f"({attrs['members_resumed']} resumed); wrote {out}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """A β × D map of Brazilian tests as batched calls (sharded over the CPU's cores, or on
    Dask workers with --workers/--scheduler); ``sweep bending`` a kind × D × β size series of
    the bending tests (:func:`_sweep_bending`); ``sweep notched-beam``, ``sweep
    weibull-tension`` and ``sweep scratch`` their studies (:func:`_sweep_notched_beam`,
    :func:`_sweep_weibull`, :func:`_sweep_scratch`)."""
    if args.workers == 0 and args.scheduler is None and args.cpu_devices > 1:
        import jax

        # one XLA CPU device per core, before JAX starts: the batch is sharded over them
        try:
            jax.config.update("jax_num_cpu_devices", args.cpu_devices)
        except RuntimeError:  # JAX already started in this process (called from Python)
            print(f"jaxdem: JAX is already running; the batch is sharded over its "
                  f"{jax.local_device_count()} device(s), not {args.cpu_devices}",
                  file=sys.stderr)
    if args.test == "bending":
        return _sweep_bending(args)
    if args.test == "notched-beam":
        return _sweep_notched_beam(args)
    if args.test == "weibull-tension":
        return _sweep_weibull(args)
    if args.test == "scratch":
        return _sweep_scratch(args)
    from jaxdem.studies.maps import plan, sweep

    diameters = [d * 1e-3 for d in args.diameter_mm]
    members = plan(args.dim, args.beta, diameters, args.seeds)
    ds = sweep(members, args.out, args.assembly_dir, workers=args.workers,
               scheduler=args.scheduler, loading=_brazilian_loading(args),
               batch_size=args.batch_size, progress=args.workers == 0, packing=args.packing)
    for b in ds.beta.values:
        for d in ds.diameter.values:
            sel = ds.sel(beta=b, diameter=d)
            print(f"beta={b:g} D={d * 1e3:.0f} mm: BTS peak "
                  f"{float(sel.bts_peak.mean()) / 1e6:.2f} MPa (mean of {ds.sizes['seed']}), "
                  f"initiation {float(sel.bts_initiation.mean()) / 1e6:.2f} MPa, scenarios "
                  f"{' '.join(str(v) for v in sel.scenario.values)}")
    return _swept(ds.attrs, args.out)


def _sweep_bending(args: argparse.Namespace) -> int:
    """``sweep bending``: kind x D x beta x seed of the bending tests as batched calls, one
    dataset (jaxdem.studies.bending_sweep); prints the nominal strength per cell."""
    import dataclasses

    import numpy as np

    from jaxdem.labtests.bending import default_loading
    from jaxdem.studies import bending_sweep

    loading = dataclasses.replace(
        default_loading(args.kind[0]), velocity=args.load_speed_m_per_s,
        ramp_steps=args.ramp_steps,
        stop_fraction=args.stop_fraction, max_steps=args.max_steps,
        record_every=args.record_every, wall_friction=args.wall_friction,
        rigid_restraint=bool(args.rigid_restraint), **_time_step(args))
    layout = bending_sweep.Layout(
        lam=args.lam, load_width=None if args.load_width_mm is None else
        args.load_width_mm * 1e-3, outer_supports=not args.no_outer_supports,
        outer_overhang=None if args.overhang_mm is None else args.overhang_mm * 1e-3)
    members = bending_sweep.plan(args.kind, [d * 1e-3 for d in args.depth_mm], args.beta,
                                 args.seeds)
    ds = bending_sweep.sweep(members, args.out, args.assembly_dir, layout=layout,
                             loading=loading, batch_size=args.batch_size, progress=True)
    for k in ds.kind.values:
        for b in ds.beta.values:
            for d in ds.depth.values:
                sel = ds.sel(kind=k, beta=b, depth=d)
                s = sel.nominal_strength.values / 1e6
                print(f"{k} beta={b:g} D={d * 1e3:g} mm S={float(np.nanmean(sel.span)) * 1e3:.4g}"
                      f" mm: nominal strength {np.nanmean(s):.3f} MPa (seeds "
                      f"{' '.join(f'{v:.3f}' for v in s)}), peak load "
                      f"{float(np.nanmean(sel.peak_load)) / 1e3:.1f} kN/m, broken at the peak "
                      f"{' '.join(str(int(v)) for v in sel.n_broken_at_peak.values)}, "
                      f"stopped by {' / '.join(str(v) for v in sel.stopped_by.values)}")
                lost = [int(v) for v, s in zip(sel.seed.values,
                                               sel.load_lost_without_fracture.values,
                                               strict=True) if s == 1]
                if lost:
                    print(f"  seeds {' '.join(map(str, lost))}: the load fell away with too "
                          f"few bonds broken for a fracture (the beam gave way on its "
                          f"stripes): no strength of the material")
    return _swept(ds.attrs, args.out)


def _sweep_notched_beam(args: argparse.Namespace) -> int:
    """``sweep notched-beam``: notch x beta x bond strengths x seed of Appendix A's notched
    beam as batched calls, one dataset (jaxdem.studies.notched_beam_sweep); prints the peak
    and the FPZ at the peak per cell."""
    import dataclasses

    import numpy as np

    from jaxdem.labtests.notched_beam import default_loading
    from jaxdem.studies import notched_beam_sweep as nbs

    loading = dataclasses.replace(
        default_loading(), velocity=args.load_speed_m_per_s, ramp_steps=args.ramp_steps,
        stop_fraction=args.stop_fraction, max_steps=args.max_steps,
        record_every=args.record_every, wall_friction=args.wall_friction, **_time_step(args))
    mm = lambda v: None if v is None else v * 1e-3  # noqa: E731
    layout = nbs.Layout(span=mm(args.span_mm), nose_radius=mm(args.nose_radius_mm),
                        refine_level=args.refine_level, phi=args.phi)
    beams = nbs.Beams(assembly=args.specimen) if args.specimen is not None else nbs.Beams(
        assembly_dir=args.assembly_dir, length=args.length_mm * 1e-3,
        depth=args.depth_mm[0] * 1e-3,
        thickness=args.thickness_mm * 1e-3 if args.dim == 3 else None)
    members = nbs.plan([v * 1e-3 for v in args.notch_depth_mm],
                       [v * 1e-3 for v in args.notch_width_mm], args.beta,
                       [v * 1e6 for v in args.normal_strength_mpa], args.strength_ratio,
                       args.seeds)
    ds = nbs.sweep(members, args.out, beams, layout=layout, loading=loading,
                   batch_size=args.batch_size, progress=True)
    unit, scale = ("kN/m", 1e-3) if ds.attrs["dim"] == 2 else ("N", 1.0)
    for a in ds.notch_depth.values:
        for w in ds.notch_width.values:
            for b in ds.beta.values:
                for sn in ds.normal_strength.values:
                    for r in ds.strength_ratio.values:
                        sel = ds.sel(notch_depth=a, notch_width=w, beta=b,
                                     normal_strength=sn, strength_ratio=r)
                        f = lambda v: " ".join(f"{x:.2f}" for x in np.ravel(v))  # noqa: E731
                        print(f"a={a * 1e3:g} w={w * 1e3:g} mm beta={b:g} sigma_c="
                              f"{sn / 1e6:g} MPa ratio={r:g}: peak "
                              f"{f(sel.peak_load.values * scale)} {unit}, CMOD at the peak "
                              f"{f(sel.cmod_at_peak.values * 1e6)} um, FPZ at the peak width "
                              f"{f(sel.peak_fpz_width.values * 1e3)} mm, length "
                              f"{f(sel.peak_fpz_length.values * 1e3)} mm, AE events "
                              f"{' '.join(str(int(v)) for v in sel.ae_total_count.values)}, "
                              f"stopped by {' / '.join(str(v) for v in sel.stopped_by.values)}")
    return _swept(ds.attrs, args.out)


def _sweep_weibull(args: argparse.Namespace) -> int:
    """``sweep weibull-tension``: Section 3.7.3's direct-tension size series, W x sample, one
    batched call per width (jaxdem.studies.weibull_tension); prints the UTS per width and
    the size-effect tests."""
    import dataclasses

    from jaxdem.labtests.uniaxial import default_loading
    from jaxdem.studies import weibull_tension as wt

    loading = dataclasses.replace(
        default_loading("tension"), velocity=args.grip_speed_m_per_s,
        ramp_steps=args.ramp_steps, stop_fraction=args.stop_fraction,
        max_steps=args.max_steps, record_every=args.record_every, **_time_step(args))
    members = wt.plan([w * 1e-3 for w in args.widths_mm], args.samples)
    parent = wt.cached_parent(args.assembly_dir, args.parent_width_mm * 1e-3,
                              args.parent_height_mm * 1e-3, args.parent_seed, progress=True)
    print(f"parent {parent.info['file']}: {parent.n_particles} particles, "
          f"{parent.n_bonds} bonds")
    ds = wt.sweep(members, args.out, parent, scale=args.weibull_scale_mpa * 1e6,
                  shape=args.weibull_shape, seed=args.sample_seed, loading=loading,
                  batch_size=args.batch_size, progress=True)
    for k, w in enumerate(ds.width.values):
        s = ds.uts.values[k] / 1e6
        print(f"W={w * 1e3:g} mm: UTS {ds.uts_mean.values[k] / 1e6:.3f} +- "
              f"{ds.uts_std.values[k] / 1e6:.3f} MPa (CV {ds.uts_cv.values[k]:.3f}; samples "
              f"{' '.join(f'{v:.3f}' for v in s)}), "
              f"{int(ds.n_particles.values[k].mean())} particles, stopped by "
              f"{' / '.join(sorted(set(str(v) for v in ds.stopped_by.values[k])))}")
    at = ds.attrs
    print(f"size effect: slope of log UTS on log W {at['size_effect_slope']:.3f} (95 % CI "
          f"{at['size_effect_slope_ci95_low']:.3f} to {at['size_effect_slope_ci95_high']:.3f}, "
          f"p = {at['size_effect_slope_p']:.3g}); ANOVA across widths F = "
          f"{at['size_effect_anova_f']:.3g}, p = {at['size_effect_anova_p']:.3g}: "
          f"{at['size_effect']} at the {at['size_effect_level']:g} level")
    return _swept(at, args.out)


def _sweep_scratch(args: argparse.Namespace) -> int:
    """``sweep scratch``: depth x width x material x seed of the scratch test as batched
    calls, one dataset (jaxdem.studies.scratch_sweep); prints the window means per cell and
    each material's E-S cutting point."""
    import dataclasses
    import json

    import numpy as np

    from jaxdem.labtests.scratch import default_loading
    from jaxdem.studies import scratch_sweep

    loading = dataclasses.replace(default_loading(args.speed_m_per_s),
                                  ramp_steps=args.ramp_steps, max_steps=args.max_steps,
                                  record_every=args.record_every, **_time_step(args))
    box = scratch_sweep.PRISM_SIZE if args.specimen is not None else (
        args.length_mm * 1e-3, args.prism_width_mm * 1e-3, args.height_mm * 1e-3)
    ds = scratch_sweep.sweep(args.scratch_members, args.out, prism=args.specimen,
                             assembly_dir=args.assembly_dir, size=box, cut=args.scratch_cut,
                             loading=loading, batch_size=args.batch_size, progress=True)
    lo, hi = ds.attrs["window_start_m"] * 1e3, ds.attrs["window_end_m"] * 1e3

    def mean(v) -> float:  # over the seeds; NaN where no seed has a value
        x = np.asarray(v.values, float)
        return float(np.nanmean(x)) if np.isfinite(x).any() else float("nan")

    for mat in ds.material.values:
        for d in ds.depth.values:
            for w in ds.width.values:
                sel = ds.sel(material=mat, depth=d, width=w)
                print(f"scratch {ds.attrs['cutter']} {mat} d={d * 1e3:g} mm w={w * 1e3:g} mm: "
                      f"over {lo:g}-{hi:g} mm F_h {mean(sel.mean_force_h) / 1e3:.3f} kN, F_v "
                      f"{mean(sel.mean_force_v) / 1e3:.3f} kN, E "
                      f"{mean(sel.specific_energy) / 1e6:.2f} MPa, S "
                      f"{mean(sel.drilling_strength) / 1e6:.2f} MPa, F_h std/mean "
                      f"{mean(sel.force_h_cv):.3f} (mean of {ds.sizes['seed']} seeds); broken "
                      f"{' '.join(str(int(v)) for v in sel.n_broken_end.values)}, stopped by "
                      f"{' / '.join(str(v) for v in sel.stopped_by.values)}")
                if np.isfinite(np.asarray(sel.layer_thickness.values, float)).any():
                    print(f"  its layer: mean F_h over 10-80 mm "
                          f"{mean(sel.mean_force_h_5_6) / 1e3:.3f} kN; valley within 10-70 "
                          f"mm: dip {mean(sel.valley_dip) / 1e3:.3f} kN, length "
                          f"{mean(sel.valley_length) * 1e3:.1f} mm, bottom at "
                          f"{mean(sel.valley_bottom) * 1e3:.1f} mm (mean of the seeds)")
    for mat, fit in json.loads(ds.attrs["es_fit_json"]).items():
        if "error" in fit:
            print(f"E-S diagram {mat}: no cutting point ({fit['error']})")
        else:
            print(f"E-S diagram {mat}: cutting point S* {fit['S_star'] / 1e6:.2f} MPa, "
                  f"E* = epsilon {fit['E_star'] / 1e6:.2f} MPa, zeta {fit['zeta']:.3f} "
                  f"({len(fit['lines'])} friction lines)")
    return _swept(ds.attrs, args.out)


def cmd_merge(args: argparse.Namespace) -> int:
    """Merge maps run separately (other diameters, β or seeds of one test) into one file."""
    from jaxdem.common.netcdf import write_netcdf
    from jaxdem.common.refusal import Refusal
    from jaxdem.studies.maps import merge_maps

    maps = args.map_datasets  # read by the checks
    try:
        ds = merge_maps(maps)
    except ValueError as e:
        raise Refusal(f"MAP: {e}", "MAP") from None
    write_netcdf(ds, args.out)
    print(f"{ds.attrs['n_members']} members (beta {', '.join(f'{b:g}' for b in ds.beta.values)}"
          f"; D {', '.join(f'{d * 1e3:g}' for d in ds.diameter.values)} mm; "
          f"{ds.sizes['seed']} seeds) from {len(maps)} maps; wrote {args.out}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """Draw what FILE holds: a test result (stress-strain or load-displacement; for a
    compression or tension test the axial, lateral and volumetric strain curve; the
    micro-crack map in mm, tension and shear cracks coloured apart, with the specimen outline
    where the file places it); a map (``jaxdem sweep``: BTS against D, in MPa and
    normalised, the size effect on log-log axes against D/d (``--mean-diameter-mm``) with
    Bazant's law fitted per beta, and the failure-mechanism map); an assembly (particles and
    bonds); a beta-sweep summary (UCS, UTS and UCS/UTS against beta); an envelope (sigma1
    against sigma3 and its Hoek-Brown curve); a notched beam (force against CMOD, the
    damaged-bond cloud coloured by onset, the AE energy histogram); a scratch test (the
    cutter forces against the cutting distance, the force histogram, the power spectrum and
    the crack map along the cut)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jaxdem.plots.figures import (
        NOTCHED_BEAM,
        SCRATCH,
        assembly_figure,
        beta_sweep_figure,
        bts_size_effect,
        envelope_figure,
        failure_map,
        notched_beam_figure,
        result_crack_map,
        save_figure,
        scratch_figure,
        stress_strain,
        volumetric_figure,
    )

    ds = args.dataset  # read by the checks
    out = args.out  # FILE's stem + .png unless given (the checks)
    kind = getattr(args, "plot_kind", "result")  # set by the checks
    if kind == "map":  # jaxdem sweep
        fig, ax = plt.subplots(2, 2, figsize=(13, 9.5))
        ax = ax.ravel()
        bts_size_effect(ds, ax=ax[0], normalise=False)
        ax[0].set_title("peak BTS (seed mean and range)")
        bts_size_effect(ds, ax=ax[1])
        ax[1].set_title("size effect (Figures 3.14-3.17)")
        mm = getattr(args, "mean_diameter_mm", None)
        _, fits = bts_size_effect(ds, ax=ax[2], normalise=False, log=True, fit=True,
                                  d_mean=None if mm is None else mm * 1e-3)
        ax[2].set_title("size effect, log-log, Bazant's law per beta")
        failure_map(ds, ax=ax[3])
        ax[3].set_title("failure mechanisms (Figure 3.3)")
        fig.tight_layout()
        for b, f in fits.items():
            print(f"beta = {b:g}: Bazant B f_t = {f['bft_pa'] / 1e6:.4g} MPa, "
                  f"D_0 = {f['d0_m'] * 1e3:.4g} mm")
    elif kind == "assembly":
        fig, ax = plt.subplots(figsize=(7, 7))
        assembly_figure(ds, ax=ax)
        fig.tight_layout()
    elif kind == "beta-sweep":
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
        beta_sweep_figure(ds, axes=axes)
        fig.tight_layout()
    elif kind == "envelope":
        fig, ax = plt.subplots(figsize=(7, 5.5))
        envelope_figure(ds, ax=ax)
        fig.tight_layout()
    elif ds.attrs.get("test") == NOTCHED_BEAM:
        fig, axes = plt.subplots(1, 3, figsize=(17, 5))
        notched_beam_figure(ds, axes=axes)
        fig.tight_layout()
    elif ds.attrs.get("test") == SCRATCH:
        fig, axes = plt.subplots(2, 2, figsize=(13, 9.5))
        scratch_figure(ds, axes=axes.ravel())
        fig.tight_layout()
    else:
        brazilian = ds.attrs.get("test") == "brazilian"
        if brazilian:
            fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
            ax1.plot(ds.displacement * 1e3, ds.nominal_stress / 1e6,
                     label=f"beta = {ds.attrs.get('beta')}, scenario {ds.attrs.get('scenario')}")
            ax1.set_xlabel("wall approach [mm]")
            ax1.set_ylabel("2P/(pi D t) [MPa]")
            ax1.legend(loc="best", framealpha=0.8, fontsize="small")
        else:
            fig, (ax1, axv, ax2) = plt.subplots(1, 3, figsize=(17, 5))
            stress_strain(ds, ax=ax1, label=f"beta = {ds.attrs.get('beta')}")
            volumetric_figure(ds, ax=axv)
            axv.set_title("volumetric strain")
        if ds.sizes.get("crack", 0):
            # the 3D Brazilian slice lies along z: its crack map is drawn in the disk's x-y
            # plane; a 3D uniaxial cylinder (axis z) on x-z
            result_crack_map(ds, ax=ax2)
        else:
            ax2.set_title("0 micro-cracks")
        fig.tight_layout()
        if ax2.get_legend() is not None:  # the crack modes' legend, under the crack map
            fig.subplots_adjust(bottom=max(fig.subplotpars.bottom, 0.2),
                                top=min(fig.subplotpars.top, 0.92))
    save_figure(fig, out)
    plt.close(fig)
    print(f"wrote {out}")
    return 0


def cmd_export_vtk(args: argparse.Namespace) -> int:
    """ParaView (.vtu) files of an assembly or a test result (jaxdem.plots.vtk)."""
    from jaxdem.plots.vtk import export_vtk

    # existing files were refused before this unless --force (the checks)
    written = export_vtk(args.file, args.out_dir, overwrite=True)
    for path in written:
        print(f"wrote {path}")
    if written.note:
        print(written.note)
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from jaxdem.bench.throughput import pin_to_cores, run_bench

    # the map part runs its sweep command on every core this process was started with
    cores = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    if not args.all_cores:
        if hasattr(os, "sched_setaffinity"):
            pin_to_cores(1)
        else:  # macOS, Windows: no affinity to set
            print("jaxdem bench: this system cannot pin a process to one core; running on "
                  "all of them (as with --all-cores)", file=sys.stderr)
    parts = tuple(args.parts)
    records = run_bench(quick=args.quick, json_path=args.json, peer=args.peer, parts=parts,
                        peer_quick=False if args.peer_full else None,
                        map_options={"assembly_dir": args.assembly_dir, "cores": cores,
                                     "out": args.map_out})
    if args.markdown:
        from jaxdem.bench.throughput import machine, markdown_table
        from jaxdem.bench.time_steps import time_step_table

        text = f"Machine: {machine()}\n\n" + markdown_table(records)
        steps = time_step_table(records)
        if steps:
            text += "\n\n" + steps
        tmp = args.markdown + ".tmp"
        with open(tmp, "w") as fh:
            fh.write(text)
        os.replace(tmp, args.markdown)
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Calibrate the micro-parameters to the four targets; write the calibration file."""
    from jaxdem.specimens import shipped
    from jaxdem.specimens.assembly import load
    from jaxdem.studies.calibrate import Micro, Targets, calibrate

    a = args.specimen
    if a is None:
        name = "rect2d_60x120mm_seed0.nc" if args.dim == 2 else "cyl3d_40x80mm_seed0.nc"
        a = load(shipped.shipped_path(name))
    beta = None if args.beta in (None, "auto") else float(args.beta)
    targets = Targets(args.e_gpa * 1e9, args.nu, args.ucs_mpa * 1e6, args.uts_mpa * 1e6)
    sigma = 2.0 * targets.uts
    start = Micro(ratio=args.stiffness_ratio, sigma_c=sigma, tau_c=args.shear_ratio * sigma,
                  beta=0.1 if beta is None else beta)
    ds = calibrate(a, targets, beta=beta, seeds=args.seeds, tolerance=args.tolerance,
                   max_simulations=args.max_simulations, start=start, progress=True)
    at = ds.attrs
    print(f"{'converged' if at['converged'] else 'NOT converged'} in {at['simulations']} "
          f"simulations, {at['wall_time_s']:.0f} s: E_c = Ebar_c = {at['e_c_pa'] / 1e9:.2f} "
          f"GPa, kn/ks = {at['ratio']:.3f}, sigma_c = {at['sigma_c_pa'] / 1e6:.2f} MPa, "
          f"tau_c = {at['tau_c_pa'] / 1e6:.2f} MPa, beta = {at['beta']:g}")
    for key, scale, unit in (("young_modulus", 1e9, "GPa"), ("poisson_ratio", 1.0, ""),
                             ("ucs", 1e6, "MPa"), ("uts", 1e6, "MPa")):
        target = (f"target {at['target_' + key] / scale:.4g}, "
                  f"{100 * at[key + '_error']:+.1f} %" if "target_" + key in at
                  else "not a target")
        print(f"  {key}: {at[key + '_mean'] / scale:.4g} +- {at[key + '_std'] / scale:.2g} "
              f"{unit} ({target})")
    _write(ds, args.out)
    return 0 if at["converged"] else 1



def cmd_bending(args: argparse.Namespace) -> int:
    """One bending test (Chapter IV): a beam of --length-mm x --depth-mm made by the genesis
    (kept in --assembly-dir) or read from --assembly."""
    import dataclasses

    from jaxdem.labtests.bending import bending, default_loading
    from jaxdem.specimens.beams import cached_beam

    loading = dataclasses.replace(
        default_loading(args.kind), velocity=args.load_speed_m_per_s, ramp_steps=args.ramp_steps,
        stop_fraction=args.stop_fraction, max_steps=args.max_steps,
        record_every=args.record_every, wall_friction=args.wall_friction,
        rigid_restraint=bool(args.rigid_restraint), **_time_step(args))
    a = args.specimen if args.specimen is not None else cached_beam(
        args.assembly_dir, args.length_mm * 1e-3, args.depth_mm * 1e-3, args.seed,
        progress=True)
    mm = lambda v: None if v is None else v * 1e-3  # noqa: E731
    ds = bending(a, kind=args.kind, span=mm(args.span_mm),
                 lam=args.lam if args.kind == "3pb-rebar" and args.span_mm is None else None,
                 load_width=mm(args.load_width_mm), notch_depth=mm(args.notch_mm),
                 notch_width=args.notch_width_mm * 1e-3 if args.kind == "4pb-notched" else 0.0,
                 support_width=mm(args.support_width_mm),
                 outer_supports=not args.no_outer_supports,
                 outer_overhang=mm(args.overhang_mm), beta=args.beta, seed=args.seed,
                 loading=loading, progress=True, save_state=args.save_state,
                 from_state=args.from_state, watch=_watch(args))
    at = ds.attrs
    print(f"bending {at['kind']} D={at['depth_m'] * 1e3:.0f} mm S={at['span_m'] * 1e3:.0f} mm "
          f"beta={at['beta']} seed={at['seed']}: nominal strength "
          f"{at['nominal_strength_pa'] / 1e6:.2f} MPa ({at['nominal_strength_formula']}), peak "
          f"{at['peak_load_n_per_m'] / 1e3:.1f} kN/m at {at['deflection_at_peak_m'] * 1e3:.3f} "
          f"mm, {at['n_broken_at_peak']} broken at the peak ({at['n_tensile_at_peak']} "
          f"tensile, {at['n_shear_at_peak']} shear), {at['n_unbreakable_bonds']} unbreakable "
          f"bonds, {at['n_particles']} particles, {at['steps']} steps, "
          f"{at['wall_time_s']:.1f} s")
    if at["load_lost_without_fracture"]:
        print("bending: the load fell away with too few bonds broken for a fracture: the beam "
              "gave way on its stripes (load_lost_without_fracture = 1); its peak is no "
              "strength of the material")
    _write(ds, args.out)
    return _finished(args, ds)


def cmd_scratch(args: argparse.Namespace) -> int:
    """One scratch test (Chapter V): a prism of --length-mm x --prism-width-mm x --height-mm
    made by the genesis (kept in --assembly-dir) or read from --assembly."""
    import dataclasses

    from jaxdem.labtests.scratch import default_loading, scratch
    from jaxdem.specimens.prism import cached_prism

    loading = dataclasses.replace(default_loading(args.speed_m_per_s),
                                  max_steps=args.max_steps, record_every=args.record_every)
    a = args.specimen if args.specimen is not None else cached_prism(
        args.assembly_dir, args.length_mm * 1e-3, args.prism_width_mm * 1e-3,
        args.height_mm * 1e-3, args.seed, progress=True)
    mm = lambda v: None if v is None else v * 1e-3  # noqa: E731
    layer = {} if args.layer is None else dict(layer=args.layer,
                                               layer_material=args.layer_material)
    ds = scratch(a, cutter=args.cutter, depth=args.depth_mm * 1e-3, width=mm(args.width_mm),
                 material=args.material, seed=args.seed, loading=loading, progress=True,
                 distance=mm(args.distance_mm), contact_3d=args.contact_3d,
                 kn_factor=args.cutter_stiffness_factor, **layer)
    at = ds.attrs
    if args.layer is not None:
        print(f"layer {at['layer_material']} {at['layer_lo_m'] * 1e3:g}-"
              f"{at['layer_hi_m'] * 1e3:g} mm ({at['n_layer_particles']} particles, "
              f"{at['n_layer_bonds']} bonds): mean F_h over 10-80 mm "
              f"{at['mean_force_h_5_6_n'] / 1e3:.3f} kN; valley of F_h (low-passed at "
              f"{at['valley_cutoff_m'] * 1e3:g} mm) in 10-70 mm: dip "
              f"{at['valley_dip_n'] / 1e3:.3f} kN, length {at['valley_length_m'] * 1e3:.2f} mm")
    print(f"scratch {at['cutter']} {at['material_name']} d={at['depth_m'] * 1e3:g} mm "
          f"w={at['cutter_width_m'] * 1e3:g} mm V={at['cutter_velocity_m_s']:g} m/s: cut "
          f"{at['cut_distance_m'] * 1e3:.2f} mm; mean F_h over 10-70 mm "
          f"{at['mean_force_h_5_3_n'] / 1e3:.3f} kN, E {at['specific_energy_5_3_pa'] / 1e6:.2f} "
          f"MPa, S {at['drilling_strength_5_3_pa'] / 1e6:.2f} MPa; peak F_h "
          f"{at['peak_force_h_n'] / 1e3:.3f} kN; {at['n_particles']} particles, {at['steps']} "
          f"steps, {at['wall_time_s']:.1f} s")
    _write(ds, args.out)
    return _finished(args, ds)


def cmd_notched_beam(args: argparse.Namespace) -> int:
    """Appendix A's 2D notched beam: a beam of --length-mm x --depth-mm made by the genesis
    (kept in --assembly-dir) or read from --assembly, refined around the crack, cut, loaded by
    the cylinder; the force-CMOD curve, the AE catalog and the FPZ at the peak."""
    import dataclasses

    from jaxdem.labtests.notched_beam import default_loading, notched_beam
    from jaxdem.specimens.beams import cached_beam

    loading = dataclasses.replace(
        default_loading(), velocity=args.load_speed_m_per_s, ramp_steps=args.ramp_steps,
        stop_fraction=args.stop_fraction, max_steps=args.max_steps,
        record_every=args.record_every, wall_friction=args.wall_friction)
    a = args.specimen if args.specimen is not None else cached_beam(
        args.assembly_dir, args.length_mm * 1e-3, args.depth_mm * 1e-3, args.seed,
        progress=True, thickness=args.thickness_mm * 1e-3 if args.dim == 3 else None)
    mm = lambda v: None if v is None else v * 1e-3  # noqa: E731
    ds = notched_beam(a, beta=args.beta, span=mm(args.span_mm), crack_depth=mm(args.crack_mm),
                      nose_radius=mm(args.nose_radius_mm), notch_width=args.notch_width_mm
                      * 1e-3, refine_level=args.refine_level, phi=args.phi, seed=args.seed,
                      loading=loading, notch_offset=args.notch_offset_mm * 1e-3,
                      force_balance=args.force_balance, progress=True)
    at = ds.attrs
    peak = (f"{at['peak_load_n_per_m'] / 1e3:.2f} kN/m" if at["dim"] == 2 else
            f"{at['peak_load_n']:.1f} N")
    size = f"T={at['thickness_m'] * 1e3:.1f} " if at["dim"] == 3 else ""
    print(f"notched beam L={at['length_m'] * 1e3:.1f} H={at['depth_m'] * 1e3:.1f} {size}"
          f"S={at['span_m'] * 1e3:.1f} a={at['crack_depth_m'] * 1e3:.2f} mm (s="
          f"{at['notch_offset_m'] * 1e3:.2f} mm) beta={at['beta']} "
          f"seed={at['seed']}: peak {peak} at CMOD "
          f"{at['cmod_at_peak_m'] * 1e3:.4f} mm; at the peak {at['peak_n_events']} AE events "
          f"({at['peak_n_broken']} broken), FPZ width {at['peak_fpz_width_m'] * 1e3:.2f} mm, "
          f"length {at['peak_fpz_length_m'] * 1e3:.2f} mm (E1-E2 events: width "
          f"{at['peak_fpz_e1_e2_width_m'] * 1e3:.2f} mm); at the end {at['ae_total_count']} "
          f"events, {at['ae_total_energy_j'] * 1e3:.3g} mJ, b = {at['ae_b_value']:.3g}; "
          f"{at['n_particles']} particles ({at['n_refined_children']} refined), "
          f"{at['steps']} steps, {at['wall_time_s']:.1f} s")
    _write(ds, args.out)
    return _finished(args, ds)
