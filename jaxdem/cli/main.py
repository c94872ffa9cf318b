"""Command line: ``jaxdem demo`` (a small bonded compression run), ``jaxdem genesis``,
``jaxdem uniaxial``, ``jaxdem triaxial``, ``jaxdem beta-sweep``, ``jaxdem envelope``,
``jaxdem brazilian``, ``jaxdem sweep brazilian`` (a β × D map), ``jaxdem sweep bending``
(a bending size series), ``jaxdem sweep notched-beam`` (notch × β × bond strengths of
Appendix A's notched beam), ``jaxdem sweep weibull-tension`` (Section 3.7.3's direct-tension
size series), ``jaxdem sweep scratch`` (depth × width × material of the scratch test),
``jaxdem merge``, ``jaxdem plot``, ``jaxdem bench``,
``jaxdem calibrate``, ``jaxdem bending``, ``jaxdem scratch`` and ``jaxdem notched-beam``.

The command line speaks the user's units (mm, MPa, m/s) with the unit in the flag name; the
library inside is SI. Every input is checked before any compute: a refused one is reported
as one line on stderr naming the flag, its allowed range in the flag's unit and the value
given, with exit status 2.
"""

from __future__ import annotations

import os
import sys

from jaxdem.cli.checks import check
from jaxdem.cli.commands import (
    _cache,
    cmd_bench,
    cmd_bending,
    cmd_beta_sweep,
    cmd_brazilian,
    cmd_calibrate,
    cmd_demo,
    cmd_envelope,
    cmd_export_vtk,
    cmd_genesis,
    cmd_merge,
    cmd_notched_beam,
    cmd_plot,
    cmd_scratch,
    cmd_sweep,
    cmd_uniaxial,
)
from jaxdem.cli.options import Parser, Refused, build_parser, fill_defaults, refuse
from jaxdem.common.refusal import Refusal

COMMANDS = {"demo": cmd_demo, "uniaxial": cmd_uniaxial, "triaxial": cmd_uniaxial,
            "genesis": cmd_genesis, "beta-sweep": cmd_beta_sweep, "envelope": cmd_envelope,
            "brazilian": cmd_brazilian, "sweep": cmd_sweep, "merge": cmd_merge,
            "plot": cmd_plot, "export-vtk": cmd_export_vtk, "bench": cmd_bench,
            "calibrate": cmd_calibrate, "bending": cmd_bending, "scratch": cmd_scratch,
            "notched-beam": cmd_notched_beam}

__all__ = ["COMMANDS", "Refused", "main", "parser"]


def parser() -> Parser:
    """The ``jaxdem`` argument parser (every command, flag, range and default)."""
    return build_parser(COMMANDS, description=__doc__)


# commands whose --out is one run's result
SINGLE_RESULT = ("uniaxial", "triaxial", "brazilian", "bending", "scratch", "notched-beam")


def _unstable(args, e) -> str:
    """The line for a run that went unstable: what it recorded is written to --out (a command
    of one run, when --out was given; the file says ``unstable = 1``) and the line says where."""
    head = f"the run went unstable at step {e.step}: {e.cause}"
    result = getattr(e, "result", None)
    if args.command not in SINGLE_RESULT or result is None:
        return f"{head}; nothing was written"
    if not args.out:
        return f"{head}; give --out to keep what it recorded"
    from jaxdem.common.netcdf import write_netcdf

    write_netcdf(result, args.out)
    return f"{head}; what it recorded is in {args.out} (unstable = 1)"


def main(argv: list[str] | None = None) -> int:
    """Run ``jaxdem`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status, or
    raises ``SystemExit`` (status 2, one line on stderr) for a refused command line."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv)
    prog = args.jx_prog
    fill_defaults(args)
    try:
        check(args)
    except Refusal as e:
        refuse(prog, str(e))
    from jaxdem.common.provenance import set_command

    set_command(argv)
    if args.command != "bench":  # the benchmark measures real compile times
        _cache()
    try:
        return _run(prog, args)
    finally:  # a Python session that calls main() again, or the library, writes its own
        set_command(None)


def _run(prog: str, args) -> int:
    """The command, its run-time errors reported in one line."""
    try:
        return args.func(args)
    except Refusal as e:  # a check only the command could make (merge: maps that differ)
        refuse(prog, str(e))
    except RuntimeError as e:
        from jaxdem.engine.loop import SimulationUnstable

        if not isinstance(e, SimulationUnstable) or os.environ.get("JAXDEM_TRACEBACK"):
            raise
        refuse(prog, _unstable(args, e), status=1)
    except KeyboardInterrupt as e:  # Ctrl-C; a sweep's SweepInterrupted says how to resume
        refuse(prog, str(e) or "interrupted", status=int(getattr(e, "exit_status", 130)))
    except (ValueError, OSError) as e:  # a library error during the run: one line, not a dump
        if os.environ.get("JAXDEM_TRACEBACK"):
            raise
        refuse(prog, f"error: {type(e).__name__}: {e} (JAXDEM_TRACEBACK=1 shows the "
                     f"traceback)", status=1)


if __name__ == "__main__":
    sys.exit(main())
