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
import numpy as np
from jax import lax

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


def _float_layout(dtype):
    """``(unsigned int type, signed int type, mantissa bits, all-ones exponent field, bias)`` of a float dtype."""
    fi = jnp.finfo(dtype)
    nbits = 8 * jnp.dtype(dtype).itemsize
    utype = {16: jnp.uint16, 32: jnp.uint32, 64: jnp.uint64}[nbits]
    stype = {16: jnp.int16, 32: jnp.int32, 64: jnp.int64}[nbits]
    emax = 2 ** (nbits - 1 - fi.nmant) - 1
    return utype, stype, fi.nmant, emax, emax // 2


def _pow2(e, dtype):
    """``2**e`` for integer ``e`` in the normal range of ``dtype`` (clipped to it), built from its bits."""
    utype, stype, nm, emax, bias = _float_layout(dtype)
    e = jnp.clip(e, 1 - bias, bias).astype(stype)
    return lax.bitcast_convert_type((e + bias).astype(utype) << nm, dtype)


def _ldexp(x, k):
    """``x · 2**k`` for an integer array ``k`` of any size (two exact power-of-two factors)."""
    h = k // 2
    return x * _pow2(h, x.dtype) * _pow2(k - h, x.dtype)


def _max_abs(x, axis=-1):
    """Largest magnitude along ``axis`` (written out for the short axes used here: one fused loop)."""
    x = jnp.abs(jnp.moveaxis(x, axis, 0))
    m = x[0]
    for xi in x[1:]:
        m = jnp.maximum(m, xi)
    return m


