"""Uniformly distributed random rotations: Arvo's matrix map (GG III.4) and Shoemake's subgroup map (GG III.6).

Both gems turn three numbers ``x = (x₁, x₂, x₃)`` from the unit cube into a rotation, and both maps
are *measure preserving*: the image of a box of volume ``V`` has Haar probability ``V``. So a
uniform point of the cube gives a uniform (Haar) rotation, a jittered or stratified set of cube
points gives a stratified set of rotations, and a sub-box gives a uniformly distributed piece of
SO(3). The deterministic maps are

* :func:`arvo_matrix` — ``x ↦ M = −H R`` (GG III.4, Eq. (3)): a turn about z followed by the
  Householder reflection that sends the north pole to a uniform point of the sphere, times −1;
* :func:`subgroup_quaternion` — ``x ↦ q`` (GG III.6, p. 129): Shoemake's subgroup algorithm,
  a uniform element of the subgroup of z-rotations times a uniform coset representative;

with their inverses :func:`arvo_inverse` and :func:`subgroup_inverse`. The samplers
:func:`arvo_random`, :func:`subgroup_random` and :func:`gaussian_quaternion` (four normals,
normalised: GG III.6, p. 128) draw from Haar measure; :func:`wobble` draws uniformly distributed
perturbations of the identity (GG III.4, p. 120, corrected); :func:`jittered_cube` makes stratified
inputs. The ``wrong_*`` samplers are **deliberately non-uniform**: the plausible methods the gems
warn about, kept as negative controls for the statistical tests in :mod:`gems.stats`.

Angles enter as *turns* (``x ∈ [0, 1)`` means the angle ``2πx``), so sines and cosines are
evaluated by :func:`_sincos_2pi`, a ``sincospi``-style routine: the range reduction of a number of
turns is exact, and sine and cosine come out of one pass. Quaternions are scalar-first
``(w, x, y, z)``; matrices act on column vectors.

References: Arvo (1992) GG III.4, pp. 117–120; Shoemake (1992) GG III.6, pp. 124–132; Arvo (1991)
Graphics Gems II, pp. 355–356 (the non-uniform method); Diaconis & Shahshahani (1987), the
subgroup algorithm; Salmon, Moraes, Dror & Shaw (2011), "Parallel random numbers: as easy as 1, 2,
3" (the Threefry hash).
"""

from __future__ import annotations

import math
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_trailing_shape, check_values, is_concrete
from gems.transform import quaternion as quat

__all__ = [
    "arvo_matrix",
    "arvo_inverse",
    "arvo_random",
    "subgroup_quaternion",
    "subgroup_inverse",
    "subgroup_random",
    "gaussian_quaternion",
    "uniform_cube",
    "jittered_cube",
    "wobble",
    "wrong_axis_angle",
    "wrong_normalized_cube",
    "wrong_euler_angles",
    "wrong_subgroup_no_sqrt",
    "WRONG_SAMPLERS",
]

_TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------------------------
# helpers


def _shape(shape) -> tuple[int, ...]:
    if isinstance(shape, (int, np.integer)):
        shape = (int(shape),)
    shape = tuple(int(s) for s in shape)
    if any(s < 0 for s in shape):
        raise ValueError(f"shape must have non-negative entries, got {shape}")
    return shape


def _dtype(dtype):
    dt = jnp.dtype(dtype) if dtype is not None else jnp.dtype(jnp.result_type(float))
    if not jnp.issubdtype(dt, jnp.floating):
        raise ValueError(f"dtype must be a floating type, got {dt}")
    # Without x64, asking for float64 silently gives float32 in JAX; say what we really return.
    return jnp.dtype(jnp.zeros((), dt).dtype)


def _cube_point(x, name: str = "x") -> jax.Array:
    x = as_float(x, name)
    check_trailing_shape(x, (3,), name)
    if is_concrete(x) and x.size:
        a = np.asarray(x)
        if np.isnan(a).any():
            raise ValueError(f"{name} must lie in the unit cube [0, 1]^3, got NaN in {int(np.isnan(a).any(axis=-1).sum())} point(s)")
        lo, hi = np.min(a), np.max(a)
        check_values(lambda v: (v >= 0) & (v <= 1), a, f"{name} must lie in the unit cube [0, 1]^3, got values in [{lo}, {hi}]")
    return x


_ROTATION_TOL = 1e-3
"""How far ``arvo_inverse`` lets ``MᵀM`` stray from ``I`` (max abs entry) before it refuses ``M``.

Rounding in float32, even after products of many rotations, stays orders of magnitude below it; a scaled,
sheared or reflected matrix is far above it."""


