"""Quaternion algebra, batched, scalar-first ``(w, x, y, z)``.

This module is shared by every gem that rotates things (III.1, III.4, III.6, III.8, ...). Every
function takes arrays whose *last* axis holds the four components and broadcasts over the leading
(batch) axes. Rotation matrices act on column vectors: ``v_new = to_matrix(q) @ v``.

A unit quaternion ``q = (cos(θ/2), sin(θ/2) n)`` represents the rotation by angle θ about the unit
axis n; ``q`` and ``-q`` represent the same rotation (the double cover S³ → SO(3)).

Interpolation: :func:`slerp` is Shoemake's spherical linear interpolation with Morrison's extra
spins (GG III.1, pp. 96-97), with :func:`slerp_exp` (the exponential form, a reference) and
:func:`angular_velocity` (the constant angular velocity of that path).

References: Shoemake (1985), "Animating rotation with quaternion curves", SIGGRAPH; GG III.6
(p. 124) for the matrix of a quaternion; GG III.1 (Morrison, pp. 96-97) for spin-slerp.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from gems._validate import as_float, check_integer, check_trailing_shape, check_values
from gems.safe_math import safe_norm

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
    "slerp",
    "slerp_exp",
    "angular_velocity",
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


def _series_cut(dtype):
    """Below this value of the squared argument the Taylor polynomials below are exact to rounding."""
    return jnp.finfo(dtype).eps ** 0.25


def _cos_sqrt(s):
    """``cos(√s)`` for ``s >= 0``: an entire function of ``s``, smooth to every order at ``s = 0``.

    Writing the even functions of a norm as functions of the *squared* norm keeps their higher
    derivatives right at 0 (``cos(safe_norm(v))`` has the right gradient there but a zero Hessian).
    """
    small = s < _series_cut(s.dtype)
    r = jnp.sqrt(jnp.where(small, 1.0, s))
    return jnp.where(small, 1.0 - s / 2.0 * (1.0 - s / 12.0 * (1.0 - s / 30.0)), jnp.cos(r))


def _sinc_sqrt(s):
    """``sin(√s)/√s`` for ``s >= 0`` (entire in ``s``; 1 at 0), smooth to every order at ``s = 0``."""
    small = s < _series_cut(s.dtype)
    r = jnp.sqrt(jnp.where(small, 1.0, s))
    return jnp.where(small, 1.0 - s / 6.0 * (1.0 - s / 20.0 * (1.0 - s / 42.0)), jnp.sin(r) / r)


def _atan_ratio_series(u):
    """``atan(√u)/√u = 1 - u/3 + u²/5 - u³/7 + u⁴/9 - …``, exact to rounding for ``0 <= u < _series_cut``."""
    return 1.0 - u * (1.0 / 3.0 - u * (1.0 / 5.0 - u * (1.0 / 7.0 - u / 9.0)))


def _atan2_ratio(s, w):
    """``atan2(√s, w)/√s`` for ``s >= 0``: ``1/w`` at ``s = 0`` when ``w > 0`` (smooth there), 0 when ``w <= 0``.

    For ``w > 0`` and small ``u = s/w²`` it is ``atan(√u)/√u / w``, a polynomial in ``u``; at
    ``s = 0``, ``w <= 0`` the true value is infinite (the logarithm of a negative real has no
    preferred axis) and 0 is returned. Finite gradients everywhere (double ``where``).
    """
    pos = w > 0
    wp = jnp.where(pos, w, 1.0)
    u = s / (wp * wp)
    series = pos & (u < _series_cut(s.dtype))
    g = _atan_ratio_series(jnp.where(series, u, 0.0)) / wp
    zero = s == 0
    r = jnp.sqrt(jnp.where(zero | series, 1.0, s))
    exact = jnp.where(zero, 0.0, jnp.arctan2(r, w) / r)
    return jnp.where(series, g, exact)


def exp(q) -> jax.Array:
    """Quaternion exponential, ``e^w (cos|v|, sin|v| v/|v|)`` for ``q = (w, v)``.

    For a pure quaternion ``(0, θ n / 2)`` this is the unit quaternion of the rotation by θ about n.
    Smooth everywhere, derivatives of every order included: ``cos|v|`` and ``sin|v|/|v|`` are
    evaluated as functions of ``|v|²``.
    """
    q = _q(q)
    v = q[..., 1:]
    s = jnp.sum(v * v, axis=-1)
    ew = jnp.exp(q[..., :1])
    return ew * jnp.concatenate([_cos_sqrt(s)[..., None], _sinc_sqrt(s)[..., None] * v], axis=-1)


def log(q) -> jax.Array:
    """Principal quaternion logarithm, ``(log|q|, atan2(|v|, w) v/|v|)``.

    For a unit quaternion the scalar part is 0 and the vector part is half the rotation vector when
    ``w >= 0``. At ``v = 0`` with ``w > 0`` the result is ``(log w, 0)``, smooth there (derivatives
    of every order); at ``v = 0`` with ``w < 0`` the logarithm is not unique (any axis):
    ``(log|w|, 0)`` is returned. The zero quaternion gives ``-inf`` in the scalar part.
    """
    q = _q(q)
    w, v = q[..., 0], q[..., 1:]
    s = jnp.sum(v * v, axis=-1)
    coef = _atan2_ratio(s, w)
    return jnp.concatenate([0.5 * jnp.log(w * w + s)[..., None], coef[..., None] * v], axis=-1)


def power(q, t) -> jax.Array:
    """``q**t = exp(t log q)`` for unit ``q``; ``t`` (``(...)``) broadcasts against the batch."""
    t = as_float(t, "t")
    return exp(t[..., None] * log(q))


# ---------------------------------------------------------------------------------------------
# Spherical linear interpolation with extra spins (GG III.1, Morrison, pp. 96-97)
# ---------------------------------------------------------------------------------------------

#: Below ``sin θ <= _SPIN_AXIS_ULPS * eps`` the two keys are the same orientation at working
#: precision: they define no axis, and extra spins are dropped (see :func:`slerp`).
_SPIN_AXIS_ULPS = 8.0


def _sincospi(x):
    """``(sin πx, cos πx)`` with the argument reduced exactly, so both are exact at half-integers.

    ``x = n/2 + r`` with ``n = round(2x)`` and ``|r| <= 1/4`` (the subtraction is exact), then the
    quadrant ``n mod 4`` picks ``±sin πr`` or ``±cos πr``. At an integer ``x = k`` this gives
    ``sin = 0`` and ``cos = (-1)^k`` exactly, which is what makes the weight of the far key in
    :func:`slerp` exactly zero at ``t = 0`` and ``t = 1`` for any number of spins.
    Differentiable: ``round`` contributes a zero derivative.
    """
    n = jnp.round(2.0 * x)
    r = x - 0.5 * n
    m = n - 4.0 * jnp.floor(0.25 * n)
    s, c = jnp.sin(jnp.pi * r), jnp.cos(jnp.pi * r)
    sin = jnp.where(m == 0, s, jnp.where(m == 1, c, jnp.where(m == 2, -s, -c)))
    cos = jnp.where(m == 0, c, jnp.where(m == 1, -s, jnp.where(m == 2, -c, s)))
    return sin, cos


def _spin_args(q0, q1, spins, t=None):
    """Validate and promote the arguments of the slerp family; return arrays of one float dtype."""
    q0, q1 = _q(q0, "q0"), _q(q1, "q1")
    check_integer(spins, "spins")
    k = jnp.asarray(spins)
    floats = [q0, q1] if t is None else [q0, q1, as_float(t, "t")]
    dtype = jnp.result_type(*floats)
    shapes = [q0.shape[:-1], q1.shape[:-1], k.shape] + ([] if t is None else [jnp.shape(floats[2])])
    try:
        jnp.broadcast_shapes(*shapes)
    except ValueError as err:
        raise ValueError(
            f"the batch shapes of q0 {q0.shape[:-1]}, q1 {q1.shape[:-1]}, spins {k.shape}"
            + ("" if t is None else f" and t {jnp.shape(floats[2])}")
            + " do not broadcast together"
        ) from err
    for name, q in (("q0", q0), ("q1", q1)):
        msg = f"{name} must be nonzero quaternions (they are normalised)"
        check_values(lambda n: n > 0, jnp.sum(q * q, axis=-1), msg)
    out = [q0.astype(dtype), q1.astype(dtype), k.astype(dtype)]
    if t is not None:
        out.append(floats[2].astype(dtype))
    return out


def _even_trig(x, x2):
    """``(sin x, cos x, sin x / x)`` from ``x`` and ``x2 = x²``, the even two smooth in ``x2`` at 0.

    Below the series cut ``cos`` and ``sinc`` are polynomials in ``x2`` (so they are as smooth
    as ``x2`` is, to every order); above it they come from the same ``sin x``, ``cos x`` as the
    first output: one sine and one cosine per element in all.
    """
    small = x2 < _series_cut(x2.dtype)
    sn, cs = jnp.sin(x), jnp.cos(x)
    cos = jnp.where(small, 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0)), cs)
    sinc = jnp.where(small, 1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)), sn / jnp.where(small, 1.0, x))
    return sn, cos, sinc


def _safe_sqrt(x):
    """``sqrt(x)`` with value and gradient 0 at ``x = 0`` (double where)."""
    zero = x == 0
    return jnp.where(zero, 0.0, jnp.sqrt(jnp.where(zero, 1.0, x)))


def _dot4(p, q):
    """Dot product over the last axis of length 4, written out: one fused elementwise loop on CPU
    (a reduction over a minor axis of length 4 compiles to a slow separate kernel)."""
    return p[..., 0] * q[..., 0] + p[..., 1] * q[..., 1] + p[..., 2] * q[..., 2] + p[..., 3] * q[..., 3]


def _spin_frame(q0, q1):
    """Everything about a pair of keys that does not depend on ``t``, computed once per pair.

    With ``B = ±q1`` on the hemisphere of ``A = q0`` (so ``A·B >= 0``), ``a = A/|A|`` and
    ``b = B/|B|``, the path lies on the great circle through ``a`` and ``b``. Its tangents are the
    components of the difference ``D = B - A`` orthogonal to ``a`` and to ``b``: ``D`` is computed
    without cancellation error (a floating-point difference is exact to rounding *of the result*),
    so the tangent, and with it the spin axis, is accurate to a few ulps even when θ is tiny, where
    the gem's two-term formula loses ``eps/θ``.

    Returns ``a, b, Pa, Pb, na, nb, theta, theta2, deg``: ``Pa = ⊥_a(D)/|B|`` and
    ``Pb = ⊥_b(-D)/|A|`` (both of length sin θ, which are ``na`` and ``nb``), θ, θ² (evaluated so
    that it is smooth in the inputs at θ = 0, for the even functions of θ) and ``deg``, true where
    sin θ is at rounding level (no spin axis).
    """
    c = _dot4(q0, q1)
    B = jnp.where((c < 0)[..., None], -q1, q1)
    A = q0
    nA = jnp.sqrt(_dot4(A, A))
    nB = jnp.sqrt(_dot4(B, B))
    a, b = A / nA[..., None], B / nB[..., None]
    # Keys of very different norms: first scale B by the power of two (exact) nearest |A|/|B|, so
    # that the radial part of D, which rounding in a would leak into the tangent, stays small.
    # For unit keys the scale is exactly 1.
    scale = jnp.ldexp(jnp.ones_like(nA), jnp.round(jnp.log2(nA / nB)).astype(jnp.int32))
    Bs, nBs = B * scale[..., None], nB * scale
    D = Bs - A
    Pa = (D - _dot4(a, D)[..., None] * a) / nBs[..., None]  # ⊥_a(B)/|B|: length sin θ
    Pb = (_dot4(b, D)[..., None] * b - D) / nA[..., None]  # ⊥_b(A)/|A|: length sin θ
    s2 = _dot4(Pa, Pa)  # sin²θ
    na, nb = _safe_sqrt(s2), _safe_sqrt(_dot4(Pb, Pb))
    cos = _dot4(a, b)  # cos θ >= 0 (to rounding)
    theta = 2.0 * jnp.arctan(na / (1.0 + cos))  # in [0, π/2]; tan(θ/2) = sin θ/(1 + cos θ) has no cancellation
    # θ² = u (atan(√u)/√u)² with u = tan²θ: a polynomial in sin²θ/cos²θ near θ = 0
    pos = cos > 0
    u = s2 / jnp.where(pos, cos * cos, 1.0)
    series = pos & (u < _series_cut(u.dtype))
    theta2 = jnp.where(series, u * _atan_ratio_series(jnp.where(series, u, 0.0)) ** 2, theta * theta)
    deg = na <= _SPIN_AXIS_ULPS * jnp.finfo(A.dtype).eps
    return a, b, Pa, Pb, na, nb, theta, theta2, deg


def _sinc_theta(theta, theta2, sin_theta):
    """``sin θ / θ`` from the frame's θ, θ² and sin θ (no further sine): a polynomial in θ² near 0."""
    small = theta2 < _series_cut(theta2.dtype)
    series = 1.0 - theta2 / 6.0 * (1.0 - theta2 / 20.0 * (1.0 - theta2 / 42.0))
    return jnp.where(small, series, sin_theta / jnp.where(small, 1.0, theta))