def _rescaled(q):
    """``(q · 2**k, k)``, exact in every component, with ``|q · 2**k|²`` free of over- and underflow.

    When every vector of the batch has its largest magnitude in ``[2**-L, 2**L]`` (``L`` a quarter of the
    exponent range: the common case, and the only one where nothing needs doing) it returns ``(q, 0)``;
    the check is one pass over the batch and the choice is made once for the batch (``lax.cond``). Otherwise
    see :func:`_rescaled_bits`.
    """
    fi = jnp.finfo(q.dtype)
    m = _max_abs(lax.stop_gradient(q))
    lo, hi = 2.0 ** (fi.minexp // 4), 2.0 ** (fi.maxexp // 4)
    moderate = jnp.all((m >= lo) & (m <= hi))
    return lax.cond(moderate, _unscaled, _rescaled_bits, q)


def _unscaled(q):
    """``(q, 0)``: the branch of :func:`_rescaled` where nothing needs doing.

    A module-level function, not a lambda: ``lax.cond`` caches its traced branches by function identity,
    so outside ``jit`` a fresh lambda would re-trace and recompile the cond on every call.
    """
    _, stype, _, _, _ = _float_layout(q.dtype)
    return q, jnp.zeros(q.shape[:-1], stype)


def _rescaled_bits(q):
    """``(q · 2**k, k)``, exact in every component, with the largest magnitude along the last axis in ``[2, 4)``.

    Built on the bits (exponent fields), not by multiplication: XLA on CPU flushes subnormal numbers to
    zero in arithmetic, so ``q * 2**k`` would turn a quaternion of subnormal components into the zero
    quaternion; here their mantissas are converted exactly. The direction is kept bit for bit, except
    for components below ``2**-bias`` relative to the largest (far below rounding), which become 0; and
    the squares of the result neither overflow nor underflow. ``k`` is an integer array ``(...)``
    (``0`` where a component is inf or NaN: those propagate). This is how every function here avoids
    forming ``|q|²`` of a huge or tiny quaternion (GG III.6's ``2/|q|²`` included). Zero derivative of
    the scale, as a piecewise constant should have; the derivative of ``q · 2**k`` is ``2**k``.
    """
    dt = q.dtype
    utype, stype, nm, emax, bias = _float_layout(dt)
    bits = lax.bitcast_convert_type(lax.stop_gradient(q), utype)
    E = ((bits >> nm) & utype(emax)).astype(stype)
    M = bits & utype(2**nm - 1)
    sgn = jnp.where((bits >> (8 * jnp.dtype(dt).itemsize - 1)) > 0, -1.0, 1.0).astype(dt)
    Emax = jnp.max(E, axis=-1)
    special = Emax == emax  # inf or NaN somewhere: leave q alone
    k = jnp.where(special, 0, jnp.where(Emax > 0, bias + 1 - Emax, bias - 1)).astype(stype)
    kk = k[..., None]
    F = E + kk  # the new exponent field of a normal component
    normal = lax.bitcast_convert_type(
        (bits & ~(utype(emax) << nm)) | (jnp.clip(F, 0, emax - 1).astype(utype) << nm), dt
    )
    normal = jnp.where(F >= 1, normal, 0.0 * sgn)
    # a subnormal component: M · 2**(1 - bias - nm) exactly, times 2**k
    sub = sgn * M.astype(dt) * _pow2(1 - bias - nm + kk, dt)
    sub = jnp.where(kk >= nm, sub, jnp.where(Emax[..., None] == 0, sgn * M.astype(dt) * _pow2(-nm, dt), 0.0 * sgn))
    qs = jnp.where(E >= 1, normal, sub)
    # value from the bits, derivative 2**k from the straight-through product (its value is 0)
    scale = lax.stop_gradient(_ldexp(jnp.ones_like(q[..., 0]), k)[..., None])
    qs = qs + (q * scale - lax.stop_gradient(q * scale))
    return jnp.where(special[..., None], q, qs), k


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
    """Euclidean norm, shape ``(...)``; its gradient at 0 is 0 rather than NaN.

    Computed on ``q`` scaled by an exact power of two, so it is right for every finite ``q`` whose norm
    is representable (``|q|²`` itself may over- or underflow). A norm below the smallest normal number
    comes out 0 where XLA flushes subnormal results to zero (its CPU backend does).
    """
    qs, k = _rescaled(_q(q))
    return _ldexp(safe_norm(qs, axis=-1), -k)


def inverse(q) -> jax.Array:
    """Multiplicative inverse ``q* / |q|²`` (any nonzero quaternion; inf where ``1/|q|`` overflows)."""
    qs, k = _rescaled(_q(q))
    return _ldexp(conjugate(qs) / jnp.sum(qs * qs, axis=-1, keepdims=True), k[..., None])


def normalize(q) -> jax.Array:
    """``q / |q|`` for any finite nonzero ``q`` (scaled first: no overflow or underflow in ``|q|²``).

    The zero quaternion has no direction: the result is NaN there.
    """
    qs, _ = _rescaled(_q(q))
    return qs / jnp.sqrt(jnp.sum(qs * qs, axis=-1, keepdims=True))


def dot(p, q) -> jax.Array:
    """Four-dimensional dot product, shape ``(...)``; ``cos`` of the angle between ``p`` and ``q`` on S³."""
    return jnp.sum(_q(p, "p") * _q(q, "q"), axis=-1)


def canonical(q) -> jax.Array:
    """The representative with ``w >= 0`` of ``{q, -q}`` (ties at ``w = 0`` are left as they are)."""
    q = _q(q)
    return jnp.where(q[..., :1] < 0, -q, q)


def to_matrix(q) -> jax.Array:
    """Rotation matrix for column vectors, ``(..., 4) -> (..., 3, 3)``.

    The entries are GG III.6's matrix (p. 128) with ``2`` replaced by ``2 / |q|²``, so any finite
    nonzero ``q`` gives the rotation of ``q / |q|`` (as ``urot.c`` does); ``q`` is first scaled by an
    exact power of two, so ``|q|²`` cannot over- or underflow. The zero quaternion gives NaN.
    """
    q, _ = _rescaled(_q(q))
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


def _shepperd(m) -> jax.Array:
    """Shepperd's method on an (exactly or nearly) orthogonal matrix: of the four algebraically equivalent
    formulas, each matrix uses the one whose pivot (``1 + trace`` or ``1 + 2 m_ii - trace``) is largest,
    so no division by a small number happens."""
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


def _quadratic_forms() -> np.ndarray:
    """``E[i, j]``, symmetric 4×4, with ``to_matrix(q)[i, j] = qᵀ E[i, j] q`` for unit ``q``."""
    E = np.zeros((3, 3, 4, 4))
    w, x, y, z = range(4)
    for i, signs in enumerate(((1, 1, -1, -1), (1, -1, 1, -1), (1, -1, -1, 1))):
        E[i, i] = np.diag(signs)
    for (i, j), terms in {
        (0, 1): ((x, y, 2), (w, z, -2)), (1, 0): ((x, y, 2), (w, z, 2)),
        (0, 2): ((x, z, 2), (w, y, 2)), (2, 0): ((x, z, 2), (w, y, -2)),
        (1, 2): ((y, z, 2), (w, x, -2)), (2, 1): ((y, z, 2), (w, x, 2)),
    }.items():
        for a, b, c in terms:
            E[i, j, a, b] += c / 2
            E[i, j, b, a] += c / 2
    return E


_E = _quadratic_forms()


def _nearest_rotation_quaternion(m) -> jax.Array:
    """Quaternion of the rotation ``R`` nearest ``m`` in the Frobenius norm: the unit eigenvector of the
    largest eigenvalue of the symmetric ``K(m) = Σ m_ij E_ij``, since ``tr(Rᵀm) = qᵀK(m)q`` and
    ``|m - R|²_F = |m|²_F + 3 - 2 tr(Rᵀm)`` (Horn 1987; Bar-Itzhack 2000)."""
    K = jnp.einsum("...ij,ijab->...ab", m, jnp.asarray(_E, m.dtype))
    _, vecs = jnp.linalg.eigh(K)
    return canonical(vecs[..., :, -1])


def _det3(m):
    return (
        m[..., 0, 0] * (m[..., 1, 1] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 1])
        - m[..., 0, 1] * (m[..., 1, 0] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 0])
        + m[..., 0, 2] * (m[..., 1, 0] * m[..., 2, 1] - m[..., 1, 1] * m[..., 2, 0])
    )