def _check_rotation(m, name: str = "M") -> None:
    """Eagerly refuse what is not a rotation matrix: NaN/inf, ``MᵀM ≠ I`` or ``det M < 0``."""
    if not (is_concrete(m) and m.size):
        return
    a = np.asarray(m, dtype=np.float64).reshape(-1, 3, 3)
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite rotation matrices, got NaN or inf in {int((~np.isfinite(a)).any(axis=(1, 2)).sum())} matrix(es)")
    err = np.abs(np.swapaxes(a, 1, 2) @ a - np.eye(3)).max(axis=(1, 2))
    if err.max() > _ROTATION_TOL:
        raise ValueError(
            f"{name} must be a rotation matrix (M^T M = I, det M = +1): max |M^T M - I| is {err.max():.3g} "
            f"(tolerance {_ROTATION_TOL:g}) for {int((err > _ROTATION_TOL).sum())} of {len(a)} matrix(es)"
        )
    det = np.linalg.det(a)
    if (det < 0).any():
        raise ValueError(f"{name} must be a rotation, not a reflection: determinant {det.min():.3g} < 0 in {int((det < 0).sum())} matrix(es)")


_SIN_COEF = {  # Taylor coefficients of sin(r)/r and cos(r) in powers of r², enough for |r| <= π/4
    4: [1.0, -1 / 6, 1 / 120, -1 / 5040, 1 / 362880],
    8: [1.0 / math.factorial(2 * k + 1) * (-1) ** k for k in range(9)],
}
_COS_COEF = {
    4: [1.0, -1 / 2, 1 / 24, -1 / 720, 1 / 40320, -1 / 3628800],
    8: [1.0 / math.factorial(2 * k) * (-1) ** k for k in range(10)],
}


def _horner(coef, t):
    acc = jnp.asarray(coef[-1], t.dtype)
    for c in reversed(coef[:-1]):
        acc = acc * t + c
    return acc


def _sincos_2pi(u):
    """``(cos 2πu, sin 2πu)`` for an angle ``u`` in turns, correct to about one rounding in its dtype.

    The turn count is split exactly into a quarter-turn index ``k = round(4u)`` and a remainder
    ``r = (π/2)(4u − k) ∈ [−π/4, π/4]``; a short Taylor polynomial gives ``sin r`` and ``cos r``
    (error below 2e-9 for float32, 1e-19 for float64), and ``k mod 4`` rotates them into place.
    Unlike ``jnp.sin(2 * jnp.pi * u)`` no rounding of ``2πu`` occurs, so the result stays accurate
    for large ``u``, and the one pass gives both functions. Differentiable (the quarter index is
    piecewise constant).
    """
    u = jnp.asarray(u)
    n = 4 if u.dtype.itemsize <= 4 else 8
    t = 4.0 * u
    k = jnp.round(t)
    r = (t - k) * (0.5 * math.pi)
    r2 = r * r
    s = r * _horner(_SIN_COEF[n], r2)
    c = _horner(_COS_COEF[n], r2)
    qd = k - 4.0 * jnp.floor(0.25 * k)  # k mod 4, exact in floating point
    odd = (qd == 1.0) | (qd == 3.0)
    cos_neg = (qd == 1.0) | (qd == 2.0)
    sin_neg = qd >= 2.0
    cc = jnp.where(odd, s, c)
    ss = jnp.where(odd, c, s)
    return jnp.where(cos_neg, -cc, cc), jnp.where(sin_neg, -ss, ss)


# --------------------------------------------------------------------------------------------
# GG III.4: Arvo's map x -> M = -H R


def _arvo(x1, x2, x3):
    c1, s1 = _sincos_2pi(x1)  # θ = 2π x₁, the turn about the pole
    c2, s2 = _sincos_2pi(x2)  # φ = 2π x₂, the direction of the pole's deflection
    sz = jnp.sqrt(x3)
    cz = jnp.sqrt(1.0 - x3)
    vx, vy, vz = c2 * sz, s2 * sz, cz  # Eq. (4): the unit normal of the reflecting plane
    # A = −H = 2 v vᵀ − I, then M = A R with R = [[c, s, 0], [−s, c, 0], [0, 0, 1]] (Eq. (1)).
    a00, a11, a22 = 2.0 * vx * vx - 1.0, 2.0 * vy * vy - 1.0, 1.0 - 2.0 * x3
    a01, a02, a12 = 2.0 * vx * vy, 2.0 * vx * vz, 2.0 * vy * vz
    rows = [
        [a00 * c1 - a01 * s1, a00 * s1 + a01 * c1, a02],
        [a01 * c1 - a11 * s1, a01 * s1 + a11 * c1, a12],
        [a02 * c1 - a12 * s1, a02 * s1 + a12 * c1, a22],
    ]
    return jnp.stack([jnp.stack(r, axis=-1) for r in rows], axis=-2)


