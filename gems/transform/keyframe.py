"""Keyframing affine transformations: interpolate the parts of a matrix, not its entries (GG III.5).

Dana's gem (GG III.5, pp. 121–123) is a short list of rules for moving an object smoothly between key
transformations ``M_0, M_1, …`` given as matrices:

1. Do not interpolate matrix entries. Take each key apart into parameters that can be interpolated
   one by one (Thomas's *unmatrix*, Graphics Gems II pp. 320–323; here GG III.3's
   :func:`gems.transform.affine_decomposition.decompose_affine`, which returns the same scale, shear
   and translation for keys with ``det > 0``, and the rotation as a quaternion; for a mirrored key,
   ``det < 0``, unmatrix negates all three scales and the rotation's rows, while ``decompose_affine``
   by default negates only ``s3`` and the third row), interpolate those, and put the matrix back
   together.
2. Interpolate scale factors in log space: halfway between 0.5 and 2 is 1, not 1.25.
3. Take rotations the short way, and relative to the object's own frame: express each segment as
   the motion *relative to its first key*, ``D = M_i⁻¹ M_(i+1)``, interpolate from the identity to
   ``D``, and apply the result after ``M_i``.
4. Interpolate scale, shear and rotation linearly (per segment), translation with a spline, and, for
   constant speed, reparameterise the spline by arc length.

This module is a working keyframe interpolator built on those rules, with the naive alternatives
kept as options so that their failures can be shown:

* :func:`interpolate`: key times and ``4 × 4`` key matrices in, matrices at any batch of times out.
  Rotation by slerp (GG III.1's :func:`gems.transform.quaternion.slerp`), by squad across keys (C¹,
  for any key times) or by Euler-angle lerp (Thomas's angles, the unmatrix way); scale in log space
  or linearly; translation linearly, by a Catmull–Rom (cardinal) spline or a natural cubic spline,
  optionally at constant speed per segment or along the whole track; absolute or relative (the gem's
  three-step recipe); affine keys, or projective keys split by GG III.2's decomposition
  (:func:`gems.transform.projective_decomposition.affine_then_projective`), each normalised to
  ``d* = 1`` first so that ``λ M`` and ``M`` give the same path.
* The pieces: :func:`lerp`, :func:`lerp_log`, :func:`wrap_angle`, :func:`shortest_angle_delta`,
  :func:`euler_from_matrix`, :func:`matrix_from_euler`, :func:`spline_tangents`, :func:`spline`,
  :func:`segment_lengths`, :func:`squad_controls`.

Conventions: column vectors, ``x_new = M @ x``; a key is ``M = T R N S`` (scale first, then the
local shear ``N``, the rotation and the translation), as in
:class:`gems.transform.affine_decomposition.AffineFactors`. Euler angles are Thomas's
``(rx, ry, rz)`` with ``R = Rz(rz) Ry(ry) Rx(rx)`` (rotate about x first). Angles in radians.

References: Dana, GG III.5 (1992); Thomas, "Decomposing a matrix into simple transformations",
Graphics Gems II (1991); Shoemake & Duff, "Matrix animation and polar decomposition", GI '92;
Shoemake, "Animating rotation with quaternion curves", SIGGRAPH '85.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_trailing_shape, check_values, is_concrete
from gems.safe_math import safe_div, safe_norm
from gems.transform import quaternion as quat
from gems.transform.affine_decomposition import compose_linear, decompose_affine, decompose_linear
from gems.transform.projective_decomposition import affine_then_projective

__all__ = [
    "TRANSLATIONS",
    "ROTATIONS",
    "SCALES",
    "SPEEDS",
    "lerp",
    "lerp_log",
    "wrap_angle",
    "shortest_angle_delta",
    "euler_from_matrix",
    "matrix_from_euler",
    "spline_tangents",
    "spline",
    "segment_lengths",
    "squad_controls",
    "interpolate",
]

TRANSLATIONS = ("linear", "catmull_rom", "natural")
ROTATIONS = ("slerp", "squad", "euler")
SCALES = ("log", "linear")

_GL_NODES, _GL_WEIGHTS = (np.asarray(a) for a in np.polynomial.legendre.leggauss(8))
_SUBINTERVALS = 16
_NEWTON_STEPS = 4


# ---------------------------------------------------------------------------------------------
# scalar rules


def lerp(a, b, t) -> jax.Array:
    """Linear interpolation ``a + t (b - a)``; ``t`` broadcasts against ``a`` and ``b`` (add axes as needed)."""
    a, b, t = as_float(a, "a"), as_float(b, "b"), as_float(t, "t")
    return a + t * (b - a)


def lerp_log(s0, s1, t) -> jax.Array:
    """Interpolate positive scale factors in log space: ``exp((1 - t) ln s0 + t ln s1) = s0^(1-t) s1^t``.

    GG III.5, p. 121: halfway from 0.5 to 2 this gives 1 (a linear blend gives 1.25). Equal ratios
    take equal times, so a zoom looks uniform. ``s0``, ``s1`` must be positive: called eagerly a
    non-positive value raises ``ValueError``; under ``jit`` it gives NaN (or 0 for a zero scale).
    """
    s0, s1, t = as_float(s0, "s0"), as_float(s1, "s1"), as_float(t, "t")
    for name, s in (("s0", s0), ("s1", s1)):
        check_values(lambda a: a > 0, s, f"{name} must be positive for log-space interpolation")
    return jnp.exp(jnp.log(s0) + t * (jnp.log(s1) - jnp.log(s0)))


def wrap_angle(a) -> jax.Array:
    """Angle(s) reduced to ``[-π, π)`` (radians)."""
    a = as_float(a, "a")
    return a - 2 * jnp.pi * jnp.floor((a + jnp.pi) / (2 * jnp.pi))


def shortest_angle_delta(a0, a1) -> jax.Array:
    """The signed turn of least magnitude from angle ``a0`` to ``a1``, in ``[-π, π)`` (radians).

    GG III.5, p. 122: from 10° to 350° it is -20°, not +340°.
    """
    return wrap_angle(as_float(a1, "a1") - as_float(a0, "a0"))


def _check_finite(x, name):
    """Eagerly, ``ValueError`` unless every entry of ``x`` is finite (NaN and inf keys are rejected)."""
    if is_concrete(x) and not np.all(np.isfinite(np.asarray(x))):
        raise ValueError(f"{name} must be finite (got NaN or inf)")


def _clamp(x, lo, hi):
    """``x`` limited to ``[lo, hi]``, with derivative 1 on the closed interval.

    ``jnp.clip`` gives the derivative 1/2 where ``x`` ties a bound, which halved the velocity at every
    key time (both bounds tie there) and quartered it at the end keys.
    """
    return jnp.where(x < lo, lo, jnp.where(x > hi, hi, x))


# ---------------------------------------------------------------------------------------------
# Thomas's Euler angles


def euler_from_matrix(R) -> jax.Array:
    """Thomas's unmatrix angles ``(rx, ry, rz)`` of a rotation matrix, ``(..., 3, 3) -> (..., 3)``.

    ``R = Rz(rz) @ Ry(ry) @ Rx(rx)`` (column vectors: rotate about x first, then y, then z), with
    ``ry`` in ``[-π/2, π/2]`` and ``rx``, ``rz`` in ``(-π, π]``.

    Notes
    -----
    ``rz = atan2(R10, R00)`` and ``ry = atan2(-R20, hypot(R00, R10))`` (accurate near ±π/2, where
    unmatrix's ``asin`` loses half its digits). ``rx`` is *not* taken from ``atan2(R21, R22)``: near
    gimbal lock both entries are ``O(cos ry)`` and carry rounding errors of ``O(eps)``, so ``rx`` and
    ``rz`` would each be wrong by ``eps / cos ry`` (a round-trip error of 8e-4 at ``ry = π/2 - 1e-14``).
    Instead ``rx`` is read off row 1 of ``Rz(rz)ᵀ R = Ry(ry) Rx(rx)``, which is ``(0, cos rx, -sin rx)``
    whatever the accuracy of ``rz``: ``rx = atan2(sin rz R02 - cos rz R12, cos rz R11 - sin rz R01)``
    (Day's method). The angles then rebuild ``R`` to a few ulps at, near and far from the lock. At
    gimbal lock (``hypot(R00, R10) <= 16 eps``) only ``rx - rz`` or ``rx + rz`` is defined and the
    result has ``rz = 0``. (unmatrix.c's own branch for that case, ``atan2(-row[2].x, row[1].y)``,
    uses the wrong entry; it is unreachable in double precision anyway, since ``cos(asin(±1)) ≈ 6e-17``
    is not 0.) Non-finite entries raise ``ValueError`` eagerly and give NaN under ``jit``.
    """
    R = as_float(R, "R")
    check_trailing_shape(R, (3, 3), "R")
    _check_finite(R, "R")
    x0, y0 = R[..., 0, 0], R[..., 1, 0]
    c = safe_norm(jnp.stack([x0, y0], axis=-1), axis=-1)
    ry = jnp.arctan2(-R[..., 2, 0], c)
    lock = c <= 16 * jnp.finfo(R.dtype).eps
    rz = jnp.arctan2(jnp.where(lock, 0.0, y0), jnp.where(lock, 1.0, x0))  # double where: no NaN gradient
    cz, sz = jnp.cos(rz), jnp.sin(rz)
    rx = jnp.arctan2(sz * R[..., 0, 2] - cz * R[..., 1, 2], cz * R[..., 1, 1] - sz * R[..., 0, 1])
    return jnp.stack([rx, ry, rz], axis=-1)


def matrix_from_euler(angles) -> jax.Array:
    """``Rz(rz) @ Ry(ry) @ Rx(rx)`` from ``angles = (rx, ry, rz)`` (radians), ``(..., 3) -> (..., 3, 3)``."""
    a = as_float(angles, "angles")
    check_trailing_shape(a, (3,), "angles")
    cx, cy, cz = jnp.cos(a[..., 0]), jnp.cos(a[..., 1]), jnp.cos(a[..., 2])
    sx, sy, sz = jnp.sin(a[..., 0]), jnp.sin(a[..., 1]), jnp.sin(a[..., 2])
    rows = [
        [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
        [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
        [-sy, cy * sx, cy * cx],
    ]
    return jnp.stack([jnp.stack(r, axis=-1) for r in rows], axis=-2)


# ---------------------------------------------------------------------------------------------
# translation splines (piecewise cubic Hermite)


def _times(times) -> jax.Array:
    times = as_float(times, "times")
    if times.ndim != 1 or times.shape[0] < 2:
        raise ValueError(f"times must have shape (K,) with K >= 2 keys, got {tuple(times.shape)}")
    _check_finite(times, "times")
    if is_concrete(times):
        d = np.diff(np.asarray(times))
        if not np.all(d > 0):
            raise ValueError("times must be strictly increasing")
    return times


def _check_kind(kind):
    if kind not in TRANSLATIONS:
        raise ValueError(f"translation/kind must be one of {TRANSLATIONS}, got {kind!r}")


def _points(times, points) -> jax.Array:
    p = as_float(points, "points")
    if p.ndim != 2 or p.shape[0] != times.shape[0]:
        raise ValueError(f"points must have shape (K, d) with K = {times.shape[0]} keys, got {tuple(p.shape)}")
    _check_finite(p, "points (the key positions)")
    return p


def _tangents(times, p, kind, tension):
    """Per-segment end tangents ``(K-1, 2, d)`` (``dp/dt`` at the start and the end of each segment)."""
    h = jnp.diff(times)[:, None]
    chord = jnp.diff(p, axis=0) / h  # (K-1, d)
    if kind == "linear":
        return jnp.stack([chord, chord], axis=1)
    if kind == "catmull_rom":
        inner = (p[2:] - p[:-2]) / (times[2:] - times[:-2])[:, None]
        m = jnp.concatenate([chord[:1], inner, chord[-1:]], axis=0) * (1 - tension)
    else:  # natural cubic spline: C² with zero second derivative at both ends
        K = p.shape[0]
        hh = jnp.diff(times)
        A = jnp.zeros((K, K), p.dtype)
        rhs = jnp.zeros_like(p)
        A = A.at[0, 0].set(2.0).at[0, 1].set(1.0)
        rhs = rhs.at[0].set(3.0 * chord[0])
        A = A.at[K - 1, K - 2].set(1.0).at[K - 1, K - 1].set(2.0)
        rhs = rhs.at[K - 1].set(3.0 * chord[-1])
        if K > 2:
            i = jnp.arange(1, K - 1)
            A = A.at[i, i - 1].set(hh[1:]).at[i, i].set(2.0 * (hh[:-1] + hh[1:])).at[i, i + 1].set(hh[:-1])
            rhs = rhs.at[1:-1].set(3.0 * (hh[1:, None] * chord[:-1] + hh[:-1, None] * chord[1:]))
        m = jnp.linalg.solve(A, rhs)
    return jnp.stack([m[:-1], m[1:]], axis=1)


def spline_tangents(times, points, *, kind: str = "catmull_rom", tension=0.0) -> jax.Array:
    """End tangents ``dp/dt`` of each segment of a translation spline, ``(K-1, 2, d)``.

    Parameters
    ----------
    times : (K,) strictly increasing key times, ``K >= 2``.
    points : (K, d) key positions.
    kind : {"linear", "catmull_rom", "natural"}
        ``"linear"``: the chord slope at both ends (piecewise-linear motion). ``"catmull_rom"``: the
        cardinal spline, tangent ``(1 - tension)(p_(i+1) - p_(i-1)) / (t_(i+1) - t_(i-1))`` at an
        interior key and the one-sided chord slope times ``(1 - tension)`` at the two end keys
        (tension 0 is Catmull–Rom; tension 1 stops at every key). C¹. ``"natural"``: the natural
        cubic spline (C², zero second derivative at the ends), from a ``K × K`` tridiagonal solve.
    tension : float or scalar array
        Only for ``"catmull_rom"``.

    Returns
    -------
    (K-1, 2, d): ``[i, 0]`` is ``dp/dt`` at ``t_i+`` and ``[i, 1]`` at ``t_(i+1)-``.
    """
    _check_kind(kind)
    times = _times(times)
    p = _points(times, points)
    return _tangents(times, p.astype(jnp.result_type(p, times)), kind, as_float(tension, "tension"))


def _locate(times, t):
    """Segment index ``i`` (``(...)``, int) and local parameter ``u`` in [0, 1]; ``t`` is clamped to the keys."""
    tc = _clamp(t, times[0], times[-1])
    i = jnp.clip(jnp.searchsorted(times, tc, side="right") - 1, 0, times.shape[0] - 2)
    u = (tc - times[i]) / (times[i + 1] - times[i])
    return i, _clamp(u, 0.0, 1.0)


def _hermite(p0, p1, m0, m1, h, u):
    """Cubic Hermite point at ``u`` in [0, 1]; tangents are ``dp/dt`` and ``h`` the segment duration."""
    u = u[..., None]
    u2, u3 = u * u, u * u * u
    return (
        (2 * u3 - 3 * u2 + 1) * p0
        + (u3 - 2 * u2 + u) * (h[..., None] * m0)
        + (-2 * u3 + 3 * u2) * p1
        + (u3 - u2) * (h[..., None] * m1)
    )


def _hermite_velocity(p0, p1, m0, m1, h, u):
    """``dp/du`` of :func:`_hermite` (``u`` in [0, 1])."""
    u = u[..., None]
    u2 = u * u
    return (6 * u2 - 6 * u) * (p0 - p1) + (3 * u2 - 4 * u + 1) * (h[..., None] * m0) + (3 * u2 - 2 * u) * (h[..., None] * m1)


def _segment_pieces(times, p, tangents, i):
    return p[i], p[i + 1], tangents[i, 0], tangents[i, 1], times[i + 1] - times[i]


def _length_between(pieces, a, b):
    """Arc length of the Hermite piece from ``u = a`` to ``u = b`` (8-point Gauss–Legendre).

    ``pieces`` = ``(p0, p1, m0, m1, h)`` with points ``(..., d)`` and ``h`` ``(...)``, broadcasting with ``a``, ``b``.
    """
    p0, p1, m0, m1, h = pieces
    x = jnp.asarray(_GL_NODES, a.dtype)
    w = jnp.asarray(_GL_WEIGHTS, a.dtype)
    half = 0.5 * (b - a)
    u = (0.5 * (a + b))[..., None] + half[..., None] * x  # (..., 8)
    e = lambda q: q[..., None, :]  # noqa: E731  (one axis for the quadrature nodes)
    v = _hermite_velocity(e(p0), e(p1), e(m0), e(m1), h[..., None], u)
    return half * jnp.sum(w * safe_norm(v, axis=-1), axis=-1)


def _length_tables(times, p, tangents):
    """Cumulative arc length at ``_SUBINTERVALS + 1`` equally spaced ``u`` per segment, ``(K-1, n+1)``."""
    seg = jnp.arange(times.shape[0] - 1)
    grid = jnp.linspace(0.0, 1.0, _SUBINTERVALS + 1, dtype=p.dtype)
    p0, p1, m0, m1, h = _segment_pieces(times, p, tangents, seg)
    e = lambda q: q[:, None, :]  # noqa: E731  (one axis for the sub-intervals)
    parts = _length_between((e(p0), e(p1), e(m0), e(m1), h[:, None]), grid[:-1], grid[1:])  # (K-1, n)
    return jnp.concatenate([jnp.zeros_like(parts[:, :1]), jnp.cumsum(parts, axis=1)], axis=1)


def _arc_length_parameter(times, p, tangents, tables, i, u):
    """The spline parameter whose arc length from the segment start is ``u`` times the segment's length."""
    table = tables[i]  # (..., n+1)
    n = _SUBINTERVALS
    target = u * table[..., -1]
    j = jnp.clip(jnp.sum(table[..., 1:-1] <= target[..., None], axis=-1), 0, n - 1)
    lo = jnp.take_along_axis(table, j[..., None], axis=-1)[..., 0]
    hi = jnp.take_along_axis(table, (j + 1)[..., None], axis=-1)[..., 0]
    a = j.astype(p.dtype) / n
    b = (j + 1).astype(p.dtype) / n
    rest = target - lo
    s = a + (b - a) * _clamp(safe_div(rest, hi - lo), 0.0, 1.0)
    pieces = _segment_pieces(times, p, tangents, i)
    for _ in range(_NEWTON_STEPS):
        g = _length_between(pieces, a, s) - rest
        speed = safe_norm(_hermite_velocity(*pieces, s), axis=-1)
        s = _clamp(s - safe_div(g, speed), a, b)
    return s


SPEEDS = (False, True, "segment", "track")


def _speed_mode(constant_speed):
    """``False`` -> None, ``True``/``"segment"`` -> ``"segment"``, ``"track"`` -> ``"track"``."""
    if isinstance(constant_speed, str):
        if constant_speed not in ("segment", "track"):
            raise ValueError(f"constant_speed must be one of {SPEEDS}, got {constant_speed!r}")
        return constant_speed
    if isinstance(constant_speed, (bool, np.bool_)):
        return "segment" if constant_speed else None
    raise ValueError(f"constant_speed must be one of {SPEEDS}, got {constant_speed!r}")


def _track_locate(times, tables, t):
    """Segment and arc-length fraction for one constant speed over the whole track.

    Time runs uniformly over the total length: at ``t`` the object has covered the fraction
    ``(t - t_0)/(t_(K-1) - t_0)`` of the whole path. Returns the segment ``i`` and the fraction ``u`` of
    that segment's length covered. A track of zero length falls back to the key times.
    """
    seg = tables[:, -1]
    cum = jnp.concatenate([jnp.zeros_like(seg[:1]), jnp.cumsum(seg)])
    total = cum[-1]
    tc = _clamp(t, times[0], times[-1])
    S = (tc - times[0]) / (times[-1] - times[0]) * total
    last = times.shape[0] - 2
    i = jnp.clip(jnp.searchsorted(cum, S, side="right") - 1, 0, last)
    u = _clamp(safe_div(S - cum[i], seg[i]), 0.0, 1.0)
    end = (tc >= times[-1]) & (seg[-1] == 0)  # a last segment of zero length: still reach the last key
    i, u = jnp.where(end, last, i), jnp.where(end, jnp.ones_like(u), u)
    i0, u0 = _locate(times, t)
    zero = total == 0
    return jnp.where(zero, i0, i), jnp.where(zero, u0, u)


def _spline_eval(times, p, tangents, tables, t, mode):
    """Positions ``(..., d)``, and the segment ``i`` and fraction ``u`` that the other parts of a key follow."""
    if mode == "track":
        i, u = _track_locate(times, tables, t)
    else:
        i, u = _locate(times, t)
    s = u if mode is None else _arc_length_parameter(times, p, tangents, tables, i, u)
    return _hermite(*_segment_pieces(times, p, tangents, i), s), i, u


def _bucketed(t, fill):
    """``t`` flattened and padded with ``fill`` to a bucket size (at least 32, then powers of 2), and the inverse.

    The jitted evaluators are compiled once per shape of ``t``; padding to a few bucket sizes lets one
    compiled program serve every batch of 1 to 32 times (a single frame, a stencil, a short track), and
    so on. Each time is evaluated independently, so the padding does not change the values.
    """
    shape, n = t.shape, int(np.prod(t.shape, dtype=np.int64))
    m = max(32, 1 << max(n - 1, 0).bit_length())
    flat = t.reshape(-1)
    if m > n:
        flat = jnp.concatenate([flat, jnp.broadcast_to(fill, (m - n,)).astype(t.dtype)])

    def unpad(out):
        return out[:n].reshape(shape + out.shape[1:])

    return flat, unpad


@functools.partial(jax.jit, static_argnames=("kind", "mode"))
def _spline_core(times, p, t, tension, kind, mode):
    tangents = _tangents(times, p, kind, tension)
    tables = _length_tables(times, p, tangents) if mode is not None else None
    return _spline_eval(times, p, tangents, tables, t, mode)[0]


def spline(times, points, t, *, kind: str = "catmull_rom", tension=0.0, constant_speed: bool | str = False) -> jax.Array:
    """Evaluate a translation spline through key positions at times ``t``.

    Parameters
    ----------
    times : (K,) strictly increasing key times.
    points : (K, d) key positions.
    t : (...) evaluation times; clamped to ``[times[0], times[-1]]`` (the first and last keys hold).
    kind, tension : see :func:`spline_tangents`.
    constant_speed : {False, True, "segment", "track"}
        ``True`` (or ``"segment"``): each segment is reparameterised by arc length (GG III.5, p. 123):
        the path is the same curve, but equal time steps inside a segment cover equal distances, so
        the speed is constant between two keys, and the keys are still reached at their times (the
        speed changes at the keys, by the ratio of the segments' lengths per duration).
        ``"track"``: one speed over the whole track, total length over total time; the key
        positions are then passed at the times that split the duration in proportion to the arc
        length, not at their key times (only the first and the last are kept).

    Returns
    -------
    (..., d) positions.

    Notes
    -----
    Each segment is a cubic Hermite curve in ``u = (t - t_i)/(t_(i+1) - t_i)``. For constant speed
    the arc length ``s(u) = ∫ |dp/du|`` is tabulated at 17 points per segment with 8-point
    Gauss–Legendre quadrature; ``s(u*) = u · s(1)`` is then solved by locating the sub-interval and
    four safeguarded Newton steps (each with its own quadrature), differentiable throughout.
    A segment of zero length stays put.

    *Derivatives at key times* (``jax.jacfwd``/``jacrev`` in ``t``) are those of the segment that
    starts at the key (at the last key: of the segment that ends there), i.e. the right-sided
    derivative. The Catmull–Rom and natural splines are C¹, so this is *the* velocity there; for
    ``"linear"`` and for ``constant_speed="segment"`` the velocity jumps at interior keys and the
    right-sided one is returned. Before the first key and after the last the position holds and the
    derivative is 0.

    Non-finite keys or times raise ``ValueError`` eagerly; a NaN evaluation time gives NaN. Under
    ``jit`` non-increasing times give NaN or wrong segments; eagerly they raise ``ValueError``.
    """
    _check_kind(kind)
    times = _times(times)
    p = _points(times, points)
    t = as_float(t, "t")
    dtype = jnp.result_type(times, p, t)
    flat, unpad = _bucketed(t.astype(dtype), times[0].astype(dtype))
    out = _spline_core(times.astype(dtype), p.astype(dtype), flat, as_float(tension, "tension").astype(dtype),
                       kind=kind, mode=_speed_mode(constant_speed))
    return unpad(out)


def segment_lengths(times, points, *, kind: str = "catmull_rom", tension=0.0) -> jax.Array:
    """Arc length of each segment of the translation spline, ``(K-1,)`` (composite Gauss–Legendre, 16 × 8 points)."""
    _check_kind(kind)
    times = _times(times)
    p = _points(times, points)
    dtype = jnp.result_type(times, p)
    times, p = times.astype(dtype), p.astype(dtype)
    tangents = _tangents(times, p, kind, as_float(tension, "tension").astype(dtype))
    return _length_tables(times, p, tangents)[:, -1]


# ---------------------------------------------------------------------------------------------
# the keyframe interpolator


def _blend_scale(s0, s1, u, scale):
    if scale == "log":
        sign = jnp.where(s0 < 0, -1.0, 1.0).astype(s0.dtype)
        a0, a1 = jnp.abs(s0), jnp.abs(s1)
        return sign * jnp.exp(jnp.log(a0) + u * (jnp.log(a1) - jnp.log(a0)))
    return s0 + u * (s1 - s0)


def _quaternion_chain(q):
    """Unit quaternions with signs chosen so that consecutive keys have ``q_i · q_(i+1) >= 0``."""
    q = q / jnp.linalg.norm(q, axis=-1, keepdims=True)
    flip = jnp.where(jnp.sum(q[1:] * q[:-1], axis=-1) < 0, -1.0, 1.0).astype(q.dtype)
    sign = jnp.concatenate([jnp.ones_like(flip[:1]), jnp.cumprod(flip)])
    return q * sign[:, None]


def squad_controls(times, quaternions) -> tuple[jax.Array, jax.Array]:
    """Shoemake's squad control points for keys at any (strictly increasing) times, C¹ in time.

    Parameters
    ----------
    times : (K,) key times. quaternions : (K, 4) key orientations, scalar first.

    Returns
    -------
    q : (K, 4) the keys, normalised, with signs chained so that ``q_i · q_(i+1) >= 0``.
    s : (K, 4) the inner control points ``s_i = q_i exp(a_i)``.

    Notes
    -----
    Squad on segment ``i`` is ``slerp(slerp(q_i, q_(i+1), u), slerp(s_i, s_(i+1), u), 2u(1-u))``, the two
    outer slerps taken along ``a exp(w log(a* b))`` without the shortest-arc flip (a flip inside a
    segment would be a jump). At
    ``u = 0`` its body-frame derivative is ``q⁻¹ dq/du = L_i + 2 a_i`` and at ``u = 1`` it is
    ``L_i - 2 a_(i+1)``, with ``L_i = log(q_i* q_(i+1))`` (a pure quaternion). Asking the two sides
    of key ``i`` for the same ``dq/dt`` (divide by the durations ``h_(i-1)``, ``h_i``) gives

    ``a_i = (h_i L_(i-1) - h_(i-1) L_i) / (2 (h_(i-1) + h_i))``,

    and the common velocity ``q⁻¹ dq/dt = (L_(i-1) + L_i)/(t_(i+1) - t_(i-1))`` (the rotational
    Catmull–Rom tangent). For equal durations this is Shoemake's
    ``a_i = -(log(q_i* q_(i+1)) + log(q_i* q_(i-1)))/4``. The end keys get ``a = 0`` (``s = q``).
    """
    times = _times(times)
    q = as_float(quaternions, "quaternions")
    if q.ndim != 2 or q.shape != (times.shape[0], 4):
        raise ValueError(f"quaternions must have shape (K, 4) with K = {times.shape[0]}, got {tuple(q.shape)}")
    _check_finite(q, "quaternions")
    return _squad_controls(times, q.astype(jnp.result_type(times, q)))


def _squad_controls(times, q):
    q = _quaternion_chain(q)
    L = quat.log(quat.multiply(quat.conjugate(q[:-1]), q[1:]))[:, 1:]  # (K-1, 3)
    h = jnp.diff(times)[:, None]
    inner = safe_div(h[1:] * L[:-1] - h[:-1] * L[1:], 2 * (h[:-1] + h[1:]))  # (0 only for two empty segments)
    a = jnp.concatenate([jnp.zeros_like(L[:1]), inner, jnp.zeros_like(L[:1])])
    s = quat.multiply(q, quat.exp(jnp.concatenate([jnp.zeros_like(a[:, :1]), a], axis=-1)))
    return q, s


def _slerp_along(a, b, w):
    """``a exp(w log(a* b))``: slerp *without* the shortest-arc sign flip (unit ``a``, ``b``).

    Squad's inner slerps must not flip: their end points are not keys, their dot product can change
    sign inside a segment, and a flip there would make the rotation jump.
    """
    return quat.multiply(a, quat.exp(w[..., None] * quat.log(quat.multiply(quat.conjugate(a), b))))


def _squad(q0, q1, s0, s1, u):
    return _slerp_along(quat.slerp(q0, q1, u), _slerp_along(s0, s1, u), 2 * u * (1 - u))


def _normalised_perspective(M):
    """Projective keys ``M = P* A`` (GG III.2's second decomposition), each divided by its ``d*`` first.

    ``λ M`` is the same projective map as ``M`` for any ``λ != 0``; its factors are ``Ω`` (unchanged),
    ``λ d*`` and an affine part whose linear part and translation are ``λ`` times those of ``M``'s.
    Dividing each key by its ``d*`` removes ``λ``: the affine factors ``A / d*`` (linear part and
    translation divided) and the ``Ω`` returned are the same for ``M`` and ``λ M``, negative ``λ``
    included, and ``d* = 1`` throughout. ``d* != 0`` for every nonsingular key (``det M = det L · d*``),
    so the division is always defined, unlike unmatrix's division by ``M33``, which may be 0.
    """
    pf = affine_then_projective(M)  # M = P* A, P* = [[I, 0], [Ωᵀ, d*]]
    top = pf.affine[..., :3, :] / pf.d_star[..., None, None]
    A = jnp.concatenate([top, pf.affine[..., 3:, :]], axis=-2)
    return A, pf.omega


def _pass_times(times, tables):
    """When the keys are passed at one speed along the whole track: ``t_0 + (cumulative length / total) T``.

    A track of zero length keeps the key times (as :func:`_track_locate` does)."""
    seg = tables[:, -1]
    cum = jnp.concatenate([jnp.zeros_like(seg[:1]), jnp.cumsum(seg)])
    total = cum[-1]
    passes = times[0] + safe_div(cum, total) * (times[-1] - times[0])
    passes = passes.at[-1].set(times[-1])
    return jnp.where(total > 0, passes, times)


@functools.partial(jax.jit, static_argnames=("translation", "mode", "rotation", "relative", "perspective"))
def _prepare(times, M, tension, translation, mode, rotation, relative, perspective):
    """Everything that depends on the keys only: per-segment start and end components, ``(K-1, ...)``."""
    if perspective:
        M, proj = _normalised_perspective(M)
    else:
        proj = None
    keys = decompose_affine(M)
    pos = keys.translation
    tangents = _tangents(times, pos, translation, tension)
    tables = _length_tables(times, pos, tangents) if mode is not None else None
    squad_s = None
    # squad's durations: the key times, or with one speed along the track the times the keys are passed
    squad_times = _pass_times(times, tables) if mode == "track" else times
    if relative:
        L = M[..., :3, :3]
        f = decompose_linear(jnp.linalg.solve(L[:-1], L[1:]))  # D_i = L_i⁻¹ L_(i+1)
        s0, s1 = jnp.ones_like(f.scale), f.scale
        h0, h1 = jnp.zeros_like(f.shear), f.shear
        if rotation == "slerp":
            r1 = quat.from_matrix(f.rotation)
            r0 = quat.identity(r1.shape[:-1], r1.dtype)
        else:
            r1 = euler_from_matrix(f.rotation)
            r0 = jnp.zeros_like(r1)
        base = L[:-1]
    else:
        s0, s1 = keys.scale[:-1], keys.scale[1:]
        h0, h1 = keys.shear[:-1], keys.shear[1:]
        if rotation == "squad":
            r, sq = _squad_controls(squad_times, keys.quaternion)
            squad_s = (sq[:-1], sq[1:])
        else:
            r = keys.quaternion if rotation == "slerp" else euler_from_matrix(keys.rotation)
        r0, r1 = r[:-1], r[1:]
        base = None
    p0, p1 = (None, None) if proj is None else (proj[:-1], proj[1:])
    return dict(pos=pos, tangents=tangents, tables=tables, s0=s0, s1=s1, h0=h0, h1=h1, r0=r0, r1=r1, base=base,
                squad=squad_s, p0=p0, p1=p1)


@functools.partial(jax.jit, static_argnames=("scale", "rotation", "mode"))
def _evaluate(times, prep, t, scale, rotation, mode):
    pos, i, u = _spline_eval(times, prep["pos"], prep["tangents"], prep["tables"], t, mode)
    ub = u[..., None]
    s = _blend_scale(prep["s0"][i], prep["s1"][i], ub, scale)
    shear = prep["h0"][i] + ub * (prep["h1"][i] - prep["h0"][i])
    if rotation == "slerp":
        R = quat.to_matrix(quat.slerp(prep["r0"][i], prep["r1"][i], u))
    elif rotation == "squad":
        R = quat.to_matrix(_squad(prep["r0"][i], prep["r1"][i], prep["squad"][0][i], prep["squad"][1][i], u))
    else:
        R = matrix_from_euler(prep["r0"][i] + ub * (prep["r1"][i] - prep["r0"][i]))
    lin = compose_linear(s, shear, R)
    if prep["base"] is not None:
        lin = prep["base"][i] @ lin
    top = jnp.concatenate([lin, pos[..., :, None]], axis=-1)
    if prep["p0"] is None:
        bottom = jnp.broadcast_to(jnp.array([0.0, 0.0, 0.0, 1.0], top.dtype), top.shape[:-2] + (1, 4))
    else:  # P*(u) A(u) with d* = 1: the last row is (Ωᵀ L, Ω · t + 1), with Ω blended linearly
        w = prep["p0"][i] + ub * (prep["p1"][i] - prep["p0"][i])
        bottom = (jnp.einsum("...i,...ij->...j", w, top) + jnp.array([0.0, 0.0, 0.0, 1.0], top.dtype))[..., None, :]
    return jnp.concatenate([top, bottom], axis=-2)


def interpolate(
    times,
    matrices,
    t,
    *,
    translation: str = "catmull_rom",
    tension=0.0,
    constant_speed: bool | str = False,
    scale: str = "log",
    rotation: str = "slerp",
    relative: bool = False,
    perspective: bool = False,
) -> jax.Array:
    """Keyframe interpolation of affine (or projective) transformations by their decomposed parts (GG III.5).

    Parameters
    ----------
    times : array_like, shape ``(K,)``
        Strictly increasing key times, ``K >= 2``.
    matrices : array_like, shape ``(K, 4, 4)`` or ``(K, 3, 4)``
        Nonsingular key matrices (column vectors). Affine (last row ``(0, 0, 0, 1)``) unless
        ``perspective=True``.
    t : array_like, shape ``(...)``
        Evaluation times; clamped to ``[times[0], times[-1]]``.
    translation : {"catmull_rom", "natural", "linear"}
        How the key positions are joined (the gem: a spline). See :func:`spline_tangents`.
    tension : float
        Cardinal-spline tension (``"catmull_rom"`` only).
    constant_speed : {False, True, "segment", "track"}
        ``True``/``"segment"``: reparameterise each translation segment by arc length (the gem's
        "subdividing motion"); keys are still reached at their times. ``"track"``: one speed along the
        whole translation path; every key (its whole matrix) is then reached when the path passes its
        position, at the time that splits the duration in proportion to arc length, and the other
        parts of a segment follow the fraction of its length covered. With ``rotation="squad"`` the
        control points are then computed from those pass times, so the angular velocity stays
        continuous where the keys are passed. See :func:`spline`.
    scale : {"log", "linear"}
        Per segment, ``|s|`` geometric (the gem) or linear.
    rotation : {"slerp", "squad", "euler"}
        ``"slerp"``: per segment, slerp of the key quaternions (shortest arc, constant angular speed;
        the angular velocity jumps at keys). ``"squad"``: Shoemake's spherical quadrangle across all
        keys, with the control points of :func:`squad_controls` (C¹ in time: the angular velocity is
        continuous at the keys, for any key times, and at the pass times with ``constant_speed="track"``). ``"euler"``: linear interpolation of Thomas's
        Euler angles (what an unmatrix-based system does; shown in the chapter to fail).
    relative : bool
        The gem's recipe: interpolate each segment as the motion ``D = L_i⁻¹ L_(i+1)`` of the linear
        parts relative to the first key, from the identity to ``D``, and apply it after ``L_i``.
        Translation is interpolated in world coordinates either way: with ``"linear"`` this is
        exactly the gem's recipe, since ``M_i D(u)`` moves the origin on the straight line. Not
        with ``"squad"``, which spans several segments (``ValueError``).
    perspective : bool
        Accept projective keys ``[[L, t], [nᵀ, d]]``: each is split by GG III.2's second decomposition
        (:func:`gems.transform.projective_decomposition.affine_then_projective`) as
        ``M = P* A``, ``P* = [[I, 0], [Ωᵀ, d*]]``, and divided by its ``d*`` (``d* != 0`` for a
        nonsingular key), so that ``d* = 1``: a key and any nonzero multiple of it, negative ones
        included, are the same projective map and give the same path. The affine factor ``A / d*``
        is interpolated as above and the perspective vector ``Ω`` linearly (the gem, p. 123), then
        ``P*(u) A(u)``. The result is normalised the same way: at a key time it is ``M_k / d*_k``.

    Returns
    -------
    jax.Array, shape ``t.shape + (4, 4)``
        The interpolated matrices. At ``t = times[k]`` they equal the keys (to rounding), except
        with ``constant_speed="track"``, which passes the keys at other times, and with
        ``perspective=True``, which returns the keys divided by their ``d*``.

    Notes
    -----
    Each key is decomposed as ``M = T R N S`` (:func:`gems.transform.affine_decomposition.decompose_affine`:
    scale, local shear ``(xy, xz, yz)``, rotation as a matrix and a unit quaternion, translation).
    On the segment ``t_i <= t <= t_(i+1)``, with ``u = (t - t_i)/(t_(i+1) - t_i)``, the scale is
    ``s_i^(1-u) s_(i+1)^u``, the shear linear, the rotation ``slerp(q_i, q_(i+1), u)``, the translation
    a spline in ``t``, and the matrix is recomposed. Because the scales stay positive and the
    rotation proper, ``det M(t) = s1 s2 s3 > 0`` throughout, which entrywise matrix interpolation
    does not guarantee (see the chapter). With ``perspective=True``, ``det M(t) = s1 s2 s3 d*(t)``.

    Keys whose determinants (or, with ``perspective``, whose ``d*``) have opposite signs cannot be
    joined by nonsingular matrices: called eagerly that raises ``ValueError``; under ``jit`` (with
    ``scale="log"``) the sign of the segment's first key is used throughout. With ``perspective``
    the sign compared is that of ``det M`` (``4 × 4``), which does not change when a key is
    multiplied by a negative number. A singular key and a
    non-finite key raise ``ValueError`` eagerly; under ``jit`` they give NaN. A NaN evaluation time
    gives NaN. Key times that are not strictly increasing (unsorted or repeated) raise ``ValueError``
    eagerly; under ``jit`` nothing is checked and they give silent garbage: wrong segments, or
    inf/NaN from the zero durations of repeated times.

    Differentiable in the keys and in ``t``. At a key time the derivative in ``t`` is that of the
    segment starting there (the last key: ending there): the velocity of a Catmull–Rom or natural
    translation and the angular velocity of squad are continuous there, while slerp's angular
    velocity, linear scale and shear rates, and the speed of ``constant_speed="segment"`` jump, and
    the right-sided value is returned. The times ``t`` are flattened and padded to 32 or the next
    power of two before the compiled evaluator runs, so that batches of different sizes share one
    compiled program (compiling dominates the cost of short batches). Jit with the options static, e.g. ``jax.jit(interpolate,
    static_argnames=("translation", "constant_speed", "scale", "rotation", "relative", "perspective"))``.
    """
    _check_kind(translation)
    if rotation not in ROTATIONS:
        raise ValueError(f"rotation must be one of {ROTATIONS}, got {rotation!r}")
    if scale not in SCALES:
        raise ValueError(f"scale must be one of {SCALES}, got {scale!r}")
    if rotation == "squad" and relative:
        raise ValueError("rotation='squad' spans several segments: it cannot be combined with relative=True")
    mode = _speed_mode(constant_speed)
    times = _times(times)
    M = as_float(matrices, "matrices")
    if M.ndim != 3 or M.shape[0] != times.shape[0] or M.shape[-1] != 4 or M.shape[-2] not in (3, 4):
        raise ValueError(f"matrices must have shape (K, 4, 4) or (K, 3, 4) with K = {times.shape[0]}, got {tuple(M.shape)}")
    if M.shape[-2] == 3:
        M = jnp.concatenate([M, jnp.broadcast_to(jnp.array([0.0, 0.0, 0.0, 1.0], M.dtype), (M.shape[0], 1, 4))], axis=-2)
    t = as_float(t, "t")
    dtype = jnp.result_type(times, M, t)
    times, M, t = times.astype(dtype), M.astype(dtype), t.astype(dtype)
    _check_finite(M, "matrices (the keys)")
    if is_concrete(M):
        if perspective:
            pf = affine_then_projective(M)  # raises where L is singular
            if np.any(np.asarray(pf.d_star) == 0):
                raise ValueError("a key is singular (d* = d - t . L^-T n = 0): it has no inverse to interpolate")
            affine = _normalised_perspective(M)[0]  # det of its 3x3 part has the sign of det M (4x4)
        else:
            affine = M
            if not np.allclose(np.asarray(M[:, 3]), [0.0, 0.0, 0.0, 1.0], rtol=0, atol=0):
                raise ValueError("matrices must be affine (last row (0, 0, 0, 1)); pass perspective=True for projective keys")
        decompose_affine(affine)  # raises on a singular key
        det = np.linalg.det(np.asarray(affine[:, :3, :3], np.float64))
        if np.any(np.sign(det[1:]) != np.sign(det[:-1])):
            raise ValueError("consecutive keys have determinants of opposite sign: no nonsingular motion joins them")
    prep = _prepare(times, M, as_float(tension, "tension").astype(dtype), translation=translation,
                    mode=mode, rotation=rotation, relative=bool(relative), perspective=bool(perspective))
    flat, unpad = _bucketed(t, times[0])
    return unpad(_evaluate(times, prep, flat, scale=scale, rotation=rotation, mode=mode))