def from_matrix(m) -> jax.Array:
    """Unit quaternion with ``w >= 0`` of the rotation nearest ``m``, ``(..., 3, 3) -> (..., 4)``.

    What is computed: the rotation ``R`` that minimises the Frobenius distance ``|m - R|_F`` (the
    orthogonal factor of the polar decomposition ``m = R S`` when ``det m > 0``; scipy's ``from_matrix``
    projects the same way, with an SVD), and its quaternion. So a scaled rotation ``c R`` gives ``R``,
    and a slightly non-orthogonal, noisy or sheared matrix gives its nearest rotation.

    How: a matrix that is a rotation to rounding (``|m mᵀ - I| <= 32 eps`` entrywise) takes Shepperd's
    method: of the four algebraically equivalent formulas, the one whose pivot (``1 + trace`` or
    ``1 + 2 m_ii - trace``) is largest, so no division by a small number happens; it is exact to
    rounding there, and its first derivatives are set to those of the projection (the body-frame
    rotation ``skew(Rᵀ dm)``), so they are the same on both paths. Any other matrix takes the eigenvector
    of the largest eigenvalue of Bar-Itzhack's symmetric 4×4 matrix ``K(m)`` (linear in ``m``), whose
    maximiser of ``qᵀKq = tr(R(q)ᵀ m)`` is exactly the nearest rotation's quaternion (Horn 1987). Under
    ``jit`` the eigen path runs only when a batch holds a non-rotation. Matrices outside a moderate range
    of magnitudes are first scaled by an exact power of two (``|m|²`` would over- or underflow).

    ``det m <= 0`` (a reflection, or a singular matrix) raises ``ValueError`` when ``m`` is concrete:
    it is no rotation, however distorted. Under ``jit`` the result there is still the quaternion of the
    nearest rotation (for a reflection, ``U diag(1, 1, -1) Vᵀ`` of the SVD); a NaN entry gives NaN.

    References: S. W. Shepperd, "Quaternion from rotation matrix", J. Guidance and Control 1 (1978);
    B. K. P. Horn, "Closed-form solution of absolute orientation using unit quaternions", JOSA A 4 (1987);
    I. Y. Bar-Itzhack, "New method for extracting the quaternion from a rotation matrix", J. Guidance,
    Control, and Dynamics 23 (2000).
    """
    m = as_float(m, "m")
    check_trailing_shape(m, (3, 3), "m")
    fi = jnp.finfo(m.dtype)
    mx = jnp.maximum(_max_abs(_max_abs(m)), fi.tiny)  # (...)
    lo, hi = 2.0 ** (fi.minexp // 4), 2.0 ** (fi.maxexp // 4)
    moderate = (mx >= lo) & (mx <= hi)
    ms = jnp.where(moderate[..., None, None], m, _rescaled(m.reshape(m.shape[:-2] + (9,)))[0].reshape(m.shape))
    # (rotations stay bit for bit as they are)
    check_values(
        lambda d: d > 0, _det3(ms),
        "m must have a positive determinant (a rotation, possibly scaled, noisy or slightly non-orthogonal); "
        "det m <= 0 is a reflection or a singular matrix, not a rotation",
    )
    gram = jnp.einsum("...ij,...kj->...ik", ms, ms)
    orth = _max_abs(_max_abs(gram - jnp.eye(3, dtype=m.dtype))) <= 32 * fi.eps

    return lax.cond(jnp.all(orth), _from_matrix_fast, _from_matrix_general, ms, orth)


def _from_matrix_fast(ms, orth=None):
    """Shepperd's quaternion of the rotation(s) ``ms``, with the projection's first derivatives (see from_matrix).

    Module-level (as is :func:`_from_matrix_general`), so that ``lax.cond`` reuses its traced branches
    between eager calls instead of recompiling them each time.
    """
    q0 = lax.stop_gradient(_shepperd(ms))
    # derivative of the projection at a rotation R: dR = R [ω]× with [ω]× = skew(Rᵀ dm), i.e.
    # dq = q ⊗ (0, ω)/2; written as f(m) - stop_gradient(f(m)), value 0 exactly, derivative f'
    A = jnp.einsum("...ji,...jk->...ik", lax.stop_gradient(ms), ms)
    om = 0.5 * jnp.stack([A[..., 2, 1] - A[..., 1, 2], A[..., 0, 2] - A[..., 2, 0], A[..., 1, 0] - A[..., 0, 1]], -1)
    f = 0.5 * multiply(q0, jnp.concatenate([jnp.zeros_like(om[..., :1]), om], -1))
    return q0 + (f - lax.stop_gradient(f))


def _from_matrix_general(ms, orth):
    return jnp.where(orth[..., None], _from_matrix_fast(ms), _nearest_rotation_quaternion(ms))


def from_axis_angle(axis, angle) -> jax.Array:
    """Quaternion ``(cos(angle/2), sin(angle/2) n)`` of the rotation by ``angle`` about ``n = axis/|axis|``.

    Parameters
    ----------
    axis : array_like, shape ``(..., 3)``
        Any finite nonzero vector (normalised here, after an exact power-of-two scaling, so tiny and
        huge axes are fine). A zero axis defines no rotation: ``ValueError`` when the array is
        concrete; under ``jit`` the result is NaN in all four components (not a rotation).
    angle : array_like, shape ``(...)``
        Radians; broadcasts against the batch of ``axis``.
    """
    axis = as_float(axis, "axis")
    check_trailing_shape(axis, (3,), "axis")
    msg = "axis must be a nonzero 3-vector (a zero axis defines no rotation)"
    check_values(lambda a: np.max(np.abs(a), axis=-1, keepdims=True) > 0, axis, msg)
    half = 0.5 * as_float(angle, "angle")[..., None]
    a, _ = _rescaled(axis)
    bad = (_max_abs(a) == 0)[..., None]
    a = jnp.where(bad, 1.0, a)  # double where: finite gradients elsewhere
    n = a / jnp.sqrt(jnp.sum(a * a, axis=-1, keepdims=True))
    q = jnp.concatenate([jnp.broadcast_to(jnp.cos(half), n[..., :1].shape), jnp.sin(half) * n], axis=-1)
    return jnp.where(bad, jnp.nan, q)


def rotation_angle(q) -> jax.Array:
    """Rotation angle in ``[0, π]`` of a unit quaternion, ``2 atan2(|v|, |w|)``; shape ``(...)``.

    ``atan2`` keeps full precision near 0 and π, where ``2 acos|w|`` loses half the digits. A
    non-unit ``q`` gives the angle of ``q/|q|`` (any finite magnitude: it is scaled first).
    """
    q, _ = _rescaled(_q(q))
    return 2.0 * jnp.arctan2(safe_norm(q[..., 1:]), jnp.abs(q[..., 0]))


def to_axis_angle(q) -> tuple[jax.Array, jax.Array]:
    """``(axis (..., 3), angle (...))`` with angle in ``[0, π]``; the axis of the identity is ``(0, 0, 1)``."""
    q = canonical(_rescaled(_q(q))[0])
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
    of every order). At ``v = 0`` with ``w < 0`` (a negative real) every ``(log|w|, π n)`` with a unit
    ``n`` is a logarithm (``exp(π n) = -1``); the module returns ``n = (1, 0, 0)``, like the complex
    ``log(-1) = iπ``, so that ``exp(log q) = q``, ``power(q, 1) = q`` and ``power(q, -1) = q⁻¹`` hold
    there too. The axis jumps across that branch cut (the length of the vector part tends to π from
    every side); gradients stay finite. ``q`` is scaled by an exact power of two first, so any finite
    nonzero magnitude works (``log|q| = log|q s| - log s``). The zero quaternion gives ``-inf`` in
    the scalar part and 0 in the vector part.
    """
    q = _q(q)
    qs, kq = _rescaled(q)
    w, v = qs[..., 0], qs[..., 1:]
    s = jnp.sum(v * v, axis=-1)
    coef = _atan2_ratio(s, w)
    negreal = (s == 0) & (w < 0)
    vec = jnp.where(negreal[..., None], jnp.array([jnp.pi, 0.0, 0.0], dtype=q.dtype), coef[..., None] * v)
    return jnp.concatenate([(0.5 * jnp.log(w * w + s) - kq.astype(q.dtype) * np.log(2.0))[..., None], vec], axis=-1)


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


def _spin_args(q0, q1, spins, t=None, rescale=True):
    """Validate and promote the arguments of the slerp family; return arrays of one float dtype.

    With ``rescale`` the keys are multiplied by exact powers of two (:func:`_rescaled`), so that
    their squared norms neither overflow nor underflow; the directions are unchanged bit for bit.
    """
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
        check_values(lambda a: np.max(np.abs(a), axis=-1, keepdims=True) > 0, q, msg)  # NumPy: subnormals count
    q0, q1 = q0.astype(dtype), q1.astype(dtype)
    if rescale:
        q0, q1 = _rescaled(q0)[0], _rescaled(q1)[0]
    out = [q0, q1, k.astype(dtype)]
    if t is not None:
        out.append(floats[2].astype(dtype))
    return out


def _safe_sqrt(x):
    """``sqrt(x)`` with value and gradient 0 at ``x = 0`` (double where)."""
    zero = x == 0
    return jnp.where(zero, 0.0, jnp.sqrt(jnp.where(zero, 1.0, x)))


def _dot4(p, q):
    """Dot product over the last axis of length 4, written out: one fused elementwise loop on CPU
    (a reduction over a minor axis of length 4 compiles to a slow separate kernel)."""
    return p[..., 0] * q[..., 0] + p[..., 1] * q[..., 1] + p[..., 2] * q[..., 2] + p[..., 3] * q[..., 3]


def _pow2_ratio(AA, BB):
    """A power of two within a factor ``√2·√2`` of ``sqrt(AA/BB)`` (exactly 1 when ``BB/2 <= AA <= 2 BB``),
    read off the exponent bits of ``AA/BB``: no logarithm or power."""
    utype, stype, nm, emax, bias = _float_layout(AA.dtype)
    r = AA / BB
    e = ((lax.bitcast_convert_type(r, utype) >> nm) & utype(emax)).astype(stype) - bias  # floor(log2 r)
    h = jnp.where(e >= 0, (e + 1) // 2, -((-e) // 2))  # about log2(r)/2, 0 for r in [1/2, 2)
    return _pow2(h, AA.dtype)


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
    scale = _pow2_ratio(nA * nA, nB * nB)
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

    *How it is evaluated.* The two-term formula is exact mathematics but, for ``k != 0``, poor
    arithmetic: its two weights are of size ``1/sin θ`` and cancel to give a result of size one, so
    every rounding error in ``A`` and ``B`` is multiplied by ``1/θ``; and ``θ = acos(A·B)`` is itself
    inaccurate for small θ, where the cosine is flat (an error ε in ``A·B`` moves θ by ``ε/θ``). In
    float64 that rarely shows; in float32, the precision of GPUs and game engines, it does (the III.1
    chapter's float32 figure). Here the same curve is evaluated as ``cos(tφ) x + sin(tφ) u`` with
    ``x = A/|A|`` and four precautions:

    1. *The tangent from a difference.* ``u`` is computed from ``D = ρB - A`` (``ρ`` an exact power of
       two that brings ``|ρB|`` near ``|A|``): its component orthogonal to ``x``, divided by its length
       ``sin θ``. A floating-point subtraction is accurate relative to its *result*, so ``u``, and with
       it the spin axis, is accurate to a few ulps however small θ is. The angle is
       ``θ = 2 atan(sin θ/(1 + cos θ))``, which never cancels, with ``sin²θ = |D|² - (x·D)²`` (over
       ``|ρB|²``) from dot products of ``D``, which does not cancel either.
    2. *Exact end keys.* ``tφ = tθ + πtk`` is reduced exactly: ``tk = m/2 + r`` with an integer ``m``
       and ``|r| <= 1/4`` (the subtraction is exact), one sine and cosine of ``β = tθ + πr``, and the
       quadrant ``m mod 4`` swaps and negates them. For ``t > 1/2`` the circle is run backwards from
       ``(-1)^k B``. So the weight of the far key is *exactly* zero at ``t = 0`` and ``t = 1`` for any
       number of spins, and the path lands on its keys to one ulp of ``q0/|q0|`` and
       ``(-1)^k B/|B|`` (the naive ``sin(θ + kπ)`` misses them by ``k`` ulps of π and more).
    3. *Coinciding keys* (below). For ``k = 0`` the even functions of θ come from θ² and
       ``sin(tθ)/sin θ`` is written ``t sinc(tθ) θ/sin θ``, polynomials in θ² near 0.
    4. *Keys of any magnitude.* The keys are first scaled by exact powers of two (on their bits, so
       that subnormal keys survive XLA's flush-to-zero on CPU), so ``|q|²`` cannot over- or underflow;
       a drifted key is fine, the zero quaternion raises ``ValueError`` (NaN under ``jit``).

    Consequences (tested): the norm is 1 to a few ulps; the error against the exact path of the given
    keys stays at a few ulps for every θ, not ``eps/θ`` (for unit keys; keys of unequal norm, whose
    normalisation cannot be exact, lose ``eps/θ`` times their norm mismatch).

    *Cost.* Everything is a function of six dot products per sample (of the keys and of ``D``), so
    the work is scalar: one arctangent, one sine and one cosine, three reciprocal square roots and two
    divisions, then ``q_i = cA A_i + cB B_i + cD D_i`` per component. On a CPU, XLA fuses elementwise
    work into loops but ends a loop at each expensive operation (division, root, transcendental) that
    has several users, writing the value to memory and reading it back; for large batches that memory
    traffic, not the arithmetic, bounds the time. (The previous version of this function evaluated
    two sines, two cosines, a logarithm and a power per sample, and about as many loops.)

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
    cA, cB, cD, gB = _slerp_coefficients(q0, q1, t, k)
    # the only work per component: q_i = cA A_i + cB B_i + cD D_i, with the difference D_i = ρB_i - A_i of
    # the exactly scaled keys formed here again (one subtraction), so that it keeps its full accuracy
    return cA[..., None] * q0 + cB[..., None] * q1 + cD[..., None] * (gB[..., None] * q1 - q0)


def _slerp_coefficients(q0, q1, t, k):
    """Per-sample scalars of :func:`slerp`: ``q = cA q0 + cB q1 + cD (gB q1 - q0)`` (see its Notes).

    ``q0``, ``q1`` come scaled by :func:`_spin_args` (largest component in ``[2, 4)``). Everything here
    is a function of six dot products of the keys and of their difference, so the work per sample is
    scalar, and it is written with as few operations as XLA treats as expensive (one arctangent, one
    sine, one cosine, three reciprocal square roots, two divisions), because on CPU each expensive
    value with several users ends a fused loop: the intermediate is written to memory and read back.
    """
    dt = q0.dtype
    eps = jnp.finfo(dt).eps
    A, B0 = [q0[..., i] for i in range(4)], [q1[..., i] for i in range(4)]
    dot = lambda u, v: u[0] * v[0] + u[1] * v[1] + u[2] * v[2] + u[3] * v[3]
    AB0 = dot(A, B0)
    sB = jnp.where(AB0 < 0, -1.0, 1.0).astype(dt)  # the hemisphere flip (quatspin.c's bflip)
    B = [x * sB for x in B0]
    AA, BB, AB = dot(A, A), dot(B0, B0), jnp.abs(AB0)
    rho = _pow2_ratio(AA, BB)  # |ρB| ≈ |A|, so that D has a small radial part
    gB = rho * sB
    D = [x * gB - y for x, y in zip(B0, A)]  # exact scalings, one rounding: accurate relative to |D|
    AD, BD, DD = dot(A, D), dot(B, D), dot(D, D)
    iA, iB = lax.rsqrt(AA), lax.rsqrt(BB)  # 1/|A|, 1/|B|
    iAA, iBB = iA * iA, iB * iB
    # sin²θ from either key's frame: |D - (a·D) a|²/|ρB|² and |(b·D) b - D|²/|A|² (no cancellation)
    xa = DD - AD * AD * iAA
    xb = DD - BD * BD * iBB
    sa2 = jnp.where(xa >= 0, xa, 0.0) * iBB / (rho * rho)
    sb2 = jnp.where(xb >= 0, xb, 0.0) * iAA
    near = t <= 0.5  # evaluate from the nearer key: the end key is then hit exactly
    s2 = jnp.where(near, sa2, sb2)
    pos_s = s2 > 0
    i_n = lax.rsqrt(jnp.where(pos_s, s2, 1.0))  # 1/sin θ (double where: finite gradients at 0)
    n = jnp.where(pos_s, s2 * i_n, 0.0)  # sin θ
    cos = AB * iA * iB  # cos θ >= 0
    theta = 2.0 * jnp.arctan(n / (1.0 + cos))  # tan(θ/2) = sin θ/(1 + cos θ): no cancellation
    pos = cos > 0
    u = s2 / jnp.where(pos, cos * cos, 1.0)
    cut = _series_cut(dt)
    series = pos & (u < cut)
    theta2 = jnp.where(series, u * _atan_ratio_series(jnp.where(series, u, 0.0)) ** 2, theta * theta)
    deg = sa2 <= (_SPIN_AXIS_ULPS * eps) ** 2  # no spin axis: the keys agree to rounding
    k = jnp.where(deg, 0.0, k)
    k0 = k == 0
    tau = jnp.where(near, t, 1.0 - t)
    parity = k - 2.0 * jnp.floor(0.5 * k)
    sign = jnp.where(near, 1.0, 1.0 - 2.0 * parity)  # (-1)^k on the way back from the end key
    # τφ = τθ + πτk = β + (π/2)·m with τk = m/2 + r exactly, |r| <= 1/4, β = τθ + πr: one sine and
    # cosine of β, turned by the quadrant m mod 4 (exact), so sin = 0 and cos = ±1 exactly at τ = 0
    x = tau * k
    m = jnp.round(2.0 * x)
    beta = tau * theta + jnp.pi * (x - 0.5 * m)
    quad = m - 4.0 * jnp.floor(0.25 * m)
    x2 = tau * tau * theta2  # (τθ)², smooth at θ = 0: for k = 0 the even functions come from it
    small = k0 & (x2 < cut)
    sb_, cb_ = jnp.sin(beta), jnp.cos(beta)
    cb_ = jnp.where(small, 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0)), cb_)
    sinc_b = jnp.where(small, 1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)), sb_ / jnp.where(small, 1.0, beta))
    sin_tp = jnp.where(quad == 0, sb_, jnp.where(quad == 1, cb_, jnp.where(quad == 2, -sb_, -cb_)))
    cos_tp = jnp.where(quad == 0, cb_, jnp.where(quad == 1, -sb_, jnp.where(quad == 2, -cb_, sb_)))
    # θ/sin θ: a polynomial in θ² near 0 (smooth to every order), θ · (1/sin θ) elsewhere
    small_t = theta2 < cut
    inv_sinc = jnp.where(small_t, 1.0 + theta2 / 6.0 * (1.0 + theta2 * (7.0 / 60.0) * (1.0 + theta2 * (31.0 / 294.0))), theta * i_n)
    # q = cos(τφ) x + w P, P the tangent of length sin θ: for k = 0, w = sin(τθ)/sin θ written as
    # τ sinc(τθ) θ/sin θ (smooth through θ = 0, every order); otherwise w = sin(τφ)/sin θ
    w = sign * jnp.where(k0, tau * sinc_b * inv_sinc, sin_tp * jnp.where(k0, 0.0, i_n))
    cx = sign * cos_tp
    # near: x = A/|A|, P = (D - (A·D/|A|²) A)/|ρB|;  far: x = B/|B|, P = ((B·D/|B|²) B - D)/|A|
    cD = jnp.where(near, w * iB / rho, -w * iA)
    cA = jnp.where(near, cx * iA - cD * AD * iAA, 0.0)
    cB = jnp.where(near, 0.0, (cx * iB + w * BD * iBB * iA) * sB)
    return cA, cB, cD, gB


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