def _unit(P, n, deg):
    """``P/n`` with ``n = |P|``, or 0 where the pair is degenerate (double where: finite gradients)."""
    return P / jnp.where(deg | (n == 0), 1.0, n)[..., None]


def slerp(q0, q1, t, spins=0) -> jax.Array:
    """Spherical linear interpolation from ``q0`` to ``q1`` with ``spins`` extra revolutions.

    Morrison's spin-slerp (GG III.1, pp. 96-97): the shorter arc of Shoemake's slerp, plus ``k``
    whole extra turns about the same axis, traversed at constant angular speed.

    Parameters
    ----------
    q0, q1 : array_like, shape ``(..., 4)``
        Start and end orientations, scalar first ``(w, x, y, z)``. They are normalised here (a
        drifted key is fine); the zero quaternion raises ``ValueError`` (NaN under ``jit``).
    t : array_like, shape ``(...)``
        Interpolation parameter: ``t = 0`` gives ``q0``, ``t = 1`` the end key; values outside
        ``[0, 1]`` extrapolate along the same great circle.
    spins : int or integer array, shape ``(...)``
        Extra revolutions ``k``: ``0`` is the shortest path, ``k > 0`` adds ``k`` full turns in the
        same sense, ``k = -1`` goes the long way round, ``k <= -2`` adds turns in the opposite sense.
        Non-integers raise ``ValueError`` (a fractional ``k`` would miss the end key); under ``jit``
        an integer dtype is required (checked on the dtype, since values cannot be seen).

    Returns
    -------
    q : jax.Array, shape ``broadcast(q0.shape[:-1], q1.shape[:-1], t.shape, spins.shape) + (4,)``
        Unit quaternions. The batch shapes of ``q0``, ``q1``, ``t`` and ``spins`` broadcast by NumPy
        rules: one pair ``(4,)`` with ``t`` of shape ``(T,)`` gives a path ``(T, 4)``; ``N`` pairs
        ``(N, 4)`` with ``t[:, None]`` of shape ``(T, 1)`` give ``(T, N, 4)``.

    Notes
    -----
    Let ``B = q1`` if ``q0·q1 >= 0`` and ``B = -q1`` otherwise (the same orientation on the
    hemisphere of ``A = q0``, so the path is the shorter one: the C code's ``bflip``), ``θ`` the
    angle between ``A`` and ``B`` on S³ (``0 <= θ <= π/2``) and ``φ = θ + kπ``. Then

    ``q(t) = [sin(θ - tφ) A + sin(tφ) B] / sin θ = A ⊗ exp(tφ û),   A* ⊗ B = exp(θ û)``,

    a great circle of S³ run at constant speed ``|φ|``: the body turns about the fixed axis ``û``
    (body frame) through the 3-D angle ``2tφ``, i.e. ``2θ + 2kπ`` in all. ``q(1) = (-1)^k B``:
    the same orientation as ``q1``, reached after ``k`` extra turns.

    *Evaluation.* The two-term formula is exact mathematics but poor arithmetic: for ``k != 0`` its
    weights are ``O(1/sin θ)`` and cancel, so in float32 it loses ``eps/θ`` (and with ``acos``
    for θ, ``eps/θ²``). Here the same path is evaluated as ``q(t) = cos(tφ) a + sin(tφ) p`` with
    ``a = q0/|q0|`` and the unit tangent ``p`` taken from the *difference* ``B - A``, which
    floating point subtracts with an error relative to the (small) result; ``tφ`` is split as
    ``tθ + π tk`` with an exact ``sin πx``, ``cos πx``; and for ``t > 1/2`` the circle is run
    backwards from the end key. Consequences (tested): the norm is 1 to a few ulps; the error
    against the exact path of the given keys stays at a few ulps for every θ, not ``eps/θ`` (for
    unit keys; keys of unequal norm, whose normalisation cannot be exact, lose ``eps/θ`` times
    their norm mismatch); the end keys are hit to one ulp of ``q0/|q0|`` and ``(-1)^k B/|B|`` for
    any number of spins, the weight of the other key being exactly zero there.

    *Degenerate keys.* For ``k = 0`` the path is smooth in ``q0``, ``q1`` and ``t`` everywhere,
    including ``q0 = ±q1`` (where it is the constant ``q0``): the even functions of θ are
    evaluated from θ² and ``sin(tθ)/sin θ`` as ``t sinc(tθ)/sinc θ``, so values and derivatives
    of every order are finite and correct there.
    With ``k != 0`` and ``q0 = ±q1`` there is no axis to spin about and the limit does not exist
    (it depends on the direction from which ``q1`` approaches ``q0``). Spins are then dropped and
    the path is the constant ``q0``, but only when ``sin θ <= 8 eps`` (θ below ~9.5e-7 rad in
    float32, 1.8e-15 in float64): where the keys agree to rounding. ``quatspin.c`` drops them
    below ``1 - cos θ < 1e-6`` (θ < 1.4e-3 rad, a 0.16° turn), and also returns an unnormalised
    lerp there; here every separation that is visible in the data keeps its spins. Gradients are
    finite everywhere (double ``where``).

    At ``q0·q1 = 0`` (orientations 180° apart) ``B = q1`` is used: all paths have the same length
    and the spin axis is well defined. The hemisphere choice is discontinuous there, as it must be.

    References
    ----------
    J. Morrison, "Quaternion interpolation with extra spins", Graphics Gems III (1992), pp. 96-97.
    K. Shoemake, "Animating rotation with quaternion curves", SIGGRAPH (1985).

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> from gems.transform.quaternion import from_axis_angle, slerp
    >>> a = jnp.array([1.0, 0.0, 0.0, 0.0])
    >>> b = from_axis_angle(jnp.array([0.0, 0.0, 1.0]), jnp.pi / 4)
    >>> path = slerp(a, b, jnp.linspace(0, 1, 5), spins=1)   # 45° plus one full turn about z
    >>> path.shape
    (5, 4)
    """
    q0, q1, k, t = _spin_args(q0, q1, spins, t)
    a, b, Pa, Pb, na, nb, theta, theta2, deg = _spin_frame(q0, q1)
    k = jnp.where(deg, 0.0, k)  # no axis: no spins
    sinc_theta = _sinc_theta(theta, theta2, na)
    near = t <= 0.5  # evaluate from the nearer key: the end key is then hit exactly
    tau = jnp.where(near, t, 1.0 - t)
    x = jnp.where(near[..., None], a, b)
    P = jnp.where(near[..., None], Pa, Pb)
    U = _unit(P, jnp.where(near, na, nb), deg)
    parity = k - 2.0 * jnp.floor(0.5 * k)
    sign = jnp.where(near, 1.0, 1.0 - 2.0 * parity)  # (-1)^k on the way back from the end key
    spi, cpi = _sincospi(tau * k)
    # q = cos(τφ) x + sin(τφ) U with τφ = τθ + πτk, and sin(τθ) U = [sin(τθ)/sin θ] P written as
    # τ sinc(τθ)/sinc θ · P: for k = 0 the path is then smooth (every order) through θ = 0.
    st, ct, sct = _even_trig(tau * theta, tau * tau * theta2)
    # the three weights per sample are materialised before the 4-component combination:
    # otherwise XLA fuses them into it and evaluates every sine and cosine four times
    cx, cp, cu = jax.lax.optimization_barrier(
        (sign * (ct * cpi - st * spi), sign * (tau * sct / sinc_theta * cpi), sign * (ct * spi))
    )
    return cx[..., None] * x + cp[..., None] * P + cu[..., None] * U


