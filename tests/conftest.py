"""Test configuration: float64 and a persistent XLA compilation cache shared by all runs.

The cache lives in ``<repo>/.jax_cache`` (git-ignored; ``JAXDEM_JAX_CACHE`` overrides it), so
a second ``pytest`` run skips most of the compilation time.
"""

from __future__ import annotations

import os
import pathlib
import sys

import jax
import pytest

from jaxdem.common.compiled import release_compiled_programs

_TESTS = pathlib.Path(__file__).resolve().parent
CACHE_DIR = pathlib.Path(os.environ.get("JAXDEM_JAX_CACHE", _TESTS.parent / ".jax_cache"))

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_compilation_cache_dir", str(CACHE_DIR))
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)

if str(_TESTS) not in sys.path:  # make tests/helpers.py importable in every import mode
    sys.path.insert(0, str(_TESTS))


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    """Drop the compiled programs of a test module when it ends
    (:func:`jaxdem.common.compiled.release_compiled_programs`): one process running the whole
    suite went past the kernel's limit of memory maps (vm.max_map_count, 65,530 here) and
    died in a compile (segmentation fault, 95 % through the suite); the persistent cache
    makes a program compiled again cheap."""
    yield
    release_compiled_programs()
