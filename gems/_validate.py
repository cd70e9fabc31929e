"""Input checks shared by every module.

Two kinds of check, with one rule between them:

* **Shapes** are static in JAX, so they are always checked, inside ``jit`` too.
* **Values** (ranges, signs, unit norm) are checked only when the argument is a concrete array,
  i.e. when the function is called eagerly. Under ``jit``/``vmap``/``grad`` the values are tracers
  and cannot be inspected; the functions then compute without raising and document what bad values
  produce (usually NaN).
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

__all__ = [
    "as_float",
    "check_trailing_shape",
    "is_concrete",
    "check_values",
    "check_integer",
]


def as_float(x, name: str = "x") -> jax.Array:
    """Return ``x`` as a floating JAX array (integers and bools are promoted to the default float)."""
    try:
        arr = jnp.asarray(x)
    except TypeError as err:  # e.g. a list of strings
        raise ValueError(f"{name} must be array-like of numbers, got {type(x).__name__}") from err
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        if jnp.issubdtype(arr.dtype, jnp.complexfloating):
            raise ValueError(f"{name} must be real, got dtype {arr.dtype}")
        arr = arr.astype(jnp.result_type(float))
    return arr


def check_trailing_shape(x: jax.Array, trailing: tuple[int, ...], name: str = "x") -> None:
    """Raise ``ValueError`` unless ``x.shape`` ends with ``trailing`` (batch dimensions lead)."""
    k = len(trailing)
    if x.ndim < k or tuple(x.shape[x.ndim - k :]) != tuple(trailing):
        want = "(..., " + ", ".join(map(str, trailing)) + ")"
        raise ValueError(f"{name} must have shape {want}, got {tuple(x.shape)}")


def is_concrete(*xs) -> bool:
    """True when none of ``xs`` is a JAX tracer (so their values can be inspected)."""
    return not any(isinstance(x, jax.core.Tracer) for x in xs)


def check_values(ok: Callable[[np.ndarray], np.ndarray], x, message: str) -> None:
    """Raise ``ValueError(message)`` if ``ok(x)`` is false anywhere; skipped for tracers.

    ``ok`` receives a NumPy array. NaN inputs are not rejected here: NaN propagates, as in NumPy.
    """
    if not is_concrete(x):
        return
    arr = np.asarray(x)
    with np.errstate(invalid="ignore"):
        good = np.asarray(ok(arr)) | np.isnan(arr)
    if not np.all(good):
        raise ValueError(message)


def check_integer(k, name: str = "k") -> None:
    """Raise ``ValueError`` unless ``k`` holds integers (an integer dtype, or integral floats)."""
    if not is_concrete(k):
        if not jnp.issubdtype(jnp.asarray(k).dtype, jnp.integer):
            raise ValueError(f"{name} must have an integer dtype under jit, got {jnp.asarray(k).dtype}")
        return
    arr = np.asarray(k)
    if np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.bool_):
        return
    if not np.issubdtype(arr.dtype, np.floating) or not np.all(np.isfinite(arr) & (arr == np.round(arr))):
        raise ValueError(f"{name} must be an integer, got {k!r}")