def slerp_exp(q0, q1, t, spins=0) -> jax.Array:
    """Spin-slerp in exponential form, ``A ⊗ exp(t (θ + kπ)/θ · log(A* ⊗ B))``: a reference.

    Same arguments, broadcasting, hemisphere rule and degenerate-key rule as :func:`slerp`, but
    built from the group operations (:func:`multiply`, :func:`log`, :func:`exp`), so it is an
    independent check of the two-term formula and of the identity proved in the III.1 chapter:
    ``Slerp(A, B, k; t) = A exp(t φ û)`` with ``A* B = exp(θ û)`` and ``φ = θ + kπ``. Its
    accuracy for small θ with ``k != 0`` is that of ``log`` near the identity (about ``eps/θ``
    relative in the axis); use :func:`slerp` in production.

    Returns
    -------
    q : jax.Array, shape ``broadcast(...) + (4,)``
        As :func:`slerp`; equal to it to rounding.
    """
    q0, q1, k, t = _spin_args(q0, q1, spins, t)
    a = normalize(q0)
    b = normalize(jnp.where((_dot4(q0, q1) < 0)[..., None], -q1, q1))
    v = log(multiply(conjugate(a), b))[..., 1:]  # θ û, θ in [0, π/2]
    theta = safe_norm(v)
    deg = jnp.sin(theta) <= _SPIN_AXIS_ULPS * jnp.finfo(q0.dtype).eps
    scale = 1.0 + jnp.where(deg, 0.0, k * jnp.pi / jnp.where(deg, 1.0, theta))  # φ/θ
    w = (t * scale)[..., None] * v
    return multiply(a, exp(jnp.concatenate([jnp.zeros_like(w[..., :1]), w], axis=-1)))


