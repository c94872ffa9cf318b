"""release_compiled_programs: JAX's compiled programs and jaxdem's own function caches go."""

from __future__ import annotations

import functools
import sys
import types

import jax
import jax.numpy as jnp

from jaxdem.common.compiled import release_compiled_programs


def test_release_drops_jax_programs_and_jaxdem_caches(monkeypatch):
    f = jax.jit(lambda x: 2.0 * x)
    f(jnp.ones(3))
    f(jnp.ones(4))  # a second shape: a second program
    assert f._cache_size() == 2

    calls = []

    @functools.cache
    def cached(n: int) -> int:
        calls.append(n)
        return n

    fake = types.ModuleType("jaxdem._fake_for_release")
    fake.cached = cached
    monkeypatch.setitem(sys.modules, fake.__name__, fake)
    cached(1)
    cached(1)
    assert calls == [1]

    release_compiled_programs()
    assert f._cache_size() == 0
    cached(1)  # its cache was cleared: computed again
    assert calls == [1, 1]
    assert float(f(jnp.ones(3))[0]) == 2.0  # and the function still runs


def test_release_drops_the_ahead_of_time_compiled_chunks():
    """A chunk compiled ahead of time is compiled again after the release."""
    from helpers import bonded_pair

    from jaxdem.engine.chunks import compiled_chunk

    sc = bonded_pair(2)
    release_compiled_programs()  # whatever an earlier test of this process compiled
    _, first = compiled_chunk(sc.config, 1, sc.params, sc.state)
    _, again = compiled_chunk(sc.config, 1, sc.params, sc.state)
    assert first > 0 and again == 0.0  # cached
    release_compiled_programs()
    _, after = compiled_chunk(sc.config, 1, sc.params, sc.state)
    assert after > 0
