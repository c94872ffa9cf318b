"""Build hook: a wheel built from a git checkout records the commit it was built from in
``jaxdem/_commit.txt`` (read by :func:`jaxdem.common.provenance.commit`)."""

import pathlib
import subprocess

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).resolve().parent


class BuildWithCommit(build_py):
    def run(self):
        super().run()
        try:
            out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=HERE, capture_output=True,
                                 text=True, timeout=10).stdout.strip()
        except OSError:
            out = ""
        target = pathlib.Path(self.build_lib) / "jaxdem" / "_commit.txt"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text((out or "unknown") + "\n")


setup(cmdclass={"build_py": BuildWithCommit})
