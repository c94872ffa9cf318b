"""The flags of every command: each number with its allowed range in the flag's own unit, each
default shown in ``--help``, and argparse's own errors as one line (:class:`Parser`).

Every flag with a default is added with ``default=None`` and its real default kept aside
(:func:`flag`), so that after parsing ``args.given`` says which flags the user gave: a flag that
does not apply is refused only when given (:mod:`jaxdem.cli.checks`), and the real default is
filled in after the checks (:func:`fill_defaults`).
"""

from __future__ import annotations

import argparse
import math
import os
import sys

from jaxdem.common.refusal import Range, Refusal, distinct, number_text
from jaxdem.studies.scratch_samples import LAYERS, MATERIALS, Sample

# The thesis' largest particle radius [mm] (MODEL.md §14.1; the default ``rmax`` of
# jaxdem.specimens.genesis.make_assembly and jaxdem.specimens.disks.disk_specimen): a disk
# needs D > 8 r_max, a 3D slice t >= 4 r_max (disk_specimen); a specimen side is held to the
# disk's floor too (pack_box needs 4 r_max; fewer than four particles across is no specimen).
RMAX_MM = 1.66
SIDE = Range(8 * RMAX_MM, 10_000.0, "mm", low_open=True)  # specimen sides, disk diameters
THICKNESS = Range(4 * RMAX_MM, 10_000.0, "mm")  # and at most the diameter (checks)
BEAM_THICKNESS_MM = 25.0  # Section A.3's 3D notched beam, T of 104 x 30 x 25 mm
SWEEP_DISK_THICKNESS_MM = 10.0  # the 3D slices of a Brazilian sweep (jaxdem.studies.maps)
BETA = Range(0.0, math.inf, low_open=True)  # Setup, thesis_strengths
SEED = Range(0, 2**31 - 1, integer=True)  # Setup
SPEED = Range(0.0, 50.0, "m/s", low_open=True)  # Loading.velocity
RAMP = Range(0, 10**8, "steps", integer=True)  # Loading.ramp_steps
STOP = Range(0.0, 1.0, "of the peak", high_open=True)  # Loading.stop_fraction
MAX_STEPS = Range(1, 10**10, "steps", integer=True)  # Loading.max_steps
SAVE_EVERY = Range(1, 10**10, "steps", integer=True)  # labtests.watch.Watch.save_every
MINUTES = Range(0.0, 10**6, "min", low_open=True)  # labtests.watch.Watch.time_limit_s / 60
RECORD = Range(1, 10**6, "steps", integer=True)  # Loading.record_every
SEATING = Range(0.0, 100.0, "MPa")  # Loading.seating_stress, 1e8 Pa
SEAT_STEPS = Range(1, 10**10, "steps", integer=True)  # Loading.confine_steps
FRICTION = Range(0.0, 10.0)  # Loading.wall_friction
CUTTER_STIFFNESS = Range(0.0, 1e6, low_open=True)  # labtests.scratch.Scratch.kn_factor
CONFINING = Range(0.0, 1000.0, "MPa")  # Uniaxial.confining, 1e9 Pa
TRIAXIAL = Range(0.0, 1000.0, "MPa", low_open=True)  # triaxial(): confining > 0
WORKERS = Range(0, 1024, "processes", integer=True)  # maps.sweep
CPU_DEVICES = Range(1, 1024, "devices", integer=True)
BATCH = Range(1, 100_000, "members", integer=True)  # maps.sweep
SEED_COUNT = Range(1, 2**31 - 1, "seeds", integer=True)
E_GPA = Range(0.001, 10_000.0, "GPa", low_open=True)  # calibrate.Targets: (1e6, 1e13] Pa
NU = Range(0.0, 1.0, low_open=True, high_open=True)  # calibrate.Targets
STRENGTH_MPA = Range(0.0, 10_000.0, "MPa", low_open=True)  # calibrate.Targets, (0, 1e10] Pa
TOLERANCE = Range(0.0, 1.0, "relative", low_open=True, high_open=True)  # calibrate()
MAX_SIMS = Range(8, 100_000, "simulations", integer=True)  # calibrate(): a round and a check
STIFF_RATIO = Range(0.2, 50.0)  # calibrate.ElasticFit clips kn/ks to [0.2, 50]
SHEAR_RATIO = Range(1.0, 1000.0)  # calibrate(): tau_c / sigma_c of the start
GRAIN_MM = Range(0.0, 1000.0, "mm", low_open=True)  # plots.figures.bts_size_effect d_mean
# bench.throughput.PARTS
BENCH_PARTS = ("throughput", "blocks", "batch", "specialisations", "time-steps", "map")
#: the parts run when --parts is not given (``map`` runs a whole map: an hour or more)
BENCH_DEFAULT_PARTS = BENCH_PARTS[:-1]


def usable_cores() -> int:
    """The cores this process may run on (``os.sched_getaffinity`` where it exists: Linux;
    elsewhere, macOS and Windows, ``os.cpu_count()``)."""
    if hasattr(os, "sched_getaffinity"):
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except OSError:
            pass
    return max(1, os.cpu_count() or 1)


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line, ``jaxdem <cmd>: --flag must be …``, on
    stderr with exit status 2 (:func:`refuse`), instead of the usage and the message."""

    def error(self, message: str):  # noqa: D102 (argparse's hook)
        text = " ".join(str(message).split())
        if text.startswith("argument "):
            head, _, rest = text[len("argument "):].partition(": ")
            flag = head.split("/")[-1]
            text = f"{flag} {rest}" if rest.startswith(("must ", "lists ")) else \
                f"{flag}: {rest}"
        refuse(self.prog, text)


class Refused(SystemExit):
    """The exit of a refused command line: status 2, and ``str()`` the one line printed on
    stderr (so ``pytest.raises(SystemExit, match=...)`` can read it)."""

    def __init__(self, line: str, status: int = 2) -> None:
        super().__init__(status)
        self.line = line

    def __str__(self) -> str:
        return self.line


def refuse(prog: str, message: str, status: int = 2):
    """Print ``prog: message`` as one line on stderr and exit with ``status`` (2: refused)."""
    line = f"{prog}: {' '.join(str(message).split())}"
    print(line, file=sys.stderr, flush=True)
    raise Refused(line, status)


def _type(parse, name: str):
    """An argparse ``type`` from ``parse(text)`` raising :class:`Refusal`: the message loses
    its placeholder name, argparse puts the flag's."""

    def convert(text: str):
        try:
            return parse(text)
        except Refusal as e:
            raise argparse.ArgumentTypeError(str(e).removeprefix("FLAG ")) from None

    convert.__name__ = name
    return convert


def number(rng: Range):
    """The argparse type of one number in ``rng`` (``inf`` accepted where ``rng`` allows)."""
    return _type(lambda text: rng.parse("FLAG", text), "number")


def _each(items: list[str], rng: Range, where: str) -> list:
    """Each item of a list parsed in ``rng``; a refusal names the list (``where``)."""
    out = []
    for item in items:
        try:
            out.append(rng.parse("FLAG", item))
        except Refusal as e:
            raise Refusal(f"{e} ({where})") from None
    return out


