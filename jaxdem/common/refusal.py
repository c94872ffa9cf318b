"""One way to refuse an input: before any compute, in one line that names the input, the value
given and what is allowed, in the input's own unit.

:class:`Refusal` is a ``ValueError`` (so that ``except ValueError`` still catches it) whose text
is that line. The command line (:mod:`jaxdem.cli`) prints it on stderr after ``jaxdem <cmd>:``
and exits with status 2; the helpers here are plain Python, usable by any caller:
:class:`Range` (a number's allowed interval and unit), :func:`distinct` (no value twice),
:func:`check_output` (a file about to be written), :func:`check_input` and
:func:`open_netcdf` (a file about to be read, with the netCDF library's errors translated).
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from collections.abc import Iterable


class Refusal(ValueError):
    """An input refused before any compute; ``str()`` is the one line to show.

    Args:
        message: the line: the input's name (a flag such as ``--diameter-mm`` or a parameter),
            what is wrong and what is allowed, in the input's unit.
        name: the input's name, when there is one.
    """

    def __init__(self, message: str, name: str | None = None) -> None:
        super().__init__(" ".join(str(message).split()))
        self.name = name


def number_text(v: float) -> str:
    """A number as a user typed it: integers without a decimal point, others with ``%g``."""
    v = float(v)
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v.is_integer() and abs(v) < 1e16:
        return str(int(v))
    return f"{v:.6g}"


@dataclasses.dataclass(frozen=True)
class Range:
    """The allowed values of a number: the interval [lo, hi] (ends open when ``low_open`` /
    ``high_open``) in ``unit`` (the unit the user gives it in: 'mm', 'MPa', 'm/s', 'steps';
    '' when it has none), whole numbers only when ``integer``; NaN is always refused."""

    lo: float
    hi: float
    unit: str = ""
    low_open: bool = False
    high_open: bool = False
    integer: bool = False

    def text(self) -> str:
        """The interval as the message shows it, e.g. ``(13.28, 10000] mm``."""
        lb = "(" if self.low_open else "["
        hb = ")" if self.high_open else "]"
        tail = f" {self.unit}" if self.unit else ""
        return f"{lb}{number_text(self.lo)}, {number_text(self.hi)}{hb}{tail}"

    def __contains__(self, v: float) -> bool:
        v = float(v)
        if math.isnan(v):
            return False
        lo_ok = v > self.lo if self.low_open else v >= self.lo
        hi_ok = v < self.hi if self.high_open else v <= self.hi
        return lo_ok and hi_ok and (not self.integer or math.isinf(v) or v.is_integer())

    def must(self) -> str:
        """``must be in …`` (``must be a whole number in …`` for integers)."""
        return f"must be {'a whole number ' if self.integer else ''}in {self.text()}"

    def check(self, name: str, value: float, given: str | None = None) -> float | int:
        """``value`` if allowed (an int when ``integer``), else :class:`Refusal` naming ``name``.

        Args:
            name: the input's name (``--diameter-mm``).
            value: the number, in this range's unit.
            given: the text the user gave (shown instead of ``value``).
        """
        if value not in self:
            raise Refusal(f"{name} {self.must()}, got "
                          f"{given if given is not None else number_text(value)}", name)
        return int(value) if self.integer else float(value)

    def parse(self, name: str, text: str) -> float | int:
        """The number in ``text`` (``inf`` allowed where the range allows it), checked."""
        try:
            value = float(str(text).strip())
        except ValueError:
            raise Refusal(f"{name} {self.must()}, got {str(text)!r} (not a number)",
                          name) from None
        return self.check(name, value, str(text).strip())


def distinct(name: str, values: Iterable, show=number_text) -> list:
    """``values`` as a list, or :class:`Refusal` when one is given twice (a list flag such as
    ``--beta 0.1,0.1`` would otherwise run the same member twice)."""
    seen: list = []
    for v in values:
        if v in seen:
            raise Refusal(f"{name} lists {show(v)} twice; give each value once", name)
        seen.append(v)
    return seen


def check_output(path: str | os.PathLike | None, name: str = "--out", force: bool = False,
                 force_flag: str = "--force") -> str:
    """Refuse, before any compute, a file that could not be written where asked: an empty
    name, a directory, a folder that does not exist or cannot be written in, or an existing
    file (unless ``force``). The folder's writability is probed by creating and removing a
    temporary file there (``os.access`` says yes to root even on read-only places).

    Args:
        path: the file to write.
        name: the input's name in the message.
        force: an existing file may be overwritten.
        force_flag: how the message tells the user to allow that.

    Returns:
        ``path`` as a string.
    """
    p = "" if path is None else os.fspath(path)
    if not p.strip():
        raise Refusal(f"{name} must name a file, got an empty string", name)
    if p.endswith(("/", os.sep)) and not os.path.isdir(p):
        raise Refusal(f"{name} {p} ends in a path separator; give a file name", name)
    if os.path.isdir(p):
        raise Refusal(f"{name} {p} is a directory; give a file name inside it "
                      f"(e.g. {os.path.join(p, 'result.nc')})", name)
    folder = os.path.dirname(os.path.abspath(p))
    if not os.path.isdir(folder):
        what = "is not a directory" if os.path.exists(folder) else "does not exist"
        raise Refusal(f"{name} {p}: its folder {folder} {what}", name)
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".jaxdem-probe-")
        os.close(fd)
        os.remove(probe)
    except OSError as e:
        raise Refusal(f"{name} {p}: its folder {folder} is not writable ({e.strerror})",
                      name) from None
    if os.path.lexists(p):
        if not os.path.isfile(p):
            raise Refusal(f"{name} {p} exists and is not a regular file", name)
        if not force:
            raise Refusal(f"{name} {p} exists; give {force_flag} to overwrite it", name)
    return p


def _a(what: str) -> str:
    return ("an " if what[:1].lower() in "aeiou" else "a ") + what


def check_input(path: str | os.PathLike | None, name: str, what: str = "file") -> str:
    """Refuse a file to be read that is missing, empty-named, a directory or unreadable."""
    p = "" if path is None else os.fspath(path)
    if not p.strip():
        raise Refusal(f"{name} must name {_a(what)}, got an empty string", name)
    if os.path.isdir(p):
        raise Refusal(f"{name} {p} is a directory, not {_a(what)}", name)
    if not os.path.exists(p):
        raise Refusal(f"{name}: no such {what}: {p}", name)
    if not os.access(p, os.R_OK):
        raise Refusal(f"{name} {p} is not readable", name)
    return p


def open_netcdf(path: str | os.PathLike, name: str, what: str = "file"):
    """The netCDF file at ``path`` read whole as an xarray Dataset, with a missing, truncated
    or non-netCDF file refused in one line (:class:`Refusal`) instead of the netCDF library's
    traceback.

    Args:
        path: the file.
        name: the input's name in the message.
        what: what the file should be ('assembly', 'map file', ...).
    """
    import xarray as xr

    p = check_input(path, name, what)
    try:
        with xr.open_dataset(p, engine="netcdf4") as ds:
            return ds.load()
    except (OSError, RuntimeError, ValueError, KeyError) as e:
        reason = (getattr(e, "strerror", None) or str(e)) if isinstance(e, OSError) \
            else f"{type(e).__name__}: {e}"
        raise Refusal(f"{name} {p} is not a readable netCDF {what} (truncated, or not "
                      f"netCDF: {reason})", name) from None
