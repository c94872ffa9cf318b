"""Frozen pytree dataclasses (the jax-md ``dataclasses`` idea, on ``jax.tree_util``).

Array fields are traced leaves; fields declared with :func:`static_field` are part of the
tree structure (hashable, compile-time constants).
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
from typing import Any, TypeVar

import jax

T = TypeVar("T")


def pytree(cls: type[T]) -> type[T]:
    """Make ``cls`` a frozen dataclass registered as a JAX pytree with a ``set`` helper."""
    cls = dataclasses.dataclass(frozen=True)(cls)
    cls.set = lambda self, **kw: dataclasses.replace(self, **kw)  # type: ignore[attr-defined]
    return jax.tree_util.register_dataclass(cls)


def static_field(default: Any = dataclasses.MISSING) -> Any:
    """A dataclass field that is static (compile-time) metadata of the pytree."""
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata={"static": True})
    return dataclasses.field(default=default, metadata={"static": True})


_LOCAL = threading.local()  # .tokens: the enclosing materialize_token contexts' tokens


def _tokens() -> list:
    if not hasattr(_LOCAL, "tokens"):
        _LOCAL.tokens = []
    return _LOCAL.tokens


@contextlib.contextmanager
def materialize_token(token: Any):
    """While tracing inside this context, :func:`materialize` uses ``token`` instead of its
    own (in this thread): a traced boolean, true at run time, computed outside a ``vmap``.
    Under ``vmap`` a conditional on a batched predicate becomes a select, which materialises
    nothing; one on this unbatched token stays a conditional."""
    _tokens().append(token)
    try:
        yield
    finally:
        _tokens().pop()


def materialize(tree: Any, token: Any) -> Any:
    """Return ``tree`` unchanged, computed once into memory.

    XLA:CPU fuses an expression into every consumer and recomputes it there (a pair's normal,
    with its square root and division, was evaluated in over a dozen fusions of the step).
    ``optimization_barrier`` does not stop that on CPU; a conditional does, because its result
    must be materialised. ``token`` is any traced boolean that is true at run time (the
    branches cannot be folded at compile time); the other branch is never taken.
    """
    import jax.numpy as jnp

    if _tokens():
        token = _tokens()[-1]
    return jax.lax.cond(token, lambda t: t,
                        lambda t: jax.tree_util.tree_map(jnp.zeros_like, t), tree)