def numbers(rng: Range):
    """The argparse type of a comma-separated list of distinct numbers, each in ``rng``."""

    def parse(text: str) -> list:
        items = [t.strip() for t in str(text).split(",")]
        if not any(items) or "" in items:
            raise Refusal(f"FLAG must be a comma-separated list of numbers in {rng.text()}, "
                          f"got {text!r}")
        values = _each(items, rng, f"in {text}")
        unit = f" {rng.unit}" if rng.unit else ""
        return distinct("FLAG", values, show=lambda v: number_text(v) + unit)

    return _type(parse, "list")


def seeds(text: str) -> list[int]:
    """``--seeds``: a count N (seeds 0 ... N-1) or a comma list of distinct seeds (``3,4``;
    one seed alone as ``3,``)."""
    t = str(text).strip()
    if "," not in t:
        try:
            n = SEED_COUNT.parse("FLAG", t)
        except Refusal:
            raise Refusal(f"FLAG must be a count N in {SEED_COUNT.text()} (seeds 0 ... N-1) "
                          f"or a comma list of seeds in {SEED.text()} (e.g. 3,4), "
                          f"got {text!r}") from None
        return list(range(n))
    items = [s.strip() for s in t.split(",")]
    if items[-1] == "" and len(items) > 1:
        items = items[:-1]  # '3,': the one seed 3
    if "" in items:
        raise Refusal(f"FLAG must be a comma list of seeds in {SEED.text()} (e.g. 3,4), "
                      f"got {text!r}")
    return distinct("FLAG", _each(items, SEED, f"in {text}; a seed list"))


SEEDS = _type(seeds, "seeds")


def _beta_or_auto(text: str):
    """``calibrate --beta``: a number in :data:`BETA`, or 'auto' (None: found from UCS/UTS)."""
    if str(text).strip().lower() == "auto":
        return None
    try:
        return BETA.parse("FLAG", text)
    except Refusal:
        raise Refusal(f"FLAG must be a number in {BETA.text()} or 'auto', got {text!r}") \
            from None


def parts(text: str) -> list[str]:
    """``bench --parts``: distinct names among :data:`BENCH_PARTS`."""
    names = [p.strip() for p in str(text).split(",") if p.strip()]
    if not names:
        raise Refusal(f"FLAG must list parts among {', '.join(BENCH_PARTS)}, got {text!r}")
    for p in names:
        if p not in BENCH_PARTS:
            raise Refusal(f"FLAG must list parts among {', '.join(BENCH_PARTS)}, got {p!r}")
    return distinct("FLAG", names, show=str)


def _show(default) -> str:
    if isinstance(default, (list, tuple)):
        return ",".join(number_text(v) if isinstance(v, (int, float)) else str(v)
                        for v in default)
    if isinstance(default, float | int) and not isinstance(default, bool):
        return number_text(default)
    return str(default)


def flag(q: argparse.ArgumentParser, name: str, help: str, default=None, *,
         rng: Range | None = None, default_text: str | None = None, unit: bool = True,
         **kw) -> None:
    """Add ``name`` to ``q`` with ``default=None`` (so that a given flag can be told from an
    absent one) and its real ``default`` kept in ``q``'s ``defaults`` for
    :func:`fill_defaults`; the help ends with the default (``default_text`` when given, else
    the default in the range's unit) and, for a number, its allowed range."""
    if rng is not None and "type" not in kw:
        kw["type"] = number(rng)
    if default_text is None:
        if default is None:
            default_text = "none"
        else:
            default_text = _show(default)
            if rng is not None and rng.unit and unit:
                default_text += f" {rng.unit}"
    tail = f"; allowed {rng.text()}" if rng is not None else ""
    action = q.add_argument(name, default=None,
                            help=f"{help} (default: {default_text}{tail})".replace("%", "%%"),
                            **kw)
    q.get_default("jx_defaults")[action.dest] = default


def switch(q: argparse.ArgumentParser, name: str, help: str) -> None:
    """A yes/no flag (off unless given)."""
    q.add_argument(name, action="store_true", help=f"{help} (default: off)")


