"""Face-connected line segments in n-dimensional lattices (GG III, II.9, Badouel and Wüthrich).

Between two lattice points P and Q of Z^n, a *face-connected* path moves one coordinate by one unit at each
step (4-connected in the plane, 6-connected in space), so it has m = sum_i |q_i - p_i| steps. The gem's path
takes its steps in the order in which the straight segment from P to Q crosses the faces of the unit voxels
centred on the lattice points: along axis i the segment crosses a face at the parameters

    t = (k + 1/2) / n_i,    k = 0, ..., n_i - 1,    n_i = |q_i - p_i|,

and the steps of all axes are merged in increasing t, ties going to the smaller axis. This is what the gem's
integer counters compute (GG III, II.9, p. 92), and what Amanatides and Woo's voxel traversal computes for a ray
(amanatides1987voxel). The gem's *printed definition* orders the events at t = h / n_i (h = 1, ..., n_i) instead,
which is a different rasterisation (``rule="printed"`` reproduces it, for comparison).

Implementation: a ``lax.scan`` over a fixed capacity. The state is the number of steps taken per axis, k_i; the
next axis is the one with the smallest (2 k_i + c) / n_i, compared exactly by cross-multiplication,
(2 k_i + c) n_j < (2 k_j + c) n_i, in 64-bit products assembled from 32-bit pieces. No common multiple of the n_i is
formed (the gem's C code multiplies all n_i together, which overflows 32-bit integers for 4-D lengths of 300), so
any int32 end points whose lengths and total number of steps are below 2^31 work with plain int32 arrays and
without ``jax_enable_x64``. (The C code's counters fail earlier than its product: its running minimum starts at
twice the common multiple, which wraps once the product passes about 2^30.)
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from gems._validate import check_values, is_concrete

__all__ = ["NdLine", "face_connected_steps", "face_connected_points", "RULES"]

RULES = {"faces": 1, "printed": 2}  # the constant c of the event (2k + c) / (2 n_i)


class NdLine(NamedTuple):
    """The steps of a face-connected line, in a fixed-capacity buffer.

    Attributes
    ----------
    axis : jax.Array, int32, shape (..., capacity)
        The axis moved at each step; -1 after the last step.
    sign : jax.Array, int32, shape (..., capacity)
        The direction of that step, +1 or -1; 0 after the last step.
    count : jax.Array, int32, shape (...)
        The number of steps of the whole line, m = sum |q_i - p_i| (saturated at 2^31 - 1 under ``jit``, where
        m cannot be checked). When ``count > capacity`` the buffer holds the first ``capacity`` steps
        (``overflow`` is then true): nothing is dropped silently.
    """

    axis: jax.Array
    sign: jax.Array
    count: jax.Array

    @property
    def overflow(self) -> jax.Array:
        return self.count > self.axis.shape[-1]


def _mul64(a, b):
    """Exact product of two uint32 arrays as (high, low) uint32 words."""
    m16 = jnp.uint32(0xFFFF)
    a0, a1 = a & m16, a >> 16
    b0, b1 = b & m16, b >> 16
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1  # each < 2^32: exact in uint32
    mid = (p00 >> 16) + (p01 & m16) + (p10 & m16)  # < 3 * 2^16
    lo = (p00 & m16) | (mid << 16)
    hi = p11 + (p01 >> 16) + (p10 >> 16) + (mid >> 16)
    return hi, lo


def _less(a_i, n_i, a_j, n_j):
    """Exactly a_i / n_i < a_j / n_j for uint32 a, n > 0 (by a_i n_j < a_j n_i in 64 bits)."""
    hi1, lo1 = _mul64(a_i, n_j)
    hi2, lo2 = _mul64(a_j, n_i)
    return (hi1 < hi2) | ((hi1 == hi2) & (lo1 < lo2))


_I32_MIN, _I32_MAX = -(2**31), 2**31 - 1


def _as_points(p, q):
    """Validate and convert the end points to broadcast int32 arrays.

    Concrete inputs are checked *before* any conversion to int32 (which would wrap int64 values silently, and
    saturate large floats): finite, integral, inside int32, |q_i - p_i| < 2^31 and sum_i |q_i - p_i| < 2^31.
    Traced inputs (under ``jit``) can only be checked for shape and dtype.
    """
    xs = []
    for x, name in ((p, "p"), (q, "q")):
        if not isinstance(x, jax.Array):  # a tracer or a device array keeps its dtype; anything else via NumPy
            x = np.asarray(x)
        if x.ndim < 1 or x.shape[-1] < 1:
            raise ValueError(f"{name} must be a lattice point with shape (..., n), n >= 1 (dimension), got shape {x.shape}")
        if not (jnp.issubdtype(x.dtype, jnp.integer) or jnp.issubdtype(x.dtype, jnp.floating) or x.dtype == jnp.bool_):
            raise ValueError(f"{name} must hold integers, got dtype {x.dtype}")
        if is_concrete(x):
            v = np.asarray(x)
            if v.dtype.kind == "f":  # (gems._validate.check_values lets NaN through, so test directly)
                if not np.all(np.isfinite(v)):
                    raise ValueError(f"{name} must have finite coordinates, got {v}")
                if not np.all(v == np.round(v)):
                    raise ValueError(f"{name} must have integer coordinates, got {v}")
            if not np.all((v >= _I32_MIN) & (v <= _I32_MAX)):
                raise ValueError(f"{name} must have int32 coordinates, in [-2^31, 2^31 - 1], got {v}")
        xs.append(x)
    p, q = xs
    if p.shape[-1] != q.shape[-1]:
        raise ValueError(f"p and q must have the same dimension n, got {p.shape[-1]} and {q.shape[-1]}")
    if is_concrete(p, q):
        lengths = np.abs(np.asarray(q).astype(np.int64) - np.asarray(p).astype(np.int64))
        check_values(lambda d: d < 2**31, lengths, "every |q_i - p_i| must be below 2^31")
        check_values(lambda m: m < 2**31, lengths.sum(-1), "the number of steps sum_i |q_i - p_i| must be below 2^31")
    p, q = jnp.broadcast_arrays(jnp.asarray(p).astype(jnp.int32), jnp.asarray(q).astype(jnp.int32))
    return p, q


def _steps_one(p, q, capacity, c):
    n = p.shape[-1]
    diff = q - p
    lengths = jnp.abs(diff).astype(jnp.uint32)
    signs = jnp.where(diff < 0, -1, 1).astype(jnp.int32)
    count = jnp.uint32(0)
    for i in range(n):  # saturating sum: a line of 2^31 steps or more (possible only under jit) keeps overflow true
        count = jnp.minimum(count + lengths[i], jnp.uint32(_I32_MAX))  # both terms <= 2^31: no uint32 wrap
    count = count.astype(jnp.int32)

    def step(k, _):
        active = k < lengths  # axes with steps left
        num = 2 * k + jnp.uint32(c)  # event of the next step on each axis: num / (2 n_i)
        best, best_ok = jnp.int32(0), active[0]
        for i in range(1, n):  # sequential min, strict <: ties go to the smaller axis
            better = active[i] & (~best_ok | _less(num[i], lengths[i], num[best], lengths[best]))
            best = jnp.where(better, jnp.int32(i), best)
            best_ok = best_ok | active[i]
        axis = jnp.where(best_ok, best, -1)
        k = k + jnp.where(best_ok, (jnp.arange(n) == best).astype(jnp.uint32), jnp.uint32(0))
        return k, (axis, jnp.where(best_ok, signs[best], 0))

    _, (axis, sign) = lax.scan(step, jnp.zeros(n, jnp.uint32), None, length=capacity)
    return axis, sign, count


def face_connected_steps(p, q, capacity: int, rule: str = "faces") -> NdLine:
    """The steps of the face-connected line from lattice point ``p`` to ``q`` (GG III, II.9).

    Parameters
    ----------
    p, q : array_like of int, shape (..., n), n >= 1
        The end points: int32 coordinates (integer dtypes, or floats with integral values; batch dimensions
        broadcast). Each ``|q_i - p_i|`` and the number of steps ``m = sum_i |q_i - p_i|`` must be below 2^31.
    capacity : int
        Static size of the output buffer (the number of steps computed), at least 1.
    rule : {"faces", "printed"}
        ``"faces"`` (default): steps in the order in which the segment crosses voxel faces, t = (k + 1/2)/n_i, which
        is what the gem's counters and C code compute. ``"printed"``: the order of the gem's printed definition,
        t = h/n_i (h = 1..n_i), for comparison. Ties go to the smaller axis in both.

    Returns
    -------
    NdLine
        ``axis``, ``sign`` (int32, shape (..., capacity)) and ``count`` (int32, shape (...)); see :class:`NdLine`.

    Raises
    ------
    ValueError
        Always: a shape without a last axis (or n = 0), mismatched dimensions, a non-numeric dtype, a bad capacity
        (not a positive Python/NumPy int) or rule. Outside ``jit`` also: non-finite or non-integral coordinates,
        coordinates outside int32 (checked before any conversion, so nothing wraps silently), a length
        ``|q_i - p_i|`` or a total ``m`` of 2^31 or more.

    Notes
    -----
    Under ``jit`` the values cannot be inspected. Floats are converted to int32 as by ``astype`` (truncated
    toward zero; NaN and out-of-range values give unspecified integers), and a length of 2^31 or more wraps:
    garbage in, garbage out, but never an out-of-bounds access. A line of 2^31 steps or more (lengths such as
    2^30 and 2^30, which only ``jit`` lets through) gets ``count = 2^31 - 1``, saturated, so ``overflow`` stays
    true. A line longer than ``capacity`` is truncated to its first ``capacity`` steps with ``overflow`` true.

    Each step costs n - 1 exact comparisons; no common multiple of the lengths is formed, so there is no overflow
    for any lengths below 2^31 (the C code's product of the lengths overflows int32 already for four axes of
    length 300), and nothing is written past the end (the C code's final call writes ``D[-1]``).
    The 2-D case is the classical 4-connected line; Amanatides and Woo's traversal is the same walk for arbitrary
    real end points.
    """
    if isinstance(capacity, bool) or not isinstance(capacity, (int, np.integer)) or capacity < 1:
        raise ValueError(f"capacity must be a positive int (static), got {capacity!r}")
    if rule not in RULES:
        raise ValueError(f"rule must be one of {sorted(RULES)}, got {rule!r}")
    p, q = _as_points(p, q)
    return NdLine(*_steps_batched(p, q, int(capacity), RULES[rule]))


@functools.partial(jax.jit, static_argnums=(2, 3))
def _steps_batched(p, q, capacity, c):
    fn = lambda a, b: _steps_one(a, b, capacity, c)
    for _ in range(p.ndim - 1):
        fn = jax.vmap(fn)
    return fn(p, q)


@functools.partial(jax.jit, static_argnums=(2, 3))
def _points_batched(p, q, capacity, c):
    axis, sign, count = _steps_batched(p, q, capacity, c)
    n = p.shape[-1]
    moves = (axis[..., None] == jnp.arange(n)).astype(jnp.int32) * sign[..., None]
    pts = p[..., None, :] + jnp.cumsum(moves, axis=-2)
    return jnp.concatenate([p[..., None, :], pts], axis=-2), count


def face_connected_points(p, q, capacity: int, rule: str = "faces"):
    """The lattice points (voxels) of the face-connected line from ``p`` to ``q``.

    Parameters
    ----------
    p, q : array_like of int, shape (..., n)
        As in :func:`face_connected_steps` (int32 coordinates; lengths and their sum below 2^31).
    capacity : int
        Number of steps computed (static); the output has ``capacity + 1`` points.
    rule : {"faces", "printed"}
        As in :func:`face_connected_steps`.

    Returns
    -------
    points : jax.Array, int32, shape (..., capacity + 1, n)
        ``points[..., 0, :] = p``; consecutive points differ by one unit in one coordinate; after the last step the
        last point reached is repeated (``q`` itself when the line fits).
    count : jax.Array, int32, shape (...)
        The number of steps of the whole line (``count + 1`` voxels); more than ``capacity`` means truncation.

    Raises
    ------
    ValueError
        As :func:`face_connected_steps`; under ``jit`` the same rules apply.
    """
    if isinstance(capacity, bool) or not isinstance(capacity, (int, np.integer)) or capacity < 1:
        raise ValueError(f"capacity must be a positive int (static), got {capacity!r}")
    if rule not in RULES:
        raise ValueError(f"rule must be one of {sorted(RULES)}, got {rule!r}")
    p, q = _as_points(p, q)
    return _points_batched(p, q, int(capacity), RULES[rule])