_arvo_kernel = jax.jit(lambda x: _arvo(x[..., 0], x[..., 1], x[..., 2]))


def arvo_matrix(x) -> jax.Array:
    """Arvo's rotation ``M = −H R`` of a point of the unit cube, ``(..., 3) -> (..., 3, 3)``.

    Parameters
    ----------
    x : array_like, shape (..., 3)
        ``(x₁, x₂, x₃)`` in ``[0, 1]³``. ``x₁`` is the turn about the z axis (in turns, angle
        ``2πx₁``), ``x₂`` the azimuth of the pole's image (angle ``2πx₂``), and ``1 − 2x₃`` the
        z coordinate of the pole's image.

    Returns
    -------
    M : jax.Array, shape (..., 3, 3)
        A rotation matrix (``MᵀM = I``, ``det M = +1``) for column vectors, ``v_new = M @ v``.

    Notes
    -----
    GG III.4, p. 117–118, Eqs. (1)–(4): with ``θ = 2πx₁``, ``φ = 2πx₂``,

    .. math::  R = \\begin{bmatrix} \\cos θ & \\sin θ & 0 \\\\ -\\sin θ & \\cos θ & 0 \\\\ 0 & 0 & 1 \\end{bmatrix},\\quad
               v = (\\cos φ\\sqrt{x_3}, \\sin φ \\sqrt{x_3}, \\sqrt{1 - x_3}),\\quad
               M = -(I - 2 v v^T) R .

    ``R`` is used exactly as printed; acting on column vectors it turns by ``−θ`` about z, which
    does not matter for uniformity (``x₁ ↦ 1 − x₁`` preserves the uniform distribution). The pole
    goes to ``M e_z = 2 v_z v − e_z`` with z coordinate ``1 − 2x₃`` (the book's Eq. (5) is the image
    ``H e_z``, the antipode). The map preserves measure: ``√det(JᵀJ) = 16√2 π²`` for its 9 × 3
    Jacobian with respect to the Frobenius metric, the volume of SO(3) in that metric, so a
    uniform ``x`` gives a Haar-distributed ``M``.

    The book's C code (``rand_rotation.c``) swaps sine and cosine in ``v``, which is the same map
    with ``x₂ ↦ ¼ − x₂``.

    Differentiable in the open cube; at ``x₃ = 0`` or ``1`` the derivative of ``√x₃`` is infinite.
    Values outside ``[0, 1]`` and NaN raise ``ValueError`` when called eagerly. Under ``jit`` they
    are not checked: ``x₁`` and ``x₂`` wrap around (the map is periodic in them), ``x₃`` outside
    ``[0, 1]`` or NaN gives a NaN matrix, and a NaN ``x₁`` or ``x₂`` gives NaN in the entries that
    depend on it (a NaN ``x₁`` leaves the third column, ``M e_z``, finite).

    Examples
    --------
    >>> M = arvo_matrix(jnp.array([0.5, 0.3, 0.0]))   # θ = π and no deflection: the identity
    """
    return _arvo_kernel(_cube_point(x))


def arvo_inverse(m) -> jax.Array:
    """The cube point ``x`` with ``arvo_matrix(x) == M``, ``(..., 3, 3) -> (..., 3)``.

    ``x₃ = (1 − M₃₃)/2``, ``x₂ = atan2(M₂₃, M₁₃)/2π`` and, with ``R = (2vvᵀ − I) M``,
    ``x₁ = atan2(R₁₂, R₁₁)/2π`` (1-based indices), the angles taken modulo 1 into ``[0, 1)``.
    Every rotation has exactly one preimage in ``[0, 1)² × (0, 1)``; at ``x₃ = 0`` (``M₃₃ = 1``)
    any ``x₂`` works and 0 is returned.

    Raises ``ValueError`` when called eagerly on something that is not a rotation: NaN or inf,
    ``max |MᵀM − I| > 1e-3`` (a scaled or sheared matrix) or ``det M < 0`` (a reflection). Under
    ``jit`` nothing is checked: the formulas above are applied as if ``M`` were a rotation, which
    for a non-rotation gives a meaningless point of the cube (``2I`` gives ``(½, 0, 0)``), and NaN
    gives NaN.
    """
    m = as_float(m, "M")
    check_trailing_shape(m, (3, 3), "M")
    _check_rotation(m)
    return _arvo_inverse(m)


