"""The command line (``jaxdem``): mm, MPa and m/s in the flags, SI inside."""

from jaxdem.cli.main import main

__all__ = ["main"]
