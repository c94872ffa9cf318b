"""Release the compiled programs a long run no longer needs.

XLA:CPU maps memory for every program it compiles, and the maps stay while the program is
cached. A process that compiles many distinct scenes (a sweep's buckets, each of its own
shapes) can reach the kernel's limit of memory maps (``vm.max_map_count``, 65,530 by default
on Linux) and die in a compile (LLVM "Cannot allocate memory", then a segmentation fault).
"""

from __future__ import annotations

import gc
import sys


def release_compiled_programs() -> None:
    """Drop jaxdem's caches of jitted functions and JAX's compiled programs, then collect.

    A program needed again is compiled again (from the persistent compilation cache when
    one is configured). Call it between the buckets of a sweep: a bucket's programs, of its
    own shapes, are not the next bucket's.
    """
    import jax

    for name, module in list(sys.modules.items()):
        if name.startswith("jaxdem"):
            for value in list(vars(module).values()):
                if callable(getattr(value, "cache_clear", None)):
                    value.cache_clear()
    jax.clear_caches()
    gc.collect()