class _Version(argparse.Action):
    """``--version``: ``jaxdem <version> (<commit>)``, the commit read only when asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help=None):
        super().__init__(option_strings, dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from jaxdem import __version__
        from jaxdem.common.provenance import commit

        print(f"jaxdem {__version__} ({commit()})")
        parser.exit()


def _command(sub, name: str, help: str, func) -> argparse.ArgumentParser:
    q = sub.add_parser(name, help=help, description=help)
    q.set_defaults(func=func, jx_defaults={}, jx_prog=q.prog)
    return q


def _out(q: argparse.ArgumentParser, help: str, required: bool = False,
         default_text: str = "not written") -> None:
    if required:
        q.add_argument("--out", required=True, help=f"{help} (required)")
    else:
        flag(q, "--out", help, default_text=default_text)
    switch(q, "--force", "overwrite the output file(s) if they exist (else an existing file "
                         "is refused before any compute)")


def _state_flags(q: argparse.ArgumentParser) -> None:
    flag(q, "--save-state", "write the final state to this netCDF checkpoint (to continue "
                            "with --from-state)", default_text="not written")
    flag(q, "--from-state", "continue the loading from this checkpoint (written by "
                            "--save-state of the same test and specimen): --max-steps more "
                            "steps, or to the stop rule over the new records",
         default_text="none: start from the specimen at rest")
    flag(q, "--save-state-every", "also write the state every this many steps of the loading "
                                  "(a multiple of --record-every) to <stem>.step<k>.nc beside "
                                  "--save-state <stem>.nc, k the step; needs --save-state",
         default_text="none", rng=SAVE_EVERY)
    switch(q, "--save-state-at-peak", "also keep <stem>.peak.nc: the state at the end of the "
                                      "chunk holding the peak record, rewritten as the peak "
                                      "rises; needs --save-state")
    flag(q, "--max-minutes", "stop the loading, keeping its records (incomplete = 1), when "
                             "the time expected for --max-steps, measured on its first chunk, "
                             "exceeds this", default_text="no limit", rng=MINUTES)


def _onset_flag(q: argparse.ArgumentParser) -> None:
    flag(q, "--softening-onset", "the stretch that starts a bond's softening: the centre "
                                 "stretch (Eq. 5 as printed) or the edge stretch with the "
                                 "bending term (PFC's stress check; MODEL.md A04)", "centre",
         choices=("centre", "edge"))


def _specimen_flags(q: argparse.ArgumentParser, genesis_only: bool = False,
                    stop_fraction: float = 0.7, max_steps: int = 400_000) -> None:
    flag(q, "--dim", "2: a W x H rectangle; 3: a D x H cylinder (each made in its own "
                         "container by the genesis)", 2,
         type=int, choices=(2, 3))
    flag(q, "--width-mm", "2D rectangle width", 60.0, rng=SIDE)
    flag(q, "--height-mm", "specimen height", None, rng=SIDE,
         default_text="120 mm in 2D, 80 mm in 3D")
    flag(q, "--diameter-mm", "3D cylinder diameter", 40.0, rng=SIDE)
    flag(q, "--seed", "packing and bond-strength seed", 0, rng=SEED)
    if genesis_only:
        return
    flag(q, "--assembly", "read the specimen from this netCDF file (written by jaxdem "
                          "genesis); then --width-mm, --height-mm, --diameter-mm and "
                          "--save-assembly do not apply, nor --dim unless it is the file's",
         default_text="none: the genesis makes the specimen")
    flag(q, "--save-assembly", "save the specimen the genesis makes to this netCDF file",
         default_text="not saved")
    flag(q, "--platen-speed-m-per-s", "terminal platen (grip) speed", None, rng=SPEED,
         default_text="labtests.uniaxial.default_loading: 0.05 m/s in compression, "
                      "0.0125 m/s in tension")
    flag(q, "--ramp-steps", "steps over which the platens reach their speed", 2000, rng=RAMP)
    flag(q, "--stop-fraction", "stop once the stress has fallen below this fraction of its "
                               "peak", stop_fraction, rng=STOP, unit=False)
    flag(q, "--max-steps", "the most steps of the loading (a multiple of --record-every)",
         max_steps, rng=MAX_STEPS)
    flag(q, "--record-every", "steps between records", 100, rng=RECORD)
    _time_step_flag(q)


def _time_step_flag(q: argparse.ArgumentParser) -> None:
    flag(q, "--time-step", "the critical-step rule the safety factor multiplies: pfc (PFC's "
                           "per-particle estimate, a lower bound; the test's safety factor) or "
                           "spectral (the central differences' own limit 2/omega_max of the "
                           "specimen's springs, at safety 0.5; docs/engine_notes.md)", "pfc",
         choices=("pfc", "spectral"))


def _brazilian_flags(q: argparse.ArgumentParser, sweep: bool = False) -> None:
    flag(q, "--dim", "2: a disk of unit thickness; 3: a slice of --thickness-mm", 2, type=int,
         choices=(2, 3))
    if sweep:
        flag(q, "--thickness-mm", "sweep brazilian: refused when given (a sweep makes its 3D "
                                  "disks 10 mm thick, jaxdem.studies.maps; jaxdem brazilian "
                                  "takes another); sweep notched-beam: the 3D beam's thickness "
                                  "T", None, rng=THICKNESS,
             default_text=f"{SWEEP_DISK_THICKNESS_MM:g} mm disks; {BEAM_THICKNESS_MM:g} mm "
                          "beams (Section A.3)")
    else:
        flag(q, "--thickness-mm", "3D disk thickness (at most the diameter)", 10.0,
             rng=THICKNESS)
    flag(q, "--assembly-dir", "where made disks are kept; a disk found neither there nor "
                              "among the shipped ones is made and saved there", "specimens",
         default_text="./specimens")
    flag(q, "--wall-speed-m-per-s", "terminal speed of each wall (the thesis' V/2)", 0.025,
         rng=SPEED, default_text="0.025 m/s (--loading quasi-static)")
    flag(q, "--loading", "quasi-static: walls at --wall-speed-m-per-s (converged); thesis: "
                         "each wall at 0.644 m/s, V/V_P of the thesis' quasi-static cutter "
                         "(Chapter V) for Table 2.2's material; thesis-strain-rate: the "
                         "thesis' rate scaled by D/280 mm (the same V/D at every size); "
                         "docs/brazilian.md", "quasi-static",
         choices=("quasi-static", "thesis", "thesis-strain-rate"))
    flag(q, "--ramp-steps", "steps over which the walls reach their speed", 2000, rng=RAMP)
    flag(q, "--stop-fraction", "stop once the load has fallen below this fraction of its "
                               "peak (sweep bending --kind 3pb-rebar: 0.3 unless given)", 0.7,
         rng=STOP, unit=False)
    flag(q, "--max-steps", "the most steps of the loading (a multiple of --record-every)",
         1_000_000, rng=MAX_STEPS)
    flag(q, "--record-every", "steps between records", 100, rng=RECORD)
    flag(q, "--packing", "how a missing disk is made: PFC's genesis (the one material of "
                         "every specimen); carved from a dense random packing (pack); or a "
                         "dense random packing made inside the disk's rim (round); pack and "
                         "round are fast but bond across open gaps: another material",
         "genesis",
         choices=("genesis", "pack", "round"))
    flag(q, "--seating-stress-mpa", "nominal stress the disk is first seated at (0: no "
                                    "seating)", 0.02, rng=SEATING)
    flag(q, "--seating-max-steps", "the most steps of the seating (a multiple of "
                                   "--record-every)", 200_000, rng=SEAT_STEPS)
    flag(q, "--wall-friction", "friction coefficient of the loading walls (0: frictionless, "
                               "MODEL.md A16)", 0.5, rng=FRICTION)
    switch(q, "--rigid-restraint", "remove the disk's rigid sideways drift and rolling after "
                                   "every step (frictionless walls resist neither)")
    _time_step_flag(q)


SWEEP_TESTS = ("brazilian", "bending", "notched-beam", "weibull-tension", "scratch")  # cli.checks
BENDING_KINDS = ("3pb-rebar", "4pb-notched", "4pb")  # labtests.bending.KINDS
# sweep --depth-mm: bending's beam depths (SIDE, checks) and scratch's depths of cut
SWEEP_DEPTH = Range(0.0, 10_000.0, "mm", low_open=True)
LAMBDA = Range(0.0, 100.0, low_open=True)  # labtests.bending.Bending.lam
NOTCH_MM = Range(0.0, 10_000.0, "mm", low_open=True)  # and below D/2 (checks)
NOTCH_WIDTH_MM = Range(0.0, 10_000.0, "mm")
STRIPE_MM = Range(0.0, 10_000.0, "mm", low_open=True)


def _bending_parser(sub, func) -> None:
    """``jaxdem bending``: the bending tests of Chapter IV (jaxdem.labtests.bending)."""
    q = _command(sub, "bending", "bending test of a 2D beam (Chapter IV): three-point with a "
                                 "rebar, notched or intact four-point", func)
    flag(q, "--kind", "3pb-rebar: three-point bending, bottom rebar; 4pb-notched: four-point "
                      "bending of a double-notched beam; 4pb: intact four-point bending",
         "3pb-rebar", choices=BENDING_KINDS)
    flag(q, "--depth-mm", "beam depth D (when the genesis makes the beam)", 60.0, rng=SIDE)
    flag(q, "--span-mm", "span S: 3pb-rebar between the supports; 4pb kinds between the "
                         "inner load stripe and the inner support", None, rng=STRIPE_MM,
         default_text="3pb-rebar 2 lambda D, 4pb D (D/S = 1), 4pb-notched 0.375 D")
    flag(q, "--lambda", "3pb-rebar: lambda = S/(2D) (instead of --span-mm)", 0.8, rng=LAMBDA,
         dest="lam", unit=False)
    flag(q, "--length-mm", "beam length L (when the genesis makes the beam)", None, rng=SIDE,
         default_text="labtests.bending.default_length: 3pb-rebar S + w_s + 4 d, 4pb kinds "
                      "S + w + D + 2 w_s + 2 o (o: --overhang-mm)")
    flag(q, "--load-width-mm", "width w of the load stripe (4pb kinds: of the inner stripe "
                               "and support)", None, rng=STRIPE_MM,
         default_text="D/10, at least two mean diameters; 4pb 20 mm")
    flag(q, "--support-width-mm", "width of the supports (4pb kinds: of the outer ones)",
         None, rng=STRIPE_MM, default_text="D/10, at least two mean diameters")
    flag(q, "--notch-mm", "4pb-notched: depth a of each notch (below D/2)", None,
         rng=NOTCH_MM, default_text="D/6")
    flag(q, "--notch-width-mm", "4pb-notched: notch width (0: the bonds crossing it removed)",
         0.0, rng=NOTCH_WIDTH_MM)
    switch(q, "--no-outer-supports", "4pb kinds: without the bottom-left and top-right "
                                     "supports (Section 4.5.2's variant)")
    flag(q, "--overhang-mm", "4pb kinds: beam beyond each outer support's outer edge (a made "
                             "beam is longer by twice it)", None, rng=STRIPE_MM,
         default_text="one mean particle diameter")
    flag(q, "--beta", "softening coefficient beta (inf: brittle, Table 4.1; finite: Table "
                      "2.1's material and Table 2.2's strengths)", math.inf, rng=BETA)
    flag(q, "--seed", "packing and bond-strength seed", 0, rng=SEED)
    flag(q, "--assembly", "read the beam from this netCDF file (2D, along x); then "
                          "--depth-mm, --length-mm and --assembly-dir do not apply",
         default_text="none: the genesis makes the beam")
    flag(q, "--assembly-dir", "where made beams are kept; a beam not found there is made "
                              "and saved there", "specimens", default_text="./specimens")
    flag(q, "--load-speed-m-per-s", "terminal speed of the load stripe", 0.04, rng=SPEED)
    flag(q, "--ramp-steps", "steps over which the stripe reaches its speed", 2000, rng=RAMP)
    flag(q, "--stop-fraction", "stop once the load has fallen below this fraction of its "
                               "peak", None, rng=STOP, unit=False,
         default_text="labtests.bending.default_loading: 0.7; 0.3 for --kind 3pb-rebar")
    flag(q, "--max-steps", "the most steps of the loading (a multiple of --record-every)",
         1_000_000, rng=MAX_STEPS)
    flag(q, "--record-every", "steps between records", 100, rng=RECORD)
    flag(q, "--wall-friction", "friction coefficient of the stripes and supports", 0.5,
         rng=FRICTION)
    switch(q, "--rigid-restraint", "remove the beam's rigid motion along x after every step")
    _time_step_flag(q)
    _state_flags(q)
    _out(q, "netCDF result file")


def bending_kinds(text: str) -> list[str]:
    """``sweep bending --kind``: distinct names among :data:`BENDING_KINDS`."""
    names = [k.strip() for k in str(text).split(",") if k.strip()]
    if not names or any(k not in BENDING_KINDS for k in names):
        bad = next((k for k in names if k not in BENDING_KINDS), text)
        raise Refusal(f"FLAG must list kinds among {', '.join(BENDING_KINDS)}, got {bad!r}")
    return distinct("FLAG", names, show=str)


def _bending_sweep_flags(q: argparse.ArgumentParser) -> None:
    """The flags of ``sweep bending`` beside the Brazilian map's (jaxdem.studies
    .bending_sweep); each is refused with ``sweep brazilian``."""
    flag(q, "--kind", "bending: comma-separated kinds among 3pb-rebar, 4pb-notched, 4pb",
         ["3pb-rebar"], type=_type(bending_kinds, "kinds"))
    flag(q, "--depth-mm", "bending: comma-separated beam depths D (each beam made by the "
                          "genesis, L from labtests.bending.default_length; each in "
                          f"{SIDE.text()}); scratch: comma-separated depths of cut d (each "
                          "below the prism's height)", None, rng=SWEEP_DEPTH,
         type=numbers(SWEEP_DEPTH), default_text="bending 25,50 mm; scratch 5,10 mm")
    flag(q, "--lambda", "bending, 3pb-rebar: lambda = S/(2D) at every depth", 0.8, rng=LAMBDA,
         dest="lam", unit=False)
    flag(q, "--load-width-mm", "bending, 4pb kinds: width w of the inner stripe and support "
                               "at every depth", None, rng=STRIPE_MM,
         default_text="4pb 20 mm, 4pb-notched D/10 and two mean diameters")
    switch(q, "--no-outer-supports", "bending, 4pb kinds: without the bottom-left and "
                                     "top-right supports")
    flag(q, "--overhang-mm", "bending, 4pb kinds: beam beyond each outer support's outer "
                             "edge at every depth", None, rng=STRIPE_MM,
         default_text="one mean particle diameter")
    flag(q, "--load-speed-m-per-s", "bending: terminal speed of the load stripe", 0.04,
         rng=SPEED)


WEIBULL_WIDTH = Range(10.0, 10_000.0, "mm")  # studies.weibull_tension.plan: [0.01, 10] m
SAMPLES = Range(1, 10_000, "samples", integer=True)  # studies.weibull_tension.plan
WEIBULL_SHAPE = Range(0.1, 100.0)  # Eq. 29's m


def _weibull_sweep_flags(q: argparse.ArgumentParser) -> None:
    """The flags of ``sweep weibull-tension`` (jaxdem.studies.weibull_tension, Section 3.7.3);
    each is refused with the other sweeps."""
    flag(q, "--widths-mm", "weibull-tension: comma-separated sample widths W (H = 2W), each "
                           "cropped from the parent", [float(w) for w in range(40, 181, 20)],
         rng=WEIBULL_WIDTH, type=numbers(WEIBULL_WIDTH))
    flag(q, "--samples", "weibull-tension: samples per width, each at a random position",
         5, rng=SAMPLES)
    flag(q, "--parent-width-mm", "weibull-tension: width of the parent rectangle (made by "
                                 "the genesis, or shipped)", 200.0, rng=SIDE)
    flag(q, "--parent-height-mm", "weibull-tension: height of the parent rectangle", 400.0,
         rng=SIDE)
    flag(q, "--parent-seed", "weibull-tension: packing seed of the parent", 0, rng=SEED)
    flag(q, "--sample-seed", "weibull-tension: seed of the crop positions and of the bond "
                             "strengths drawn per sample", 0, rng=SEED)
    flag(q, "--weibull-scale-mpa", "weibull-tension: Eq. 29's scale of the normal bond "
                                   "strength", 110.0, rng=STRENGTH_MPA)
    flag(q, "--weibull-shape", "weibull-tension: Eq. 29's shape m", 1.5, rng=WEIBULL_SHAPE)
    flag(q, "--grip-speed-m-per-s", "weibull-tension: terminal speed of each grip", 0.0125,
         rng=SPEED)


SCRATCH_CUTTERS = ("box", "L")  # labtests.cutter.CUTTERS
SCRATCH_MATERIALS = MATERIALS  # studies.scratch_samples: labtests.scratch.scratch_material
LAYER_MATERIALS = LAYERS  # studies.scratch_samples: Table 5.7's middle layers
CUT_MM = Range(0.0, 10_000.0, "mm", low_open=True)  # and below the prism's sides (checks)
CUT_SPEED = Range(0.0, 50.0, "m/s", low_open=True)


def _scratch_parser(sub, func) -> None:
    """``jaxdem scratch``: the scratch (rock-cutting) test of Chapter V
    (jaxdem.labtests.scratch)."""
    q = _command(sub, "scratch", "scratch (rock-cutting) test of a 3D prism (Chapter V)", func)
    flag(q, "--cutter", "L: rake face and bottom, debris removed; box: six walls, pile-up "
                        "kept", "L", choices=SCRATCH_CUTTERS)
    flag(q, "--depth-mm", "depth of cut d (below the prism's height)", 10.0, rng=CUT_MM)
    flag(q, "--width-mm", "cutter width w (at most the prism's width)", None, rng=CUT_MM,
         default_text="the prism's width (a slab cut)")
    flag(q, "--speed-m-per-s", "cutter speed V_x", 5.0, rng=CUT_SPEED)
    flag(q, "--material", "S1 (Table 5.7), M1 or M2 (Table 5.1)", "S1",
         choices=SCRATCH_MATERIALS)
    flag(q, "--length-mm", "prism length L along the cut (when the genesis makes it)", 100.0,
         rng=SIDE)
    flag(q, "--height-mm", "prism height H (when the genesis makes it)", 50.0, rng=SIDE)
    flag(q, "--prism-width-mm", "prism width W (when the genesis makes it)", 25.0, rng=SIDE)
    flag(q, "--distance-mm", "cutting distance to run (below the prism's length)", None,
         rng=CUT_MM, default_text="0.8 L")
    flag(q, "--seed", "packing and bond-strength seed", 0, rng=SEED)
    flag(q, "--assembly", "read the prism from this netCDF file (3D, x along the cut, z up); "
                          "then --length-mm, --height-mm, --prism-width-mm and "
                          "--assembly-dir do not apply",
         default_text="none: the genesis makes the prism")
    flag(q, "--assembly-dir", "where made prisms are kept; a prism not found there is made "
                              "and saved there", "specimens", default_text="./specimens")
    flag(q, "--max-steps", "the most steps of the cut (a multiple of --record-every)",
         10_000_000, rng=MAX_STEPS)
    flag(q, "--record-every", "steps between records", 50, rng=RECORD)
    flag(q, "--layer-material", "a middle layer of this material across the cut (Section "
                                "5.6; Table 5.7's hard or soft layer)", None,
         choices=LAYER_MATERIALS, default_text="none: a homogeneous prism")
    flag(q, "--layer-thickness-mm", "the middle layer's thickness t along the cut (with "
                                    "--layer-material)", 20.0, rng=CUT_MM)
    flag(q, "--layer-centre-mm", "the middle layer's centre along the cut (with "
                                 "--layer-material; inside the prism)", None, rng=CUT_MM,
         default_text="L/2")
    flag(q, "--contact-3d", "the point-contact convention: series 4E_c R_A R_B/(R_A + R_B) "
                            "or literal 2E_c(R_A + R_B) (Eq. 1 as printed, PFC3D's ball "
                            "stiffness)", "series", choices=("series", "literal"))
    flag(q, "--cutter-stiffness-factor", "the cutter walls' normal stiffness over the "
                                         "particles' own (Section 5.2: two orders of "
                                         "magnitude); the time step follows it", 100.0,
         rng=CUTTER_STIFFNESS)
    _out(q, "netCDF result file")


def scratch_materials(text: str) -> list[str]:
    """``sweep scratch --material``: distinct samples, each a material among
    :data:`SCRATCH_MATERIALS`, alone or with a middle layer of :data:`LAYER_MATERIALS` and
    its thickness in mm ('S1+soft:20'; :class:`jaxdem.studies.scratch_samples.Sample`)."""
    names = [k.strip() for k in str(text).split(",") if k.strip()]
    if not names:
        raise Refusal(f"FLAG must list materials among {', '.join(SCRATCH_MATERIALS)}, got "
                      f"{text!r}")
    out = []
    for k in names:
        try:
            out.append(Sample.parse(k).name)
        except ValueError as e:
            raise Refusal(f"FLAG {k!r}: a material among {', '.join(SCRATCH_MATERIALS)}, "
                          f"alone or with a layer among {', '.join(LAYER_MATERIALS)} and "
                          f"its thickness in mm, (0, 10000] mm, as S1+soft:20 ({e})") from None
    return distinct("FLAG", out, show=str)


WINDOW_MM = Range(0.0, 10_000.0, "mm")  # studies.scratch_sweep.Cut.window


def window_mm(text: str) -> list[float]:
    """``sweep scratch --window-mm``: two cutting distances LO,HI [mm], 0 <= LO < HI."""
    items = [t.strip() for t in str(text).split(",")]
    if len(items) != 2 or "" in items:
        raise Refusal(f"FLAG must be two cutting distances LO,HI in {WINDOW_MM.text()} "
                      f"(e.g. 10,70), got {text!r}")
    lo, hi = _each(items, WINDOW_MM, f"in {text}")
    if not hi > lo:
        raise Refusal(f"FLAG must be LO,HI with HI > LO, in mm, got {text!r}")
    return [lo, hi]


def _scratch_sweep_flags(q: argparse.ArgumentParser) -> None:
    """The flags of ``sweep scratch`` beside the others (jaxdem.studies.scratch_sweep); each
    is refused with the other sweeps. It also reads --depth-mm (the depths of cut),
    --length-mm, --assembly, --seeds, --assembly-dir and the loading's step flags."""
    flag(q, "--cutter", "scratch: L (rake face and bottom, debris removed) or box (six "
                        "walls, pile-up kept); either batched", "L",
         choices=SCRATCH_CUTTERS)
    flag(q, "--width-mm", "scratch: comma-separated cutter widths w (each at most the prism's "
                          "width)", [10.0, 25.0], rng=CUT_MM, type=numbers(CUT_MM))
    flag(q, "--material", "scratch: comma-separated materials among S1 (Table 5.7), M1, M2 "
                          "(Table 5.1), each alone or with a middle layer (Section 5.6) "
                          "hard or soft of thickness T mm centred on the prism, as "
                          "S1+soft:20", ["S1"], type=_type(scratch_materials, "materials"))
    flag(q, "--speed-m-per-s", "scratch: cutter speed V_x", 5.0, rng=CUT_SPEED)
    flag(q, "--distance-mm", "scratch: cutting distance every cut runs to (below the prism's "
                             "length)", None, rng=CUT_MM, default_text="0.8 L")
    flag(q, "--window-mm", "scratch: the averaging window LO,HI of the cutting distance for "
                           "the mean forces, E, S and the signal's statistics (HI at most "
                           "the cutting distance)", [10.0, 70.0],
         type=_type(window_mm, "window"), default_text="10,70 mm (Section 5.3)")
    flag(q, "--height-mm", "scratch: prism height H (when the genesis makes the prisms)",
         50.0, rng=SIDE)
    flag(q, "--prism-width-mm", "scratch: prism width W (when the genesis makes the prisms)",
         25.0, rng=SIDE)


