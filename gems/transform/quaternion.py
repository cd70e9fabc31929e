"""Quaternion algebra, batched, scalar-first ``(w, x, y, z)``.

This module is shared by every gem that rotates things (III.1, III.4, III.6, III.8, ...). Every
function takes arrays whose *last* axis holds the four components and broadcasts over the leading
(batch) axes. Rotation matrices act on column vectors: ``v_new = to_matrix(q) @ v``.

A unit quaternion ``q = (cos(θ/2), sin(θ/2) n)`` represents the rotation by angle θ about the unit
axis n; ``q`` and ``-q`` represent the same rotation (the double cover S³ → SO(3)).

References: Shoemake (1985), "Animating rotation with quaternion curves", SIGGRAPH; GG III.6
(p. 124) for the matrix of a quaternion.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from gems._validate import as_float, check_trailing_shape
from gems.safe_math import safe_norm, sinc

__all__ = [
    "identity",
    "multiply",
    "conjugate",
    "inverse",
    "norm",
    "normalize",
    "dot",
    "canonical",
    "rotate",
    "to_matrix",
    "from_matrix",
    "from_axis_angle",
    "to_axis_angle",
    "rotation_angle",
    "exp",
    "log",
    "power",
]


def _q(q, name: str = "q") -> jax.Array:
    q = as_float(q, name)
    check_trailing_shape(q, (4,), name)
    return q


def identity(shape: tuple[int, ...] = (), dtype=None) -> jax.Array:
    """The identity rotation ``(1, 0, 0, 0)``, broadcast to ``shape + (4,)``."""
    e = jnp.zeros((4,), dtype=dtype or jnp.result_type(float)).at[0].set(1)
    return jnp.broadcast_to(e, tuple(shape) + (4,))


def multiply(p, q) -> jax.Array:
    """Hamilton product ``p ⊗ q``; shapes ``(..., 4)`` broadcast together.

    ``to_matrix(multiply(p, q)) == to_matrix(p) @ to_matrix(q)``: apply ``q`` first, then ``p``.
    """
    p, q = _q(p, "p"), _q(q, "q")
    pw, px, py, pz = jnp.moveaxis(p, -1, 0)
    qw, qx, qy, qz = jnp.moveaxis(q, -1, 0)
    return jnp.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def conjugate(q) -> jax.Array:
    """``(w, -x, -y, -z)``; the inverse of a unit quaternion."""
    q = _q(q)
    return q * jnp.array([1, -1, -1, -1], dtype=q.dtype)


def norm(q) -> jax.Array:
    """Euclidean norm, shape ``(...)``; its gradient at 0 is 0 rather than NaN."""
    return safe_norm(_q(q), axis=-1)


def inverse(q) -> jax.Array:
    """Multiplicative inverse ``q* / |q|²`` (any nonzero quaternion)."""
    q = _q(q)
    return conjugate(q) / jnp.sum(q * q, axis=-1, keepdims=True)


def normalize(q) -> jax.Array:
    """``q / |q|``. The zero quaternion has no direction: the result is NaN there."""
    q = _q(q)
    return q / jnp.linalg.norm(q, axis=-1, keepdims=True)


def dot(p, q) -> jax.Array:
    """Four-dimensional dot product, shape ``(...)``; ``cos`` of the angle between ``p`` and ``q`` on S³."""
    return jnp.sum(_q(p, "p") * _q(q, "q"), axis=-1)


def canonical(q) -> jax.Array:
    """The representative with ``w >= 0`` of ``{q, -q}`` (ties at ``w = 0`` are left as they are)."""
    q = _q(q)
    return jnp.where(q[..., :1] < 0, -q, q)


def to_matrix(q) -> jax.Array:
    """Rotation matrix for column vectors, ``(..., 4) -> (..., 3, 3)``.

    The entries are GG III.6's matrix (p. 128) with ``2`` replaced by ``2 / |q|²``, so any nonzero
    ``q`` gives the rotation of ``q / |q|`` (as ``urot.c`` does); the zero quaternion gives NaN.
    """
    q = _q(q)
    w, x, y, z = jnp.moveaxis(q, -1, 0)
    s = 2.0 / (w * w + x * x + y * y + z * z)
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    rows = [
        [1 - (yy + zz), xy - wz, xz + wy],
        [xy + wz, 1 - (xx + zz), yz - wx],
        [xz - wy, yz + wx, 1 - (xx + yy)],
    ]
    return jnp.stack([jnp.stack(r, axis=-1) for r in rows], axis=-2)


def from_matrix(m) -> jax.Array:
    """Unit quaternion with ``w >= 0`` of a rotation matrix, ``(..., 3, 3) -> (..., 4)``.

    Shepperd's method: of the four algebraically equivalent formulas, each point uses the one whose
    pivot (``1 + trace`` or ``1 + 2 m_ii - trace``) is largest, so no division by a small number
    happens. The input is assumed orthogonal with determinant +1; for a slightly non-orthogonal
    matrix the result is normalised.
    """
    m = as_float(m, "m")
    check_trailing_shape(m, (3, 3), "m")
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    tr = m00 + m11 + m22
    d21, d02, d10 = m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]
    s01, s02, s12 = m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1]
    # Each candidate is 4·w·q (resp. 4·x·q, ...), i.e. proportional to q with positive pivot.
    cands = jnp.stack(
        [
            jnp.stack([1 + tr, d21, d02, d10], -1),
            jnp.stack([d21, 1 + 2 * m00 - tr, s01, s02], -1),
            jnp.stack([d02, s01, 1 + 2 * m11 - tr, s12], -1),
            jnp.stack([d10, s02, s12, 1 + 2 * m22 - tr], -1),
        ],
        axis=-2,
    )
    pivots = jnp.stack([1 + tr, 1 + 2 * m00 - tr, 1 + 2 * m11 - tr, 1 + 2 * m22 - tr], -1)
    best = jnp.argmax(pivots, axis=-1)
    q = jnp.take_along_axis(cands, best[..., None, None], axis=-2)[..., 0, :]
    return canonical(normalize(q))


def from_axis_angle(axis, angle) -> jax.Array:
    """Quaternion of the rotation by ``angle`` (radians, ``(...)``) about ``axis`` (``(..., 3)``, normalised here)."""
    axis = as_float(axis, "axis")
    check_trailing_shape(axis, (3,), "axis")
    half = 0.5 * as_float(angle, "angle")[..., None]
    n = axis / jnp.linalg.norm(axis, axis=-1, keepdims=True)
    return jnp.concatenate([jnp.cos(half), jnp.sin(half) * n], axis=-1)


def rotation_angle(q) -> jax.Array:
    """Rotation angle in ``[0, π]`` of a unit quaternion, ``2 atan2(|v|, |w|)``; shape ``(...)``.

    ``atan2`` keeps full precision near 0 and π, where ``2 acos|w|`` loses half the digits.
    """
    q = _q(q)
    return 2.0 * jnp.arctan2(safe_norm(q[..., 1:]), jnp.abs(q[..., 0]))


def to_axis_angle(q) -> tuple[jax.Array, jax.Array]:
    """``(axis (..., 3), angle (...))`` with angle in ``[0, π]``; the axis of the identity is ``(0, 0, 1)``."""
    q = canonical(_q(q))
    v = q[..., 1:]
    s = safe_norm(v)
    ang = 2.0 * jnp.arctan2(s, q[..., 0])
    zero = s == 0
    axis = jnp.where(zero[..., None], jnp.array([0.0, 0.0, 1.0], dtype=q.dtype), v / jnp.where(zero, 1.0, s)[..., None])
    return axis, ang


def rotate(q, v) -> jax.Array:
    """Rotate vectors ``v`` (``(..., 3)``) by unit quaternions ``q`` (``(..., 4)``): ``q ⊗ (0, v) ⊗ q*``."""
    q = _q(q)
    v = as_float(v, "v")
    check_trailing_shape(v, (3,), "v")
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * jnp.cross(u, v)
    return v + w * t + jnp.cross(u, t)


def exp(q) -> jax.Array:
    """Quaternion exponential, ``e^w (cos|v|, sin|v| v/|v|)`` for ``q = (w, v)``.

    For a pure quaternion ``(0, θ n / 2)`` this is the unit quaternion of the rotation by θ about n.
    Smooth everywhere, gradients included (``sin|v|/|v|`` uses :func:`gems.safe_math.sinc`).
    """
    q = _q(q)
    v = q[..., 1:]
    r = safe_norm(v)
    ew = jnp.exp(q[..., :1])
    return ew * jnp.concatenate([jnp.cos(r)[..., None], sinc(r)[..., None] * v], axis=-1)


def log(q) -> jax.Array:
    """Principal quaternion logarithm, ``(log|q|, atan2(|v|, w) v/|v|)``.

    For a unit quaternion the scalar part is 0 and the vector part is half the rotation vector when
    ``w >= 0``. At ``v = 0`` with ``w > 0`` the result is ``(log w, 0)`` with finite gradients; at
    ``v = 0`` with ``w < 0`` the logarithm is not unique (any axis): ``(log|w|, 0)`` is returned.
    """
    q = _q(q)
    w, v = q[..., 0], q[..., 1:]
    s = safe_norm(v)
    r = jnp.sqrt(w * w + s * s)
    ang = jnp.arctan2(s, w)
    # atan2(s, w) / s -> 1 / w as s -> 0 (w > 0); double where keeps the gradient finite.
    small = s == 0
    coef = jnp.where(small, jnp.where(w > 0, 1.0 / jnp.where(w == 0, 1.0, w), 0.0), ang / jnp.where(small, 1.0, s))
    return jnp.concatenate([jnp.log(r)[..., None], coef[..., None] * v], axis=-1)


def power(q, t) -> jax.Array:
    """``q**t = exp(t log q)`` for unit ``q``; ``t`` (``(...)``) broadcasts against the batch."""
    t = as_float(t, "t")
    return exp(t[..., None] * log(q))