@jax.jit
def _arvo_inverse(m):
    x3 = jnp.clip(0.5 * (1.0 - m[..., 2, 2]), 0.0, 1.0)
    phi = jnp.arctan2(m[..., 1, 2], m[..., 0, 2])
    x2 = jnp.mod(phi / _TWO_PI, 1.0)
    c2, s2 = jnp.cos(phi), jnp.sin(phi)
    sz, cz = jnp.sqrt(x3), jnp.sqrt(1.0 - x3)
    v = jnp.stack([c2 * sz, s2 * sz, cz], axis=-1)
    a = 2.0 * v[..., :, None] * v[..., None, :] - jnp.eye(3, dtype=m.dtype)
    r = a @ m  # = R of Eq. (1)
    x1 = jnp.mod(jnp.arctan2(r[..., 0, 1], r[..., 0, 0]) / _TWO_PI, 1.0)
    # mod can round a tiny negative number up to exactly 1.0; fold it back to 0.
    x1, x2 = jnp.where(x1 >= 1.0, 0.0, x1), jnp.where(x2 >= 1.0, 0.0, x2)
    return jnp.stack([x1, x2, x3], axis=-1)


# --------------------------------------------------------------------------------------------
# GG III.6: Shoemake's subgroup map x -> q


def _subgroup(x0, x1, x2, root=True):
    c1, s1 = _sincos_2pi(x1)
    c2, s2 = _sincos_2pi(x2)
    if root:
        r1, r2 = jnp.sqrt(1.0 - x0), jnp.sqrt(x0)
    else:  # the bug kept as a negative control
        r1, r2 = 1.0 - x0, x0
    return jnp.stack([c2 * r2, s1 * r1, c1 * r1, s2 * r2], axis=-1)


_subgroup_kernel = jax.jit(lambda x: _subgroup(x[..., 0], x[..., 1], x[..., 2]))


def subgroup_quaternion(x) -> jax.Array:
    """Shoemake's subgroup algorithm: the unit quaternion of a point of the unit cube, ``(..., 3) -> (..., 4)``.

    Parameters
    ----------
    x : array_like, shape (..., 3)
        ``(X₀, X₁, X₂)`` in ``[0, 1]³``.

    Returns
    -------
    q : jax.Array, shape (..., 4)
        ``(w, x, y, z) = (c₂ r₂, s₁ r₁, c₁ r₁, s₂ r₂)``, a unit quaternion.

    Notes
    -----
    GG III.6, p. 129: ``θᵢ = 2πXᵢ``, ``sᵢ, cᵢ = sin θᵢ, cos θᵢ``, ``r₁ = √(1 − X₀)``,
    ``r₂ = √X₀``; the book prints the result scalar-last as ``[s₁r₁, c₁r₁, s₂r₂, c₂r₂]``. The
    pairs ``(w, z)`` and ``(x, y)`` are two uniform plane rotations with radii ``r₂`` and ``r₁``;
    ``r₂² = X₀`` uniform is what makes the point uniform on S³ (the map's Jacobian has the constant
    volume factor ``2π²``, the area of S³). ``q`` and ``−q`` are the same rotation, so every
    rotation is hit twice. Differentiable in the open cube. Values outside ``[0, 1]`` and NaN raise
    ``ValueError`` eagerly; under ``jit`` the angles wrap, ``X₀`` outside ``[0, 1]`` gives NaN, and
    a NaN coordinate gives NaN in the components that depend on it.

    Examples
    --------
    >>> subgroup_quaternion(jnp.array([1.0, 0.0, 0.0]))   # r₂ = 1, θ₂ = 0: the identity (1, 0, 0, 0)
    """
    return _subgroup_kernel(_cube_point(x))


def subgroup_inverse(q) -> jax.Array:
    """The cube point ``X`` with ``subgroup_quaternion(X) == q``, ``(..., 4) -> (..., 3)``.

    ``X₀ = (w² + z²)/|q|²``, ``X₁ = atan2(x, y)/2π`` and ``X₂ = atan2(z, w)/2π``, the angles modulo 1
    in ``[0, 1)``. The map is one-to-one from ``[0, 1)² × (0, 1)`` onto S³ minus two circles; where
    a radius vanishes its angle is arbitrary and 0 is returned. ``−q`` (the same rotation) has the
    preimage ``X + (0, ½, ½)`` mod 1. ``q`` need not have unit length (it is normalised), but it
    must be finite and nonzero: eagerly, anything else raises ``ValueError``; under ``jit`` the
    zero quaternion or NaN gives NaN.
    """
    q = as_float(q, "q")
    check_trailing_shape(q, (4,), "q")
    if is_concrete(q) and q.size:
        a = np.asarray(q, dtype=np.float64).reshape(-1, 4)
        if not np.isfinite(a).all():
            raise ValueError("q must be finite quaternions, got NaN or inf")
        if (np.abs(a).max(axis=1) == 0).any():
            raise ValueError("q must be nonzero quaternions, got the zero quaternion (it is no rotation)")
    return _subgroup_inverse(q)