CRACK_MM = Range(0.0, 10_000.0, "mm", low_open=True)  # and below D (checks)
REFINE_LEVEL = Range(0, 4, "levels", integer=True)  # labtests.notched_beam.notched_beam
PHI = Range(0.0, 1.0)  # specimens.refine.split_radii
NOTCH_OFFSET_MM = Range(-10_000.0, 10_000.0, "mm")  # and within S/2 (checks)
BALANCE_TOLERANCE = Range(0.0, 1.0, low_open=True)  # physics.walls.build_walls


NOTCH_DEPTH_MM = Range(0.0, 10_000.0, "mm", low_open=True)  # and below H (checks)
BOND_STRENGTH_MPA = Range(0.0, 10_000.0, "MPa", low_open=True)  # notched_beam_sweep.plan
BOND_STRENGTH_RATIO = Range(0.0, 10_000.0, low_open=True)  # notched_beam_sweep.plan


def _notched_sweep_flags(q: argparse.ArgumentParser) -> None:
    """The flags of ``sweep notched-beam`` beside the others (jaxdem.studies
    .notched_beam_sweep); each is refused with the other sweeps. It also reads --dim,
    --thickness-mm, --depth-mm (the beam's H, one value), --length-mm, --assembly,
    --load-speed-m-per-s, --beta, --seeds and the loading's step flags."""
    flag(q, "--notch-depth-mm", "notched-beam: comma-separated depths a of the initial "
                                "crack from the bottom face (each below H)", None,
         rng=NOTCH_DEPTH_MM, type=numbers(NOTCH_DEPTH_MM), default_text="H/10")
    flag(q, "--notch-width-mm", "notched-beam: comma-separated notch widths (0: the bonds "
                                "crossing it removed, no particle)", [0.0],
         rng=NOTCH_WIDTH_MM, type=numbers(NOTCH_WIDTH_MM))
    flag(q, "--normal-strength-mpa", "notched-beam: comma-separated mean normal bond "
                                     "strengths", None, rng=BOND_STRENGTH_MPA,
         type=numbers(BOND_STRENGTH_MPA), default_text="5 MPa in 2D (Table A.7), 10 MPa in "
                                                       "3D (Table A.1)")
    flag(q, "--strength-ratio", "notched-beam: comma-separated ratios of the mean shear to "
                                "the mean normal bond strength", None,
         rng=BOND_STRENGTH_RATIO, type=numbers(BOND_STRENGTH_RATIO),
         default_text="64 in 2D (Table A.7), 10 in 3D (Table A.1)")
    flag(q, "--span-mm", "notched-beam: span S between the supports", None, rng=STRIPE_MM,
         default_text="146.8/160 L")
    flag(q, "--nose-radius-mm", "notched-beam: radius of the loading cylinder (below S/2)",
         None, rng=STRIPE_MM, default_text="H/6")
    flag(q, "--refine-level", "notched-beam: l of Eqs. 42-43 (0: no refined zone; 2D only)",
         None, rng=REFINE_LEVEL, default_text="2 in 2D, 0 in 3D")
    flag(q, "--phi", "notched-beam: phi of Eq. 42 (1: equal children)", 1.0, rng=PHI,
         unit=False)


