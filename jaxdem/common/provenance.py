"""Provenance of result files: the conventions, the command line or call that made a file,
the package version and the commit it was built from."""

from __future__ import annotations

import datetime
import functools
import importlib.resources
import pathlib
import shlex
import subprocess
import sys

from jaxdem import __version__

CONVENTIONS = "CF-1.10"
_COMMAND: list[str] = []


def set_command(argv: list[str] | None) -> None:
    """Record the command line being run (the CLI sets it while a command runs and clears it
    after), so that every file the command writes carries it in ``history``.

    Args:
        argv: the arguments after the program name; None clears it.
    """
    _COMMAND[:] = [] if argv is None else ["jaxdem", *argv]


@functools.lru_cache(maxsize=1)
def commit() -> str:
    """The commit jaxdem was built from: ``git rev-parse HEAD`` of the checkout the package
    runs from, else the ``_commit.txt`` written into a built wheel, else ``'unknown'``.

    Returns:
        The commit hash, with ``-dirty`` appended when the checkout has changes to tracked
        files.
    """
    here = pathlib.Path(__file__).resolve().parents[1]
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=10)
        top = subprocess.run(["git", "rev-parse", "--show-toplevel"], cwd=here,
                             capture_output=True, text=True, timeout=10)
        if out.returncode == 0 and pathlib.Path(top.stdout.strip()) == here.parent:
            dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                   cwd=here, capture_output=True, text=True, timeout=10)
            return out.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        pass
    stamp = importlib.resources.files("jaxdem") / "_commit.txt"
    if stamp.is_file():
        return stamp.read_text().strip() or "unknown"
    return "unknown"


def history(call: str | None = None) -> str:
    """The ``history`` line of a file: UTC time, then the command line of this process when it
    is the CLI (:func:`set_command`), else ``call`` (the Python call that made it), else the
    Python command line.

    Args:
        call: the Python call, e.g. ``"jaxdem.labtests.run_test(Uniaxial(...), Setup(...))"``.

    Returns:
        One line, ``'2026-12-18T12:00:00Z: jaxdem uniaxial --beta 0.1 ...'``.
    """
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    if _COMMAND:
        what = shlex.join(_COMMAND)
    elif call:
        what = call
    else:
        what = "python " + shlex.join([pathlib.Path(sys.argv[0]).name, *sys.argv[1:]])
    return f"{now}: {what}"


def provenance(call: str | None = None) -> dict:
    """The attributes every result and map file carries: ``Conventions``, ``history``,
    ``jaxdem_version`` and ``jaxdem_commit``.

    Args:
        call: see :func:`history`.

    Returns:
        A dict of netCDF attributes.
    """
    return {"Conventions": CONVENTIONS, "history": history(call),
            "jaxdem_version": __version__, "jaxdem_commit": commit()}