@jax.jit
def _subgroup_inverse(q):
    q = quat.normalize(q)
    w, x, y, z = jnp.moveaxis(q, -1, 0)
    x0 = jnp.clip(w * w + z * z, 0.0, 1.0)
    x1 = jnp.mod(jnp.arctan2(x, y) / _TWO_PI, 1.0)
    x2 = jnp.mod(jnp.arctan2(z, w) / _TWO_PI, 1.0)
    x1, x2 = jnp.where(x1 >= 1.0, 0.0, x1), jnp.where(x2 >= 1.0, 0.0, x2)
    return jnp.stack([x0, x1, x2], axis=-1)


# --------------------------------------------------------------------------------------------
# inputs from the cube


def uniform_cube(key, shape=(), dtype=None) -> jax.Array:
    """Uniform points of ``[0, 1)³``, shape ``shape + (3,)``; the input of every sampler here.

    For float32 one 64-bit random word per point is cut into 21 + 21 + 22 bits (the third
    coordinate, which goes through a square root in both gems, gets 22); every coordinate is a
    multiple of ``2⁻²¹`` (``2⁻²²``). With a threefry key (JAX's default) the word is one
    evaluation of the Threefry-2x32 hash of the point's index (the generator JAX itself uses;
    ``jax.random.bits`` would spend two evaluations on the two words); for other key types it is
    two words of ``jax.random.bits``. For float64 each coordinate is ``jax.random.uniform``
    (52 bits). The same key always gives the same points.

    Parameters
    ----------
    key : jax.random key
    shape : int or tuple of int
        Batch shape.
    dtype : floating dtype, optional
        Default: JAX's default float (float32 unless x64 is enabled).
    """
    return _uniform_cube(key, _shape(shape), _dtype(dtype))


_ROTATIONS = ((13, 15, 26, 6), (17, 29, 16, 24))


def _threefry2x32(k0, k1, x0, x1):
    """The Threefry-2x32 hash with 20 rounds (Salmon et al. 2011); uint32 arrays in and out.

    The same function as ``jax.extend.random.threefry_2x32``, the hash behind JAX's default PRNG,
    written out round by round (no loop), so that XLA compiles it into one vectorised loop over
    the counters that keeps the whole state in registers.
    """
    ks = (k0, k1, k0 ^ k1 ^ np.uint32(0x1BD11BDA))
    x0, x1 = x0 + ks[0], x1 + ks[1]
    for i in range(5):  # five blocks of four rounds, a key injection after each
        for r in _ROTATIONS[i % 2]:
            x0 = x0 + x1
            x1 = (x1 << np.uint32(r)) | (x1 >> np.uint32(32 - r))
            x1 = x1 ^ x0
        x0 = x0 + ks[(i + 1) % 3]
        x1 = x1 + ks[(i + 2) % 3] + np.uint32(i + 1)
    return x0, x1