def _specimen_sweep_flags(q: argparse.ArgumentParser) -> None:
    """The specimen flags ``sweep notched-beam`` and ``sweep scratch`` share: the length of a
    made beam or prism and an assembly file read for every member."""
    flag(q, "--length-mm", "notched-beam: beam length L; scratch: prism length L along the "
                           "cut (when the genesis makes them)", None, rng=SIDE,
         default_text="notched-beam 160 mm in 2D, 104 mm in 3D; scratch 100 mm")
    flag(q, "--assembly", "notched-beam: read the beam of every seed from this netCDF file "
                          "(x along the beam, y up); scratch: read the prism of every member "
                          "(3D, x along the cut, z up; the seeds then draw the bond strengths "
                          "only); then the size flags and --assembly-dir do not apply",
         default_text="none: the genesis makes one beam or prism per seed")


def _notched_beam_parser(sub, func) -> None:
    """``jaxdem notched-beam``: Appendix A's notched beam (jaxdem.labtests.notched_beam)."""
    q = _command(sub, "notched-beam", "Appendix A's notched three-point bending beam: an "
                                      "initial crack, a loading cylinder, force-CMOD, the AE "
                                      "catalog and the FPZ", func)
    flag(q, "--dim", "2: Section A.4's beam of unit thickness; 3: Section A.3's "
                     "centre-notched beam of --thickness-mm", 2, type=int, choices=(2, 3))
    flag(q, "--length-mm", "beam length L (when the genesis makes the beam)", None, rng=SIDE,
         default_text="160 mm in 2D, 104 mm in 3D")
    flag(q, "--depth-mm", "beam depth H (when the genesis makes the beam)", None, rng=SIDE,
         default_text="60 mm in 2D, 30 mm in 3D")
    flag(q, "--thickness-mm", "3D beam thickness T (when the genesis makes the beam)",
         BEAM_THICKNESS_MM, rng=THICKNESS)
    flag(q, "--span-mm", "span S between the supports", None, rng=STRIPE_MM,
         default_text="146.8/160 L (Section A.4.1's 146.8 mm on 160 mm)")
    flag(q, "--crack-mm", "depth a of the initial crack from the bottom face (below H)",
         None, rng=CRACK_MM, default_text="H/10")
    flag(q, "--notch-width-mm", "width of the notch (0: the bonds crossing it removed, no "
                                "particle)", 0.0, rng=NOTCH_WIDTH_MM)
    flag(q, "--nose-radius-mm", "radius of the loading cylinder (below S/2)", None,
         rng=STRIPE_MM, default_text="H/6")
    flag(q, "--notch-offset-mm", "distance s of the notch from mid-span, + towards +x "
                                 "(Section A.5's eccentric notch: s = zeta S/2; |s| below "
                                 "S/2 less half the notch width)", 0.0, rng=NOTCH_OFFSET_MM)
    flag(q, "--force-balance", "relative tolerance of the loading cylinder's force balance "
                               "(Section A.5: its speed lowered while its load and the "
                               "supports' reactions differ by more)", None,
         rng=BALANCE_TOLERANCE, unit=False, default_text="none: constant speed")
    flag(q, "--refine-level", "l of Eqs. 42-43: each particle of the zone around the crack "
                              "split l times (0: no refined zone; 2D only)", None,
         rng=REFINE_LEVEL, default_text="2 in 2D, 0 in 3D")
    flag(q, "--phi", "phi of Eq. 42 (1: equal children)", 1.0, rng=PHI, unit=False)
    flag(q, "--beta", "softening coefficient beta (Section A.2: 0.1 or inf)", 0.1, rng=BETA)
    flag(q, "--seed", "packing, bond-strength and split seed", 0, rng=SEED)
    flag(q, "--assembly", "read the beam from this netCDF file (2D, along x); then "
                          "--depth-mm, --length-mm and --assembly-dir do not apply",
         default_text="none: the genesis makes the beam")
    flag(q, "--assembly-dir", "where made beams are kept; a beam not found there is made "
                              "and saved there", "specimens", default_text="./specimens")
    flag(q, "--load-speed-m-per-s", "terminal speed of the loading cylinder", 0.04,
         rng=SPEED)
    flag(q, "--ramp-steps", "steps over which the cylinder reaches its speed", 2000,
         rng=RAMP)
    flag(q, "--stop-fraction", "stop once the load has fallen below this fraction of its "
                               "peak", 0.7, rng=STOP, unit=False)
    flag(q, "--max-steps", "the most steps of the loading (a multiple of --record-every)",
         1_000_000, rng=MAX_STEPS)
    flag(q, "--record-every", "steps between records", 100, rng=RECORD)
    flag(q, "--wall-friction", "friction coefficient of the cylinder and supports", 0.5,
         rng=FRICTION)
    _out(q, "netCDF result file")


