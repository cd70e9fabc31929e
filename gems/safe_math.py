"""Elementary functions with finite values *and* finite gradients at their removable singularities.

JAX differentiates the branch it evaluates, and ``jnp.where`` differentiates both branches: a
``where`` that hides a NaN in the forward pass still leaks it into the gradient. The cure (used in
jaxlie and throughout this package) is the *double where*: first replace the dangerous input by a
harmless one, then select. Every function here is used by at least two gems.
"""

from __future__ import annotations

import jax.numpy as jnp

__all__ = ["safe_norm", "sinc", "safe_arccos", "signed_pow", "safe_div"]


def safe_norm(x, axis: int = -1, keepdims: bool = False):
    """Euclidean norm along ``axis`` whose gradient at ``x = 0`` is 0 instead of NaN."""
    x = jnp.asarray(x)
    sq = jnp.sum(x * x, axis=axis, keepdims=keepdims)
    zero = sq == 0
    return jnp.where(zero, 0.0, jnp.sqrt(jnp.where(zero, 1.0, sq)))


def sinc(x):
    """Unnormalised sinc, ``sin(x) / x``, with value 1 and correct derivatives at 0.

    Below ``|x| < eps**(1/4)`` the Taylor polynomial ``1 - x²/6 + x⁴/120`` is exact to rounding.
    """
    x = jnp.asarray(x)
    small = jnp.abs(x) < jnp.finfo(x.dtype).eps ** 0.25 if jnp.issubdtype(x.dtype, jnp.floating) else False
    xs = jnp.where(small, 1.0, x)
    x2 = x * x
    return jnp.where(small, 1.0 - x2 / 6.0 + x2 * x2 / 120.0, jnp.sin(xs) / xs)


def safe_arccos(c):
    """``arccos`` of ``c`` clipped to [-1, 1], so rounding just outside the interval gives 0 or π, not NaN.

    At and beyond ±1 the gradient is 0 (the true one-sided limit is infinite).
    """
    c = jnp.asarray(c)
    inside = jnp.abs(c) < 1
    return jnp.where(inside, jnp.arccos(jnp.where(inside, c, 0.0)), jnp.where(c > 0, 0.0, jnp.pi))


def signed_pow(x, m):
    """``sign(x) * |x|**m`` (Barr's signed power), with value 0 and a finite gradient at ``x = 0``.

    At ``x = 0`` the gradient is defined as 0: the true one for ``m > 1``; for ``m = 1`` the true
    value is 1 and for ``0 < m < 1`` it is infinite, so callers that need those use ``x`` directly.
    """
    x = jnp.asarray(x)
    ax = jnp.abs(x)
    zero = ax == 0
    safe = jnp.where(zero, 1.0, ax)
    return jnp.where(zero, 0.0, jnp.sign(x) * safe**m)


def safe_div(num, den, fill=0.0):
    """``num / den`` where ``den != 0``, else ``fill``; gradients stay finite in both branches."""
    den = jnp.asarray(den)
    zero = den == 0
    return jnp.where(zero, fill, num / jnp.where(zero, 1.0, den))
