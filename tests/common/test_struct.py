"""struct.materialize under vmap: on the context's unbatched token it stays a conditional (its
result materialised), where a batched token turns it into a select; the values are the same."""

import jax
import jax.extend.core
import jax.numpy as jnp
import numpy as np

from jaxdem.common.struct import materialize, materialize_token


def _prims(jaxpr) -> set[str]:
    out = set()
    for eqn in jaxpr.eqns:
        out.add(eqn.primitive.name)
        for sub in jax.extend.core.jaxprs_in_params(eqn.params):
            out |= _prims(sub)
    return out


def _member(x, dt):
    y = materialize(jnp.sqrt(x) * dt, dt > 0)
    return y + 1.0, y * 2.0


def test_an_unbatched_token_keeps_the_conditional_under_vmap():
    x = jnp.linspace(1.0, 4.0, 12).reshape(3, 4)
    dt = jnp.array([1e-7, 2e-7, 3e-7])
    batched = jax.make_jaxpr(jax.vmap(_member))(x, dt).jaxpr

    def with_token(x, dt):
        with materialize_token(jnp.max(dt) > 0):
            return jax.vmap(_member)(x, dt)

    kept = jax.make_jaxpr(with_token)(x, dt).jaxpr
    assert "cond" not in _prims(batched) and "select_n" in _prims(batched)
    assert "cond" in _prims(kept)
    for a, b in zip(jax.jit(with_token)(x, dt), jax.jit(jax.vmap(_member))(x, dt), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    # the context ends with its block
    assert "cond" not in _prims(jax.make_jaxpr(jax.vmap(_member))(x, dt).jaxpr)