def angular_velocity(q0, q1, spins=0, frame: str = "world") -> jax.Array:
    """Angular velocity of the spin-slerp path, ``(..., 3)`` in radians per unit of ``t``.

    The path ``q(t) = A ⊗ exp(tφ û)`` turns at the constant rate ``2φ = 2(θ + kπ)`` about a fixed
    axis, so the angular velocity is the same at every ``t``: ``ω_body = 2 vec(q* ⊗ dq/dt) = 2φ û``
    in the body frame and ``ω_world = 2 vec(dq/dt ⊗ q*) = 2φ R(A) û`` in the world frame (both
    constant along the path). Its norm ``2|θ + kπ|`` is the 3-D angle turned in all.

    Parameters
    ----------
    q0, q1 : array_like, shape ``(..., 4)``
        Keys, as in :func:`slerp`.
    spins : int or integer array, shape ``(...)``
        Extra revolutions, as in :func:`slerp` (dropped for degenerate keys, where ω is then 0).
    frame : {"world", "body"}
        Express ω in world coordinates (``v_world = R(q) v_body``) or in the body's own frame.

    Returns
    -------
    omega : jax.Array, shape ``broadcast(q0.shape[:-1], q1.shape[:-1], spins.shape) + (3,)``
    """
    if frame not in ("world", "body"):
        raise ValueError(f'frame must be "world" or "body", got {frame!r}')
    q0, q1, k = _spin_args(q0, q1, spins)
    a, _, Pa, _, na, _, theta, theta2, deg = _spin_frame(q0, q1)
    k = jnp.where(deg, 0.0, k)
    # dq/dt at t = 0 is φ p with p = Pa / sin θ; θ/sin θ = 1/sinc θ is smooth at θ = 0.
    qdot = Pa / _sinc_theta(theta, theta2, na)[..., None] + (k * jnp.pi)[..., None] * _unit(Pa, na, deg)
    prod = multiply(qdot, conjugate(a)) if frame == "world" else multiply(conjugate(a), qdot)
    return 2.0 * prod[..., 1:]