def _counter_words(k0, k1, n: int, chunks: int = 2):
    """``_threefry2x32(k0, k1, 0, i)`` for ``i = 0 … n−1``, as two uint32 arrays of length ``n``.

    Evaluated in a loop over ``chunks`` slices of the counters, for a reason of compilation, not of
    mathematics. Every consumer of the words here builds a small array per point (a 3 × 3 matrix,
    a quaternion, a cube point) with ``jnp.stack``; XLA fuses the producer of such a stack into the
    loop that writes its output, once per *output element*, so a hash fused there would be
    evaluated nine times per matrix, in scalar code. A ``while`` loop (trip count ≥ 2, which XLA
    does not unroll) is a fusion boundary XLA keeps: the words are computed once, vectorised, and
    written to memory (8 bytes a point), and the consumer reads them.
    """
    m = -(-n // chunks)

    def body(c, words):
        start = c * m
        i = jax.lax.iota(jnp.uint32, m) + start.astype(jnp.uint32)
        hi, lo = _threefry2x32(k0, k1, jnp.zeros_like(i), i)
        return tuple(jax.lax.dynamic_update_slice(w, v, (start,)) for w, v in zip(words, (hi, lo)))

    init = (jnp.zeros((chunks * m,), jnp.uint32), jnp.zeros((chunks * m,), jnp.uint32))
    hi, lo = jax.lax.fori_loop(0, chunks, body, init)
    return hi[:n], lo[:n]


def _threefry_words(key):
    """The two uint32 key words of a threefry key (typed or raw), or None for other generators."""
    if jax.dtypes.issubdtype(key.dtype, jax.dtypes.prng_key):
        if key.shape != ():
            raise ValueError(f"key must be a single key, got an array of keys of shape {key.shape}")
        if str(jax.random.key_impl(key)) != "threefry2x32":
            return None
        data = jax.random.key_data(key)
    else:
        data = jnp.asarray(key)
        if data.shape != (2,) or data.dtype != jnp.uint32:
            return None
    return data[0], data[1]


def _cube_coords(key, shape, dtype):
    """The three coordinates of :func:`uniform_cube`, as a tuple of arrays of shape ``shape``."""
    if dtype.itemsize > 4:
        x = jax.random.uniform(key, shape + (3,), dtype=dtype)
        return x[..., 0], x[..., 1], x[..., 2]
    n = math.prod(shape)
    words = _threefry_words(key)
    if words is None or n >= 2**32:  # another generator (rbg, ...): its own bits, two words a point
        b = jax.random.bits(key, shape + (2,), dtype=jnp.uint32)
        hi, lo = b[..., 0], b[..., 1]
    elif n == 0:
        hi = lo = jnp.zeros(shape, jnp.uint32)
    else:
        # One Threefry evaluation per point, on the counter (0, i), under a key derived from the
        # caller's by one more hash (so these words differ from jax.random.bits(key, ...)).
        k0, k1 = _threefry2x32(*words, np.uint32(0x72616E64), np.uint32(0x726F7433))
        hi, lo = _counter_words(k0, k1, n)
        hi, lo = hi.reshape(shape), lo.reshape(shape)
    u1 = hi >> 11
    u2 = ((hi & 0x7FF) << 10) | (lo >> 22)
    u3 = lo & 0x3FFFFF
    return u1.astype(dtype) * (2.0**-21), u2.astype(dtype) * (2.0**-21), u3.astype(dtype) * (2.0**-22)


@partial(jax.jit, static_argnums=(1, 2))
def _uniform_cube(key, shape, dtype):
    return jnp.stack(_cube_coords(key, shape, dtype), axis=-1)


def jittered_cube(key, n_per_axis, shape=(), dtype=None) -> jax.Array:
    """Jittered (stratified) points of the unit cube: one uniform point in each cell of a grid.

    Parameters
    ----------
    key : jax.random key
    n_per_axis : int or (int, int, int)
        Cells per axis, ``n`` for an ``n × n × n`` grid or ``(n₁, n₂, n₃)``; positive Python
        integers (they fix the output shape). ``(1, n, n)`` stratifies only ``x₂, x₃``, the
        coordinates that decide where Arvo's map sends the pole.
    shape : int or tuple of int
        Batch shape: an independent jittered set for every batch index.
    dtype : floating dtype, optional

    Returns
    -------
    x : jax.Array, shape ``shape + (n₁ n₂ n₃, 3)``
        Cell ``(i, j, k)`` contributes ``((i + U₁)/n₁, (j + U₂)/n₂, (k + U₃)/n₃)`` with ``U``
        uniform in the unit cube, in C order of the cells.

    Notes
    -----
    Every point is uniform on the cube, so fed to :func:`arvo_matrix` or
    :func:`subgroup_quaternion`, which preserve measure, each rotation is Haar-distributed, but the
    set is spread more evenly than independent rotations (GG III.4, p. 119: "less clumping") and the
    variance of a Monte Carlo average over it drops. The points of one set are not independent, so
    tests whose null hypothesis is an i.i.d. sample (:mod:`gems.stats`) do not apply to them.
    """
    ns = (n_per_axis,) * 3 if isinstance(n_per_axis, (int, np.integer)) and not isinstance(n_per_axis, bool) else n_per_axis
    try:
        ns = tuple(ns)
    except TypeError:
        ns = ()
    if len(ns) != 3 or not all(isinstance(k, (int, np.integer)) and not isinstance(k, bool) and k >= 1 for k in ns):
        raise ValueError(f"n_per_axis must be a positive integer or three positive integers, got {n_per_axis!r}")
    return _jittered_cube(key, tuple(int(k) for k in ns), _shape(shape), _dtype(dtype))


@partial(jax.jit, static_argnums=(1, 2, 3))
def _jittered_cube(key, ns, shape, dtype):
    axes = [jnp.arange(k, dtype=dtype) for k in ns]
    cells = jnp.stack(jnp.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    u = jax.random.uniform(key, shape + cells.shape, dtype=dtype)
    return (cells + u) / jnp.asarray(ns, dtype)


# --------------------------------------------------------------------------------------------
# samplers of Haar measure


def arvo_random(key, shape=(), dtype=None) -> jax.Array:
    """Haar-distributed rotation matrices by Arvo's map, shape ``shape + (3, 3)``.

    ``arvo_matrix(uniform_cube(key, shape, dtype))``, computed without the value checks. The
    matrices are built directly from the cube point (no quaternion in between): two sine–cosine
    pairs, two square roots and about thirty multiply–adds per rotation.

    Parameters
    ----------
    key : jax.random key
    shape : int or tuple of int
        Batch shape.
    dtype : floating dtype, optional
        Default: JAX's default float.

    Examples
    --------
    >>> M = arvo_random(jax.random.key(0), (1000,))   # (1000, 3, 3)
    """
    return _arvo_random(key, _shape(shape), _dtype(dtype))


@partial(jax.jit, static_argnums=(1, 2))
def _arvo_random(key, shape, dtype):
    return _arvo(*_cube_coords(key, shape, dtype))


def subgroup_random(key, shape=(), dtype=None) -> jax.Array:
    """Uniform unit quaternions (Haar rotations) by Shoemake's subgroup algorithm, shape ``shape + (4,)``.

    ``subgroup_quaternion(uniform_cube(key, shape, dtype))`` without the value checks; GG III.6,
    p. 129.
    """
    return _subgroup_random(key, _shape(shape), _dtype(dtype))


@partial(jax.jit, static_argnums=(1, 2))
def _subgroup_random(key, shape, dtype):
    return _subgroup(*_cube_coords(key, shape, dtype))


def gaussian_quaternion(key, shape=(), dtype=None) -> jax.Array:
    """Uniform unit quaternions from four independent standard normals, normalised; shape ``shape + (4,)``.

    GG III.6, p. 128: the standard normal distribution of R⁴ is rotation invariant, so its
    direction is uniform on S³. This is also what ``scipy.spatial.transform.Rotation.random`` does.
    The zero vector, the only point with no direction, has probability zero.
    """
    return _gaussian_quaternion(key, _shape(shape), _dtype(dtype))


@partial(jax.jit, static_argnums=(1, 2))
def _gaussian_quaternion(key, shape, dtype):
    g = jax.random.normal(key, shape + (4,), dtype=dtype)
    return g / jnp.linalg.norm(g, axis=-1, keepdims=True)


def wobble(key, shape=(), d=0.1, centred: bool = True) -> jax.Array:
    """Uniformly distributed small rotations ("wobbles") by Arvo's map on a sub-box of the cube.

    Parameters
    ----------
    key : jax.random key
    shape : int or tuple of int
        Batch shape; returns ``shape + (3, 3)``.
    d : float in [0, 1]
        Width of the ranges of ``x₁`` and ``x₃``; ``x₂`` stays uniform on ``[0, 1)``.
    centred : bool
        ``True`` (default, the corrected recipe): ``x₁ ∈ [½ − d/2, ½ + d/2]``, ``x₃ ∈ [0, d]``.
        ``False``: the book's recipe, ``x₁, x₃ ∈ [0, d]`` (GG III.4, p. 120, Fig. 2b).

    Notes
    -----
    Because the map preserves measure, the result is Haar measure restricted to the image of the
    box (which has Haar probability ``d²``). The book's box is *not* a neighbourhood of the
    identity: ``arvo_matrix((0, ·, 0)) = diag(−1, −1, 1)``, a half turn about z, and all its
    rotations turn by 144°–180° for ``d = 0.1`` although the pole moves by at most
    ``arccos(1 − 2d)`` (36.9°), which is why the arrows of Fig. 2b look like a wobble. The identity
    is ``x = (½, ·, 0)``; centring ``x₁`` there makes every rotation small (at most about 41° for
    ``d = 0.1``): the pole moves by at most ``arccos(1 − 2d)`` and the twist about it is at most
    ``πd``. ``d`` outside ``[0, 1]`` raises ``ValueError`` eagerly (under ``jit`` it is not checked).
    """
    if is_concrete(d):
        check_values(lambda a: (a >= 0) & (a <= 1), jnp.asarray(d), f"d must lie in [0, 1], got {d!r}")
    return _wobble(key, _shape(shape), _dtype(None), d, bool(centred))


@partial(jax.jit, static_argnums=(1, 2, 4))
def _wobble(key, shape, dtype, d, centred):
    u1, u2, u3 = _cube_coords(key, shape, dtype)
    d = jnp.asarray(d, dtype)
    x1 = (0.5 + d * (u1 - 0.5)) if centred else d * u1
    return _arvo(x1, u2, d * u3)


# --------------------------------------------------------------------------------------------
# deliberately WRONG samplers (negative controls)


def wrong_axis_angle(key, shape=(), dtype=None) -> jax.Array:
    """WRONG on purpose: a uniform axis and a uniform angle in ``[0, 2π)`` (Arvo 1991, Graphics Gems II).

    Quaternions ``(cos(θ/2), sin(θ/2) n)`` with ``n`` uniform on S² and ``θ`` uniform. Haar rotation
    angles are *not* uniform: their density is ``(1 − cos θ)/π`` on ``[0, π]`` (small turns are
    rare), so this sampler has far too many small rotations; GG III.6, p. 128, shows it via the
    mean of ``|w|``: ``2/π`` instead of ``4/(3π)``. Its axis is uniform and independent of the
    angle, so an axis-only test cannot see the error. A negative control; never use it to sample.
    """
    return _wrong_axis_angle(key, _shape(shape), _dtype(dtype))


@partial(jax.jit, static_argnums=(1, 2))
def _wrong_axis_angle(key, shape, dtype):
    u = jax.random.uniform(key, shape + (3,), dtype=dtype)
    z = 2.0 * u[..., 0] - 1.0
    c, s = _sincos_2pi(u[..., 1])
    rho = jnp.sqrt(jnp.maximum(1.0 - z * z, 0.0))
    axis = jnp.stack([rho * c, rho * s, z], axis=-1)
    return quat.from_axis_angle(axis, _TWO_PI * u[..., 2])


def wrong_normalized_cube(key, shape=(), dtype=None) -> jax.Array:
    """WRONG on purpose: four uniforms on ``[−1, 1]`` normalised, *without* rejecting points outside the ball.

    The direction of a uniform point of the cube favours the cube's corners, so the quaternions
    crowd towards the 16 directions ``(±1, ±1, ±1, ±1)/2``. The cube's symmetry makes the second
    moments exactly those of the uniform distribution (``E[qqᵀ] = I/4``), so the Bingham test is
    blind to it; fourth-order moments and the angle distribution are not. A negative control.
    (With rejection of points outside the unit ball the method would be correct.)
    """
    return _wrong_normalized_cube(key, _shape(shape), _dtype(dtype))


@partial(jax.jit, static_argnums=(1, 2))
def _wrong_normalized_cube(key, shape, dtype):
    u = jax.random.uniform(key, shape + (4,), dtype=dtype, minval=-1.0, maxval=1.0)
    return quat.normalize(u)


def wrong_euler_angles(key, shape=(), dtype=None) -> jax.Array:
    """WRONG on purpose: z-y-z Euler angles ``α, γ ~ U(0, 2π)``, ``β ~ U(0, π)``, composed as quaternions.

    Haar measure in Euler angles has the density ``sin β / 2`` in ``β``, so a uniform ``β`` puts too
    many rotations near the poles ``β = 0, π``. ``E[M] = 0`` still holds exactly (the Bingham test
    is blind) and the distribution is invariant under turns about z on either side (an invariance
    test with such a turn is blind). A negative control.
    """
    return _wrong_euler_angles(key, _shape(shape), _dtype(dtype))


@partial(jax.jit, static_argnums=(1, 2))
def _wrong_euler_angles(key, shape, dtype):
    u = jax.random.uniform(key, shape + (3,), dtype=dtype)
    ez = jnp.broadcast_to(jnp.array([0.0, 0.0, 1.0], dtype), shape + (3,))
    ey = jnp.broadcast_to(jnp.array([0.0, 1.0, 0.0], dtype), shape + (3,))
    qa = quat.from_axis_angle(ez, _TWO_PI * u[..., 0])
    qb = quat.from_axis_angle(ey, math.pi * u[..., 1])
    qg = quat.from_axis_angle(ez, _TWO_PI * u[..., 2])
    return quat.multiply(qa, quat.multiply(qb, qg))


def wrong_subgroup_no_sqrt(key, shape=(), dtype=None) -> jax.Array:
    """WRONG on purpose: the subgroup algorithm with the square roots forgotten (``r₁ = 1 − X₀``, ``r₂ = X₀``).

    The result is then not a unit quaternion; it is normalised here (as ``to_matrix`` and the
    book's ``Qt_ToMatrix`` would implicitly do). The radii ``r₂ = X₀/√(X₀² + (1 − X₀)²)`` are not
    distributed like ``√U``, so the pole's image is not uniform; the symmetry ``X₀ ↔ 1 − X₀`` keeps
    ``E[qqᵀ] = I/4`` exactly (the Bingham test is blind). A negative control (GG III.6, p. 130,
    explains why the square root is needed).
    """
    return _wrong_subgroup_no_sqrt(key, _shape(shape), _dtype(dtype))


@partial(jax.jit, static_argnums=(1, 2))
def _wrong_subgroup_no_sqrt(key, shape, dtype):
    return quat.normalize(_subgroup(*_cube_coords(key, shape, dtype), root=False))


WRONG_SAMPLERS = {
    "uniform axis + uniform angle (Arvo 1991)": wrong_axis_angle,
    "normalised uniform cube in R^4": wrong_normalized_cube,
    "naive Euler angles (z-y-z, uniform beta)": wrong_euler_angles,
    "subgroup map without the square roots": wrong_subgroup_no_sqrt,
}
"""The deliberately non-uniform samplers, by description (all return unit quaternions ``(..., 4)``)."""