def build_parser(commands: dict, description: str | None = None) -> Parser:
    """The ``jaxdem`` parser; ``commands`` maps each command name to its function."""
    p = Parser(prog="jaxdem", description=description)
    p.add_argument("--version", action=_Version, help="print jaxdem's version and commit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    d = _command(sub, "demo", "small 2D bonded compression test (the default job)",
                 commands["demo"])
    flag(d, "--width-mm", "block width", 30.0, rng=SIDE)
    flag(d, "--height-mm", "block height", 60.0, rng=SIDE)
    flag(d, "--beta", "softening coefficient beta (inf: brittle)", math.inf, rng=BETA)
    flag(d, "--seed", "packing and bond-strength seed", 0, rng=SEED)
    flag(d, "--platen-speed-m-per-s", "platen speed", 0.05, rng=SPEED)
    flag(d, "--max-steps", "the most steps (a multiple of 200, the demo's record interval)",
         200_000, rng=MAX_STEPS)

    for name, helptext in (("uniaxial", "unconfined compression or direct tension "
                                        "(--confining-mpa > 0: confined)"),
                           ("triaxial", "confined compression or tension (servo lateral "
                                        "stress)")):
        u = _command(sub, name, helptext, commands[name])
        _specimen_flags(u)
        flag(u, "--mode", "compression (platens) or direct tension (grips)", "compression",
             choices=("compression", "tension"))
        flag(u, "--beta", "softening coefficient beta (inf: brittle)", math.inf, rng=BETA)
        if name == "uniaxial":
            flag(u, "--confining-mpa", "lateral stress held by servo walls (0: unconfined)",
                 0.0, rng=CONFINING)
        else:
            flag(u, "--confining-mpa", "lateral stress held by servo walls", 10.0,
                 rng=TRIAXIAL)
        _onset_flag(u)
        _state_flags(u)
        _out(u, "netCDF result file")

    g = _command(sub, "genesis", "make a bonded specimen (netCDF)", commands["genesis"])
    _specimen_flags(g, genesis_only=True)
    _out(g, "netCDF assembly file", required=True)

    s = _command(sub, "beta-sweep", "UCS/UTS against beta as batched calls",
                 commands["beta-sweep"])
    _specimen_flags(s)
    flag(s, "--beta", "comma-separated softening coefficients", [0.015, 0.1, 1.0, math.inf],
         rng=BETA, type=numbers(BETA))
    flag(s, "--seeds", "bond-strength seeds: a count N (seeds 0 ... N-1) or a comma list "
                       "(3,4)", [0], type=SEEDS, default_text="1 (seed 0)")
    flag(s, "--batch-size", "members per batched call", None, rng=BATCH,
         default_text="one per CPU device, 64 on a GPU")
    _out(s, "netCDF summary file")

    e = _command(sub, "envelope", "failure envelope and Hoek-Brown fit (Table 2.4)",
                 commands["envelope"])
    _specimen_flags(e, stop_fraction=0.85, max_steps=200_000)
    flag(e, "--beta", "softening coefficient beta (inf: brittle)", 0.1, rng=BETA)
    flag(e, "--compression-confining-mpa", "confinements of the compression tests (must "
                                           "include 0: the UCS)", [0.0, 10.0, 20.0, 40.0,
                                                                   60.0],
         rng=CONFINING, type=numbers(CONFINING))
    flag(e, "--tension-confining-mpa", "lateral compressions of the tension tests (must "
                                       "include 0: the UTS)", [0.0, 10.0, 30.0, 60.0],
         rng=CONFINING, type=numbers(CONFINING))
    _out(e, "netCDF envelope file")

    bz = _command(sub, "brazilian", "Brazilian test of a disk (Chapter III)",
                  commands["brazilian"])
    _brazilian_flags(bz)
    flag(bz, "--diameter-mm", "disk diameter", 80.0, rng=SIDE)
    flag(bz, "--beta", "softening coefficient beta (inf: brittle)", 0.1, rng=BETA)
    flag(bz, "--seed", "packing and bond-strength seed", 0, rng=SEED)
    flag(bz, "--assembly", "read the disk from this netCDF file; then --diameter-mm, "
                           "--thickness-mm, --packing and --assembly-dir do not apply, nor "
                           "--dim unless it is the file's",
         default_text="none: the disk of --diameter-mm")
    _onset_flag(bz)
    _state_flags(bz)
    _out(bz, "netCDF result file")

    sw = _command(sub, "sweep", "batched maps: 'sweep brazilian' runs beta x D of the "
                                "Brazilian test; 'sweep bending' kind x D x beta of the "
                                "bending tests (Chapter IV); 'sweep notched-beam' notch x "
                                "beta x bond strengths of Appendix A's notched beam; 'sweep "
                                "weibull-tension' the direct-tension size series of Section "
                                "3.7.3; 'sweep scratch' depth x width x material of the "
                                "scratch test (Chapter V)", commands["sweep"])
    sw.add_argument("test", choices=SWEEP_TESTS,
                    help=f"the test of the map: {', '.join(SWEEP_TESTS)} (required)")
    _brazilian_flags(sw, sweep=True)
    flag(sw, "--beta", "comma-separated softening coefficients", None, rng=BETA,
         type=numbers(BETA), default_text="brazilian 0.015,0.1,inf; bending inf")
    flag(sw, "--diameter-mm", "brazilian: comma-separated disk diameters", [40.0, 80.0],
         rng=SIDE, type=numbers(SIDE))
    flag(sw, "--seeds", "packings per cell: a count N (seeds 0 ... N-1) or a comma list "
                        "(3,4) to split a map across jobs", [0], type=SEEDS,
         default_text="1 (seed 0)")
    flag(sw, "--workers", "brazilian: Dask LocalCluster worker processes (0: run in this "
                          "process)", 0, rng=WORKERS)
    cores = usable_cores()
    flag(sw, "--cpu-devices", "in this process on a CPU: XLA CPU devices the batch is "
                              "sharded over", cores, rng=CPU_DEVICES,
         default_text=f"one per usable core, here {cores}")
    flag(sw, "--scheduler", "brazilian: address of a running Dask scheduler",
         default_text="none: run in this process, or on --workers")
    flag(sw, "--batch-size", "members per batched call", None, rng=BATCH,
         default_text="one per CPU device, 64 on a GPU; 1 for sweep scratch --cutter L")
    _bending_sweep_flags(sw)
    _notched_sweep_flags(sw)
    _weibull_sweep_flags(sw)
    _scratch_sweep_flags(sw)
    _specimen_sweep_flags(sw)
    _out(sw, "netCDF map file", required=True)

    mg = _command(sub, "merge", "merge maps run separately into one map file",
                  commands["merge"])
    mg.add_argument("maps", nargs="+", help="map files written by 'jaxdem sweep' (required)")
    _out(mg, "netCDF map file", required=True)

    pl = _command(sub, "plot", "stress-strain curve and crack map of a result file; size "
                               "effect and failure map of a map file", commands["plot"])
    pl.add_argument("file", help="a result file (uniaxial, triaxial, brazilian) or a map "
                                 "file (sweep) (required)")
    flag(pl, "--mean-diameter-mm", "mean particle diameter d of a map's disks: its size "
                                   "effect is drawn on log-log axes against D/d (only for a "
                                   "map file)",
         default_text="the map's own mean_particle_diameter; D in mm where it has none",
         rng=GRAIN_MM)
    _out(pl, "figure file; its suffix picks the format",
         default_text="FILE with its suffix replaced by .png")

    ev = _command(sub, "export-vtk", "ParaView files (.vtu) of an assembly (particles, bonds) "
                                     "or of a test's result (its cracks)",
                  commands["export-vtk"])
    ev.add_argument("file", help="an assembly file (jaxdem genesis) or a result file "
                                 "(uniaxial, triaxial, brazilian) (required)")
    flag(ev, "--out-dir", "folder for the .vtu files (made when absent)",
         default_text="FILE's folder")
    switch(ev, "--force", "overwrite the .vtu files if they exist")

    c = _command(sub, "calibrate", "calibrate E_c = Ebar_c, kn/ks, sigma_c, tau_c (and beta) "
                                   "to E', nu', UCS and UTS targets", commands["calibrate"])
    flag(c, "--dim", "2: the shipped 60 x 120 mm rectangle; 3: the shipped 40 x 80 mm "
                     "cylinder (when no --assembly)", 2, type=int, choices=(2, 3))
    flag(c, "--assembly", "the specimen (netCDF, written by jaxdem genesis)",
         default_text="the shipped specimen of --dim")
    flag(c, "--beta", "softening coefficient beta, or 'auto': found from UCS/UTS with "
                      "tau_c = 10 sigma_c", "auto", type=_type(_beta_or_auto, "beta"),
         default_text="auto")
    flag(c, "--e-gpa", "target Young's modulus E'", None, rng=E_GPA,
         default_text="required")
    flag(c, "--nu", "target Poisson's ratio nu' (absent: not a target, kn/ks kept at "
                    "--stiffness-ratio)", None, rng=NU, default_text="not a target")
    flag(c, "--stiffness-ratio", "kn/ks = kbar_n/kbar_s: the start of the fit, kept when "
                                 "there is no --nu", 4.0, rng=STIFF_RATIO)
    flag(c, "--shear-ratio", "tau_c / sigma_c of the start; kept when --beta is auto",
         10.0, rng=SHEAR_RATIO)
    flag(c, "--ucs-mpa", "target unconfined compressive strength", None, rng=STRENGTH_MPA,
         default_text="required")
    flag(c, "--uts-mpa", "target direct tensile strength (below --ucs-mpa)", None,
         rng=STRENGTH_MPA, default_text="required")
    flag(c, "--seeds", "bond-strength seeds of the final check: a count N (seeds 0 ... N-1) "
                       "or a comma list (3,4)", [0, 1, 2], type=SEEDS,
         default_text="3 (seeds 0, 1, 2)")
    flag(c, "--tolerance", "relative tolerance on each of the four targets", 0.05,
         rng=TOLERANCE, unit=False)
    flag(c, "--max-simulations", "the most simulations in all (one compression or tension "
                                 "run of one member is one)", 30, rng=MAX_SIMS)
    _out(c, "netCDF calibration file", required=True)

    if "bending" in commands:
        _bending_parser(sub, commands["bending"])
    if "scratch" in commands:
        _scratch_parser(sub, commands["scratch"])
    if "notched-beam" in commands:
        _notched_beam_parser(sub, commands["notched-beam"])

    b = _command(sub, "bench", "engine throughput benchmark", commands["bench"])
    switch(b, "--quick", "a few-minute subset")
    flag(b, "--json", "write the figures to this JSON file", default_text="not written")
    flag(b, "--markdown", "write the table as markdown to this file",
         default_text="not written")
    flag(b, "--parts", "comma-separated parts: " + ", ".join(BENCH_PARTS) + " (map: Fig. 3.3's "
         "whole 2D map, 7 beta x D 40-320 mm x 3 seeds at the thesis' loading, timed end to "
         "end by its sweep command on every core; with --quick 2 beta x 40, 80 mm x 1 seed)",
         list(BENCH_DEFAULT_PARTS), type=_type(parts, "parts"))
    flag(b, "--assembly-dir", "map: where the map's disks are kept; the missing ones are "
         "made there before the map is timed (as jaxdem sweep --assembly-dir)",
         "specimens")
    flag(b, "--map-out", "map: keep the timed map dataset in this netCDF file",
         default_text="not kept")
    switch(b, "--peer", "also run the YADE peer side by side (scripts/install_yade.sh "
                        "installs it)")
    switch(b, "--peer-full", "with --quick --peer, still run the peer on its full 38 x 76 mm "
                             "cylinder")
    switch(b, "--all-cores", "let XLA use every core (else one core, measured faster here)")
    switch(b, "--force", "overwrite --json and --markdown files if they exist")
    return p


def fill_defaults(args: argparse.Namespace) -> None:
    """Record in ``args.given`` the flags the user gave, then fill in the real defaults."""
    defaults = getattr(args, "jx_defaults", {})
    args.given = {k for k in defaults if getattr(args, k, None) is not None}
    for k, v in defaults.items():
        if getattr(args, k, None) is None:
            setattr(args, k, list(v) if isinstance(v, list) else v)
