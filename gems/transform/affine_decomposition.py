"""Decomposing linear and affine maps into scales, shears, a rotation and a translation (GG III.3).

Goldman's gem (GG III.3, pp. 108–116) factors every nonsingular 3 × 3 linear map into three scales,
two shears and one rotation by running Gram–Schmidt on its rows; a rank-2 map needs two scales, one
shear, one rotation and a parallel projection, and an affine map is its linear part followed by a
translation.

Conventions. The gem multiplies *row* vectors (``p_new = p L``); this package uses *column* vectors
(``p_new = L @ p``, the transpose). Everything public here takes and returns column-vector matrices.
The gem's row ``u, v, w`` of ``L_row`` is column 0, 1, 2 of ``L = L_row.T``: the images of the
coordinate axes. The book's algebra lives in the private ``*_rowvec`` functions and is converted at
the boundary. In column form the gem's identity ``L_row = S R H1 H2`` reads

    L = H2 @ H1 @ R @ S = R @ N @ S,

apply the scale ``S = diag(s)`` first, then a shear, then the rotation. ``H1`` and ``H2`` are the
gem's two shears, written in world coordinates; ``N = R.T @ H2 @ H1 @ R`` is the same shear written in
the local (pre-rotation) axes, the unit upper-triangular matrix ``[[1, xy, xz], [0, 1, yz], [0, 0, 1]]``
of Spencer Thomas's *unmatrix* (Graphics Gems II, pp. 320–323). ``R @ N @ S`` is a QR factorisation of
``L`` with the triangular factor split into its diagonal and unit-triangular parts.

For keyframing (GG III.5) use :func:`decompose_affine` and its inverse :func:`compose_affine`: they
return and take named components (scale, shear, rotation as a matrix and as a unit quaternion,
translation) of a homogeneous ``4 × 4`` (or ``3 × 4``) affine matrix ``M = T @ R @ N @ S``.

References: Goldman, GG III.3 (1992); Thomas, "Decomposing a matrix into simple transformations",
Graphics Gems II (1991); Golub & Van Loan, *Matrix Computations* (Gram–Schmidt versus Householder).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_trailing_shape, is_concrete
from gems.safe_math import safe_div, safe_norm
from gems.transform import quaternion as quat

__all__ = [
    "METHODS",
    "MIRRORS",
    "tensor",
    "shear_matrix",
    "local_shear_matrix",
    "orthogonalize",
    "LinearFactors",
    "decompose_linear",
    "compose_linear",
    "Rank2Factors",
    "decompose_linear_rank2",
    "AffineFactors",
    "decompose_affine",
    "compose_affine",
]

METHODS = ("householder", "classical", "modified")
MIRRORS = ("z", "xyz")


# ---------------------------------------------------------------------------------------------
# small helpers


def _dot(a, b):
    return jnp.sum(a * b, axis=-1)


def _det3_cols(a, b, c):
    """``det [a b c]`` (columns) = ``a · (b × c)``."""
    return _dot(a, jnp.cross(b, c))


def _norm(x):
    """Euclidean norm over the last axis without overflow or underflow: ``2^e |x 2^-e|`` with ``2^e ~ max |x_i|``.

    The power of two is exact and held constant for differentiation, so the value is the norm to rounding for
    any finite ``x`` (squaring ``1e155`` or ``1e-160`` directly gives ``inf`` or loses every digit) and the
    gradient is the norm's; at ``x = 0`` the value is 0 and the gradient 0 (as :func:`gems.safe_math.safe_norm`).
    """
    m = jax.lax.stop_gradient(jnp.max(jnp.abs(x), axis=-1))
    _, e = jnp.frexp(jnp.where(jnp.isfinite(m), m, 1.0))
    return jnp.ldexp(safe_norm(jnp.ldexp(x, -e[..., None])), e)


def _np_col_norms(A):
    """Column norms of NumPy matrices ``(..., 3, 3)`` without overflow or underflow (eager checks only)."""
    m = np.max(np.abs(A), axis=-2, keepdims=True)
    m = np.where((m > 0) & np.isfinite(m), m, 1.0)
    return m[..., 0, :] * np.linalg.norm(A / m, axis=-2)


def _pow2_exponent(L):
    """Per matrix, the ``e`` with ``max |L_ij| = m 2^e``, ``0.5 <= m < 1`` (``0`` for a zero or non-finite matrix),
    held constant for differentiation: ``L 2^-e`` is exact and its entries lie in ``[-1, 1]``."""
    m = jax.lax.stop_gradient(jnp.max(jnp.abs(L), axis=(-2, -1)))
    _, e = jnp.frexp(jnp.where(jnp.isfinite(m) & (m > 0), m, 1.0))
    return e


def _times_pow2(x, e):
    """``x 2^e`` for integer ``e`` (broadcast against ``x``), exact unless the result leaves the normal range.

    Written as two multiplications by normal powers of two (``2^±1024`` itself is not a normal float64, nor
    ``2^±128`` a float32) rather than with ``jnp.ldexp``, whose derivative with respect to ``x`` is wrong at
    ``x = 0`` (it returned 1 for ``d ldexp(x, -1) / dx`` there).
    """
    e = jax.lax.stop_gradient(e)
    h = e // 2
    one = jnp.ones((), dtype=x.dtype)
    return x * jnp.ldexp(one, h) * jnp.ldexp(one, e - h)


def _linear(L, name="L") -> jax.Array:
    L = as_float(L, name)
    check_trailing_shape(L, (3, 3), name)
    return L


def tensor(v, w) -> jax.Array:
    """Goldman's tensor product ``v ⊗ w = vᵗ w``, the outer product ``v wᵀ``; ``(..., 3) × (..., 3) -> (..., 3, 3)``.

    In the gem's row-vector algebra ``μ (v ⊗ w) = (μ · v) w``; acting on a column vector the same
    matrix gives ``(v ⊗ w) x = (w · x) v``, and its transpose is ``w ⊗ v``.
    """
    v, w = as_float(v, "v"), as_float(w, "w")
    check_trailing_shape(v, (3,), "v")
    check_trailing_shape(w, (3,), "w")
    return v[..., :, None] * w[..., None, :]


def shear_matrix(normal, direction, tan_angle) -> jax.Array:
    """Shear with unit ``normal`` (``(..., 3)``), unit ``direction`` in the plane and ``tan_angle`` (``(...)``).

    Column-vector matrix ``I + tan φ · direction normalᵀ``: a point ``x`` slides along ``direction`` by
    ``tan φ`` times its height ``normal · x`` above the plane through the origin with that normal.
    It is the transpose of the gem's row-vector ``I + tan φ (normal ⊗ direction)`` (GG III.3, p. 110,
    after Goldman, Graphics Gems II, pp. 338–341). Points of the plane are fixed; ``det = 1`` when
    ``normal · direction = 0``. Neither vector is normalised here.
    """
    n, d = as_float(normal, "normal"), as_float(direction, "direction")
    check_trailing_shape(n, (3,), "normal")
    check_trailing_shape(d, (3,), "direction")
    t = as_float(tan_angle, "tan_angle")[..., None, None]
    return jnp.eye(3, dtype=jnp.result_type(n, d, t)) + t * tensor(d, n)


def local_shear_matrix(shear) -> jax.Array:
    """Unit upper-triangular ``[[1, xy, xz], [0, 1, yz], [0, 0, 1]]`` from ``shear = (xy, xz, yz)``, ``(..., 3)``.

    The shear of :class:`LinearFactors` and :class:`AffineFactors` in local axes (Thomas's
    SHEARXY, SHEARXZ, SHEARYZ): ``x += xy·y + xz·z``, ``y += yz·z``.
    """
    h = as_float(shear, "shear")
    check_trailing_shape(h, (3,), "shear")
    one, zero = jnp.ones_like(h[..., 0]), jnp.zeros_like(h[..., 0])
    rows = [[one, h[..., 0], h[..., 1]], [zero, one, h[..., 2]], [zero, zero, one]]
    return jnp.stack([jnp.stack(r, axis=-1) for r in rows], axis=-2)


# ---------------------------------------------------------------------------------------------
# the gem's orthogonalisation, in its own (row-vector) terms


def _gram_schmidt_pair(u, v):
    """First two Gram–Schmidt steps on rows ``u, v``: ``(s1, u*, v·u*, s2, v*)`` (GG III.3, p. 109)."""
    s1 = _norm(u)
    us = u / s1[..., None]
    vu = _dot(v, us)
    vp = v - vu[..., None] * us
    s2 = _norm(vp)
    return s1, us, vu, s2, vp / s2[..., None]


def _orthogonalize_rowvec(Lrow, method: str):
    """Gram–Schmidt on the rows ``u, v, w`` of a row-vector matrix (GG III.3, p. 109).

    Returns ``(Rrow, U)``: ``Rrow`` has the orthonormal rows ``u*, v*, w*`` and ``U`` is upper
    triangular with ``U[i, i] = s_i >= 0`` and ``U[i, j] = (row j) · (row i)*``, so that
    ``Lrow = U.T @ Rrow`` (row ``j`` of ``L`` is ``Σ_i U[i, j] (row i)*``). No sign fix-up yet.

    ``classical`` is the formula the gem prints; ``modified`` subtracts the projections one at a
    time; ``householder`` is LAPACK's Householder QR of ``Lrow.T`` with the signs of the diagonal
    made non-negative. The first two divide by zero on rank-deficient input (NaN); Householder
    still returns an orthonormal frame, with ``s3 = 0``. Every length is taken with :func:`_norm`, so
    matrices with entries near the overflow or underflow threshold are factored to full precision.
    """
    if method == "householder":
        Q, U = jnp.linalg.qr(jnp.swapaxes(Lrow, -1, -2))
        sgn = jnp.where(jnp.diagonal(U, axis1=-2, axis2=-1) < 0, -1.0, 1.0).astype(U.dtype)
        Q = Q * sgn[..., None, :]
        U = U * sgn[..., :, None]
        return jnp.swapaxes(Q, -1, -2), U
    u, v, w = Lrow[..., 0, :], Lrow[..., 1, :], Lrow[..., 2, :]
    s1, us, vu, s2, vs = _gram_schmidt_pair(u, v)
    wu = _dot(w, us)
    if method == "classical":
        wv = _dot(w, vs)
        wp = w - wu[..., None] * us - wv[..., None] * vs
    else:  # modified
        wp = w - wu[..., None] * us
        wv = _dot(wp, vs)
        wp = wp - wv[..., None] * vs
    s3 = _norm(wp)
    ws = wp / s3[..., None]
    z = jnp.zeros_like(s1)
    U = jnp.stack([jnp.stack([s1, vu, wu], -1), jnp.stack([z, s2, wv], -1), jnp.stack([z, z, s3], -1)], -2)
    return jnp.stack([us, vs, ws], axis=-2), U


def _mirror_rowvec(Rrow, U, mirror: str):
    """Make ``Rrow`` a rotation. ``"z"`` (the gem, p. 109): negate ``w*`` and ``s3``; ``"xyz"``
    (Thomas's unmatrix): negate all three rows and the whole of ``U``. ``Lrow = U.T @ Rrow`` still holds."""
    flip = _det3_cols(Rrow[..., 0, :], Rrow[..., 1, :], Rrow[..., 2, :]) < 0
    one = jnp.ones_like(U[..., 0, 0])
    if mirror == "z":
        sign_rows = jnp.stack([one, one, jnp.where(flip, -one, one)], -1)
    else:
        sign_rows = jnp.where(flip, -one, one)[..., None] * jnp.ones_like(U[..., 0, :])
    return Rrow * sign_rows[..., :, None], U * sign_rows[..., :, None]


def _goldman_shears_rowvec(Rrow, U):
    """The gem's two shears as row-vector matrices (p. 110), using the *signed* ``s3``.

    ``H1 = I + tan θ (v* ⊗ u*)``, ``tan θ = (v · u*) / s2`` (the book prints ``v* ⊗ ω*``: ω* is u*).
    ``H2 = I + tan ψ (w* ⊗ r*)``, ``tan ψ r* = ((w · u*) u* + (w · v*) v*) / s3`` (the book divides
    ``r*`` by ``s2 tan ψ``; only ``s3`` makes ``L = S R H1 H2`` true). Here ``tan ψ >= 0`` and ``r*``
    is the unit vector; when ``w · u* = w · v* = 0`` the shear vanishes and ``r* = u*`` is returned.

    ``H2`` is built from the vector ``tan ψ r* = g / s3`` itself, ``H2 = I + w* ⊗ (g / s3)``, never from
    ``tan ψ`` and ``r*``: those two are not differentiable where ``g = 0`` (``|g|`` has a kink there and
    the direction ``g/|g|`` jumps), while ``g / s3`` and hence ``H2`` are smooth everywhere.
    """
    us, vs, ws = Rrow[..., 0, :], Rrow[..., 1, :], Rrow[..., 2, :]
    s2, s3 = U[..., 1, 1], U[..., 2, 2]
    tan_theta = U[..., 0, 1] / s2
    g = U[..., 0, 2][..., None] * us + U[..., 1, 2][..., None] * vs  # (w·u*) u* + (w·v*) v*
    t = g / s3[..., None]  # tan ψ r*, smooth in L
    tn = _norm(t)
    tan_psi = tn  # = |g| / |s3|
    # r* = g / (s3 tan ψ) = t / |t|; any unit vector of the plane when g = 0 (u* is returned).
    r_star = jnp.where((tn == 0)[..., None], us, safe_div(t, tn[..., None]))
    eye = jnp.eye(3, dtype=Rrow.dtype)
    H1 = eye + tan_theta[..., None, None] * (vs[..., :, None] * us[..., None, :])
    H2 = eye + ws[..., :, None] * t[..., None, :]
    return H1, H2, tan_theta, tan_psi, r_star


# ---------------------------------------------------------------------------------------------
# nonsingular linear maps


class LinearFactors(NamedTuple):
    """Factors of a nonsingular linear map, column-vector convention: ``L = h2 @ h1 @ rotation @ diag(scale)``.

    Equivalently ``L = rotation @ local_shear_matrix(shear) @ diag(scale)``.

    Attributes
    ----------
    scale : (..., 3)
        ``(s1, s2, s3)``: the lengths of the Gram–Schmidt vectors before normalisation. With
        ``mirror="z"`` only ``s3`` carries the sign of ``det L``; with ``mirror="xyz"`` all three do.
    rotation : (..., 3, 3)
        Proper rotation (``det = +1``) whose columns are ``u*, v*, w*`` (the gem's rows).
    shear : (..., 3)
        ``(xy, xz, yz)``, the shear in local axes: ``(v·u*)/s2, (w·u*)/s3, (w·v*)/s3``.
    h1, h2 : (..., 3, 3)
        The gem's shears in world axes (column form): ``h1 = I + tan θ u* v*ᵀ``,
        ``h2 = I + tan ψ r* w*ᵀ``.
    tan_theta, tan_psi : (...)
        The tangents of the two shear angles (``tan ψ >= 0``; ``tan θ`` has the sign of ``v·u*``).
        ``tan ψ`` has a kink where the xz and yz shears both vanish (not differentiable there).
    r_star : (..., 3)
        Unit direction of the second shear, in the plane of ``u*`` and ``v*``; ``u*`` when there is no
        second shear, so it jumps there (not differentiable; ``h2`` is smooth).
    """

    scale: jax.Array
    rotation: jax.Array
    shear: jax.Array
    h1: jax.Array
    h2: jax.Array
    tan_theta: jax.Array
    tan_psi: jax.Array
    r_star: jax.Array


def _check_method(method, mirror):
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if mirror not in MIRRORS:
        raise ValueError(f"mirror must be one of {MIRRORS}, got {mirror!r}")


def _decompose_linear_rowvec(Lrow, method="householder", mirror="z"):
    """The gem in its own row-vector terms: ``Lrow = diag(s) @ Rrow @ H1 @ H2`` with row-vector matrices.

    Returns ``(Rrow, U, s, H1, H2, tan_theta, tan_psi, r_star)``: ``Rrow`` has the rows ``u*, v*, w*``
    (a rotation), ``U`` is the triangular factor (``Lrow = U.T @ Rrow``) and ``s = diag(U)``.
    """
    # Factor Lrow 2^-e (exact, largest entry in [0.5, 1)): the rotation, shears and tangents do not depend on the
    # scale of L, and U would over- or underflow in intermediate steps (Householder's norms, the products
    # (w·u*) u*) long before the entries of L do. Only the scales are multiplied back by 2^e.
    e = _pow2_exponent(Lrow)
    Rrow, U = _orthogonalize_rowvec(_times_pow2(Lrow, -e[..., None, None]), method)
    Rrow, U = _mirror_rowvec(Rrow, U, mirror)
    H1, H2, tan_theta, tan_psi, r_star = _goldman_shears_rowvec(Rrow, U)
    s = _times_pow2(jnp.diagonal(U, axis1=-2, axis2=-1), e[..., None])
    U = _times_pow2(U, e[..., None, None])
    return Rrow, U, s, H1, H2, tan_theta, tan_psi, r_star


def _raise_if_singular(scale, L):
    """Outside jit: raise when a Gram–Schmidt length has lost all its digits, ``|s_i| <= 64 eps |col_i|``.

    ``s_i`` is the part of column ``i`` orthogonal to the columns before it; when it is at the rounding
    level of that column, the column is (numerically) a combination of the previous ones and the
    shears ``(·)/s_i`` are noise. Badly scaled but regular matrices such as ``diag(1e-8, 1, 1e8)`` pass,
    and so does any regular matrix times any power of ten that keeps its entries finite and normal: the
    column norms are taken without squaring the entries (:func:`_np_col_norms`).
    """
    if not is_concrete(L):
        return
    Ln, sn = np.asarray(L), np.abs(np.asarray(scale))
    with np.errstate(invalid="ignore", over="ignore"):
        col = _np_col_norms(Ln)
        tol = 64 * np.finfo(Ln.dtype).eps * col
        finite = np.isfinite(Ln).all((-2, -1))
        over = finite & ~np.isfinite(sn).all(-1)
        bad = finite & ~np.all(sn > tol, axis=-1)
    if np.any(over):
        raise ValueError(
            f"a scale of L overflows ({np.abs(np.asarray(scale))[over][0]}): a column norm of L exceeds the largest "
            f"{Ln.dtype} ({np.finfo(Ln.dtype).max:.3g}); divide L by a power of two first and multiply the scales by it"
        )
    if np.any(bad):
        idx = np.argwhere(bad)[0]
        sb, cb = sn[tuple(idx)], col[tuple(idx)]
        i = int(np.argmin(np.where(sb > tol[tuple(idx)], np.inf, sb / np.where(cb > 0, cb, 1.0))))
        where = f" (matrix {tuple(int(k) for k in idx)} of the batch)" if bad.ndim else ""
        Lb = Ln[tuple(idx)]
        tiny = np.finfo(Ln.dtype).tiny
        if np.any((Lb != 0) & (np.abs(Lb) < tiny)):
            raise ValueError(
                f"L has subnormal entries (nonzero, below {tiny:.3g}){where}: XLA on CPU flushes them to zero, "
                f"which leaves s{i + 1} = {sb[i]:.3g}; multiply L by a power of two first and divide the scales by it"
            )
        raise ValueError(
            f"L is singular to working precision{where}: the Gram-Schmidt length s{i + 1} = {sb[i]:.3g} is at most "
            f"64 eps |column {i + 1}| = {64 * np.finfo(Ln.dtype).eps * cb[i]:.3g}, so column {i + 1} is a "
            "combination of the columns before it and the shears would be infinite; "
            "use decompose_linear_rank2 for a rank-2 map"
        )


def decompose_linear(L, *, method: str = "householder", mirror: str = "z") -> LinearFactors:
    """Goldman's factorisation of a nonsingular linear map into scales, shears and a rotation.

    Parameters
    ----------
    L : array_like, shape (..., 3, 3)
        Column-vector matrices (``x_new = L @ x``), nonsingular. Batch dimensions lead.
    method : {"householder", "classical", "modified"}
        How the columns of ``L`` (the gem's rows ``u, v, w``) are orthonormalised. ``"classical"``
        is the Gram–Schmidt the gem prints; its rotation loses orthogonality like ``eps·κ(L)²``.
        ``"modified"`` loses it like ``eps·κ(L)``. ``"householder"`` (default) gives a rotation
        orthogonal to rounding error whatever ``κ(L)``, and the same factors in exact arithmetic.
    mirror : {"z", "xyz"}
        Where the reflection of a matrix with ``det L < 0`` goes: ``"z"`` (the gem) negates ``s3``
        only, a mirror in the local xy-plane; ``"xyz"`` (Thomas's unmatrix) negates all three
        scales, a point reflection ``-I``. The rotation is proper either way.

    Returns
    -------
    LinearFactors
        ``scale (..., 3)``, ``rotation (..., 3, 3)``, ``shear (..., 3)``, ``h1``, ``h2`` ``(..., 3, 3)``,
        ``tan_theta``, ``tan_psi`` ``(...)``, ``r_star (..., 3)``, with
        ``L = h2 @ h1 @ rotation @ diag(scale) = rotation @ local_shear_matrix(shear) @ diag(scale)``.

    Raises
    ------
    ValueError
        Bad shapes or options; outside ``jit``, an ``L`` that is singular to working precision
        (some ``|s_i| <= 64 eps |column i|``: a column is a combination of the previous ones to
        rounding error); the message names the length, the bound and the matrix of the batch.
        Matrices with a NaN or infinite entry are not checked: their factors are NaN or infinite.
        Under ``jit`` nothing is checked: a rank-deficient ``L`` leaves one
        ``s_i`` at rounding level (or exactly 0) and the shears huge, infinite or NaN; with
        ``householder`` the rotation stays orthogonal, with ``classical``/``modified`` an exactly
        zero length makes it NaN. For rank 2 use :func:`decompose_linear_rank2`.

    Notes
    -----
    With ``u, v, w`` the columns of ``L`` (GG III.3, p. 109; the gem's rows),
    ``u* = u/s1``, ``v* = (v - (v·u*)u*)/s2``, ``w* = (w - (w·u*)u* - (w·v*)v*)/s3``, so
    ``L = [u* v* w*] U`` with ``U`` upper triangular: a QR factorisation. Writing
    ``U = N diag(s)`` with ``N`` unit upper triangular gives ``L = R N S``, and
    ``R N Rᵀ = H2 H1`` are the gem's shears (p. 110). The book's ``r*`` is misprinted
    (``s2`` for ``s3``); see the chapter. The factorisation is not unique: another order of the
    columns gives other factors (p. 112).

    Differentiable wherever ``L`` is nonsingular (the QR factor is smooth there): ``scale``,
    ``rotation``, ``shear``, ``h1``, ``h2`` and ``tan_theta`` everywhere, also at the identity and
    wherever a shear vanishes (tested there against central differences). ``tan_psi = |g|/|s3|`` and
    the unit direction ``r_star = g/|g|`` (``g = (w·u*)u* + (w·v*)v*``) are not differentiable where
    ``g = 0`` (a kink and a jump; there ``r_star = u*`` and JAX returns the zero subgradient of
    ``tan_psi``); ``h2`` is built from ``g/s3`` directly and stays smooth. Lengths are computed
    without squaring the raw entries, so ``c L`` factors exactly like ``L`` (scales times ``c``) for any
    ``c`` that keeps the entries finite and normal (``1e-300`` to ``1.7e308`` in float64): ``L`` is factored as
    ``L 2^-e`` with its largest entry in ``[0.5, 1)``, exactly, and only the scales are multiplied by ``2^e``.
    Subnormal entries (below ``2.2e-308``, or ``1.2e-38`` in float32) are flushed to zero by XLA on CPU.

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> f = decompose_linear(jnp.array([[2.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]))
    >>> [float(x) + 0.0 for x in f.scale], [float(x) + 0.0 for x in f.shear]
    ([2.0, 1.0, -1.0], [1.0, 0.0, 0.0])
    """
    _check_method(method, mirror)
    L = _linear(L)
    f = _decompose_linear_core(L, method, mirror)
    _raise_if_singular(f.scale, L)
    return f


@functools.partial(jax.jit, static_argnums=(1, 2))
def _decompose_linear_core(L, method, mirror) -> LinearFactors:
    # One compiled program per (shape, dtype, method, mirror): eager calls do not pay op-by-op dispatch.
    Rrow, U, s, H1, H2, tan_theta, tan_psi, r_star = _decompose_linear_rowvec(jnp.swapaxes(L, -1, -2), method, mirror)
    # the shear from U / 2^e (the ratios are exact to rounding and never overflow)
    e = _pow2_exponent(L)[..., None, None]
    Ue = _times_pow2(U, -e)
    shear = jnp.stack([Ue[..., 0, 1] / Ue[..., 1, 1], Ue[..., 0, 2] / Ue[..., 2, 2], Ue[..., 1, 2] / Ue[..., 2, 2]], -1)
    t = lambda X: jnp.swapaxes(X, -1, -2)  # noqa: E731  (row-vector matrix -> column-vector matrix)
    return LinearFactors(s, t(Rrow), shear, t(H1), t(H2), tan_theta, tan_psi, r_star)


def _rotation_matrix(rotation, quaternion, dtype):
    """The rotation argument of the compose functions as a ``(..., 3, 3)`` matrix, checked outside jit.

    ``quaternion`` (``(..., 4)``, ``(w, x, y, z)``, normalised) or ``rotation``: a ``(..., 3, 3)`` matrix, or for
    backward compatibility a ``(..., 4)`` quaternion. A ``rotation`` whose trailing shape is ``(4, 4)`` is
    ambiguous (four quaternions, or one homogeneous rotation matrix?): it is read as quaternions, except that
    one that looks like a homogeneous matrix (last row and column ``(0, 0, 0, 1)``) is refused.
    """
    if quaternion is not None:
        if rotation is not None:
            raise ValueError("pass the rotation either as rotation= or as quaternion=, not both")
        q = as_float(quaternion, "quaternion")
        check_trailing_shape(q, (4,), "quaternion")
    elif rotation is None:
        return jnp.eye(3, dtype=dtype)
    else:
        R = as_float(rotation, "rotation")
        if R.ndim == 0 or R.shape[-1] != 4:
            check_trailing_shape(R, (3, 3), "rotation")
            if is_concrete(R):
                Rn = np.asarray(R, dtype=np.float64)
                tol = float(np.sqrt(np.finfo(np.asarray(R).dtype).eps))
                with np.errstate(invalid="ignore"):
                    orth = np.abs(np.swapaxes(Rn, -1, -2) @ Rn - np.eye(3)).max((-2, -1))
                    det = np.linalg.det(Rn)
                finite = np.isfinite(Rn).all((-2, -1))
                if np.any(finite & (orth > tol)):
                    raise ValueError(f"rotation must be orthogonal: |R^T R - I| = {orth[finite].max():.3g} > {tol:.3g}")
                if np.any(finite & (det < 0)):
                    raise ValueError("rotation must be a proper rotation (det R = +1), got det R = -1; put the "
                                     "reflection into the sign of a scale")
            return R
        if R.ndim >= 2 and R.shape[-2] == 4 and is_concrete(R):
            Rn = np.asarray(R)
            e4 = np.array([0.0, 0.0, 0.0, 1.0])
            if np.any(np.all(Rn[..., 3, :] == e4, -1) & np.all(Rn[..., :, 3] == e4, -1)):
                raise ValueError(
                    "rotation of shape (..., 4, 4) looks like a homogeneous 4 x 4 matrix, but a trailing 4 is read "
                    "as quaternions: pass rotation=M[..., :3, :3] for a matrix, or quaternions as quaternion="
                )
        q = R
    if is_concrete(q):
        qn = np.asarray(q)
        if np.any(np.all(qn == 0, axis=-1)):
            raise ValueError("a rotation quaternion is zero: it has no direction to normalise")
    return _to_matrix(q)


def compose_linear(scale, shear, rotation=None, *, quaternion=None) -> jax.Array:
    """Inverse of :func:`decompose_linear`: ``rotation @ local_shear_matrix(shear) @ diag(scale)``.

    Parameters
    ----------
    scale : (..., 3)
    shear : (..., 3)
        ``(xy, xz, yz)``.
    rotation : (..., 3, 3) rotation matrix, optional
        Default the identity. For backward compatibility a ``(..., 4)`` array is read as unit quaternions;
        prefer ``quaternion=``. A trailing ``(4, 4)`` that looks like a homogeneous matrix is refused.
    quaternion : (..., 4), optional
        The rotation as a quaternion ``(w, x, y, z)``; ``q / |q|`` is used.

    Returns
    -------
    (..., 3, 3) column-vector matrix; the batch shapes broadcast.

    Raises
    ------
    ValueError
        Bad shapes; both ``rotation`` and ``quaternion``; outside ``jit``, a rotation matrix that is not
        orthogonal to ``sqrt(eps)`` or has ``det < 0``, or a zero quaternion.
    """
    s = as_float(scale, "scale")
    check_trailing_shape(s, (3,), "scale")
    R = _rotation_matrix(rotation, quaternion, s.dtype)
    h = as_float(shear, "shear")
    check_trailing_shape(h, (3,), "shear")
    return _compose_linear_core(s, h, R)


_to_matrix = jax.jit(quat.to_matrix)


@jax.jit
def _compose_linear_core(s, h, R):
    return R @ local_shear_matrix(h) * s[..., None, :]


# ---------------------------------------------------------------------------------------------
# rank-2 linear maps


class Rank2Factors(NamedTuple):
    """Factors of a rank-2 linear map, column form: ``L = projection @ h @ rotation @ diag(scale) @ permutation.T``.

    Attributes
    ----------
    scale : (..., 3)
        ``(s1, s2, 1)``.
    rotation : (..., 3, 3)
        Columns ``u*, v*, w* = u* × v*`` (``det = +1``).
    h : (..., 3, 3)
        The shear ``I + tan θ u* v*ᵀ``, ``tan θ = (v·u*)/s2`` (the first shear of the full-rank case).
    tan_theta : (...)
    projection : (..., 3, 3)
        Parallel projection onto the plane of ``u*, v*`` along ``w* - w``: ``I - (w* - w) w*ᵀ``.
    k : (..., 3, 3)
        Shear ``I + w w*ᵀ`` (normal ``w*``, unit direction ``w/|w|``, ``tan = |w|``).
    orthogonal : (..., 3, 3)
        Orthogonal projection ``I - w* w*ᵀ``; ``projection = orthogonal @ k``.
    permutation : (..., 3, 3)
        The column permutation ``Π`` applied first (identity when ``u`` and ``v`` are independent and
        ``pivot=False``); ``u, v, w`` are the columns of ``L @ Π``.
    """

    scale: jax.Array
    rotation: jax.Array
    h: jax.Array
    tan_theta: jax.Array
    projection: jax.Array
    k: jax.Array
    orthogonal: jax.Array
    permutation: jax.Array


_PAIRS = np.array([[0, 1, 2], [0, 2, 1], [1, 2, 0]])


def decompose_linear_rank2(L, *, pivot: bool = True, rtol=None) -> Rank2Factors:
    """Goldman's factorisation of a rank-2 linear map (GG III.3, pp. 112–115).

    ``L = P H R S Πᵀ`` (column form): two scales, one shear, one rotation and a parallel projection
    ``P``, which is itself a shear ``K`` followed by an orthogonal projection ``O`` (``P = O K``).

    Parameters
    ----------
    L : array_like, shape (..., 3, 3)
        Column-vector matrices of rank 2.
    pivot : bool
        The gem assumes that the first two columns ``u, v`` are independent. With ``pivot=True``
        (default) the pair of columns with the largest cross product is used instead and the
        permutation is returned; with ``False`` the columns are taken in order, and outside ``jit`` ``u``
        and ``v`` must be independent (``s2 > rtol |v|``, else ``ValueError``).
    rtol : float, optional
        Outside ``jit``, raise ``ValueError`` unless the rank is 2 to this relative tolerance
        (``σ3 <= rtol σ1 < σ2``; default ``1000 eps``).

    Returns
    -------
    Rank2Factors
        ``L = projection @ h @ rotation @ diag(scale) @ permutation.T``, ``projection = orthogonal @ k``.

    Notes
    -----
    ``w* = u* × v*``, ``S = diag(s1, s2, 1)`` and ``P = I - (w* - w) w*ᵀ`` (the transpose of the gem's
    ``I - w* ⊗ (w* - w)``), so ``P w* = w`` and ``P`` fixes the plane of ``u*, v*``. Because
    ``w · w* = 0`` for rank 2, ``P² = P``; for a full-rank matrix the same formulas still multiply back
    to ``L`` but ``P`` is then no projection. ``P`` mixes the unit vector ``w*`` with ``w``, so the
    product ``P H R S`` reproduces ``L`` only to about ``eps · max(1, |w|) · max(1, |L|)`` in absolute terms:
    for a matrix far from unit size (``|L| = 1e155`` or ``1e-160``) the other factors are accurate (they
    scale exactly) but the product is not; factor ``L / c`` and scale ``S`` instead. Under ``jit`` nothing
    is checked: a rank-0 or rank-1 ``L`` (or ``pivot=False`` with ``u ∥ v``) makes ``s2`` zero or a
    rounding error, and the shear ``h`` NaN or meaninglessly large.
    """
    L = _linear(L)
    if is_concrete(L):
        Ln = np.asarray(L)
        finite = np.isfinite(Ln).all((-2, -1))
        sv = np.linalg.svd(np.where(finite[..., None, None], Ln, 0.0), compute_uv=False)
        tol = 1000 * np.finfo(Ln.dtype).eps if rtol is None else rtol
        ok = (sv[..., 2] <= tol * sv[..., 0]) & (sv[..., 1] > tol * sv[..., 0])
        bad = finite & ~ok
        if np.any(bad):
            first = ", ".join(f"{x:.3g}" for x in sv[bad][0])
            raise ValueError(f"L must have rank 2 (σ3 <= {tol:.3g}·σ1 < σ2); got singular values ({first})")
        if not pivot:
            # the gem's assumption: u and v independent, s2 = |u × v| / |u| > tol |v| (on the unit columns)
            with np.errstate(invalid="ignore", divide="ignore"):
                uv = np.swapaxes(Ln[..., :, :2], -1, -2)
                n = np.linalg.norm(uv / np.max(np.abs(uv), axis=-1, keepdims=True), axis=-1, keepdims=True)
                uh = uv / np.max(np.abs(uv), axis=-1, keepdims=True) / n
                sin = np.linalg.norm(np.cross(uh[..., 0, :], uh[..., 1, :]), axis=-1)
            par = finite & ~(sin > tol)
            if np.any(par):
                raise ValueError(
                    f"with pivot=False the first two columns u, v must be independent, but they are parallel to "
                    f"working precision (|u* × v/|v|| = {sin[par].ravel()[0]:.3g} <= {tol:.3g}); use pivot=True"
                )
    return _rank2_core(L, bool(pivot))


@functools.partial(jax.jit, static_argnums=(1,))
def _rank2_core(L, pivot) -> Rank2Factors:
    Lrow_all = jnp.swapaxes(L, -1, -2)
    if pivot:
        # choose the pair on L / 2^e (exact, same choice) so that the cross products neither overflow nor underflow
        m = jnp.max(jnp.abs(L), axis=(-2, -1))
        _, e = jnp.frexp(jnp.where(jnp.isfinite(m), m, 1.0))
        Ls = jax.lax.stop_gradient(jnp.ldexp(Lrow_all, -e[..., None, None]))
        cols = [Ls[..., i, :] for i in range(3)]
        crosses = jnp.stack([safe_norm(jnp.cross(cols[i], cols[j])) for i, j, _ in _PAIRS], -1)
        perm = jnp.asarray(_PAIRS)[jnp.argmax(crosses, axis=-1)]
    else:
        perm = jnp.broadcast_to(jnp.arange(3), L.shape[:-2] + (3,))
    Pi = jax.nn.one_hot(perm, 3, dtype=L.dtype, axis=-2)  # Pi[..., perm[j], j] = 1, so (L Π)[:, j] = L[:, perm[j]]
    Lrow = jnp.swapaxes(L @ Pi, -1, -2)
    u, v, w = Lrow[..., 0, :], Lrow[..., 1, :], Lrow[..., 2, :]
    s1, us, vu, s2, vs = _gram_schmidt_pair(u, v)
    ws = jnp.cross(us, vs)
    tan_theta = vu / s2
    eye = jnp.eye(3, dtype=L.dtype)
    # column-vector forms (transposes of the gem's row-vector matrices)
    H = eye + tan_theta[..., None, None] * tensor(us, vs)
    P = eye - tensor(ws - w, ws)
    K = eye + tensor(w, ws)
    O = eye - tensor(ws, ws)
    R = jnp.stack([us, vs, ws], axis=-1)
    S = jnp.stack([s1, s2, jnp.ones_like(s1)], -1)
    return Rank2Factors(S, R, H, tan_theta, P, K, O, Pi)


# ---------------------------------------------------------------------------------------------
# affine maps: the interface for keyframing (GG III.5)


class AffineFactors(NamedTuple):
    """Named components of an affine map ``M = T @ R @ N @ S`` (column vectors, homogeneous 4 × 4).

    Apply the scale first, then the local shear, the rotation and last the translation:
    ``M @ (x, 1) = (R N S x + t, 1)``.

    Attributes
    ----------
    translation : (..., 3)
    rotation : (..., 3, 3)
        Proper rotation matrix (reflections are carried by the sign of ``scale``).
    quaternion : (..., 4)
        The same rotation as a unit quaternion ``(w, x, y, z)`` with ``w >= 0``
        (:func:`gems.transform.quaternion.from_matrix`).
    shear : (..., 3)
        ``(xy, xz, yz)``, see :func:`local_shear_matrix`.
    scale : (..., 3)
        Signed scales; negative entries exactly when ``det L < 0`` (which ones: ``mirror``).
    """

    translation: jax.Array
    rotation: jax.Array
    quaternion: jax.Array
    shear: jax.Array
    scale: jax.Array


def _affine_blocks(M):
    M = as_float(M, "M")
    if M.ndim < 2 or M.shape[-1] != 4 or M.shape[-2] not in (3, 4):
        raise ValueError(f"M must have shape (..., 4, 4) or (..., 3, 4), got {tuple(M.shape)}")
    if M.shape[-2] == 4 and is_concrete(M):
        last = np.asarray(M[..., 3, :])
        want = np.array([0.0, 0.0, 0.0, 1.0])
        if not np.all(last == want):
            raise ValueError(
                "M is not affine: its last row must be (0, 0, 0, 1); "
                "use gems.transform.projective_decomposition for projective maps"
            )
    return M[..., :3, :3], M[..., :3, 3]


def decompose_affine(M, *, method: str = "householder", mirror: str = "z") -> AffineFactors:
    """Named factors of a nonsingular affine map: translation, rotation (matrix and quaternion), shear, scale.

    GG III.3, p. 116: factor the linear part with :func:`decompose_linear` and keep the translation.

    Parameters
    ----------
    M : array_like, shape (..., 4, 4) or (..., 3, 4)
        Homogeneous column-vector matrices ``[[L, t], [0, 0, 0, 1]]`` (the last row may be omitted).
        Outside ``jit`` a last row other than ``(0, 0, 0, 1)`` (NaN included) raises ``ValueError``; under
        ``jit`` it is ignored.
    method, mirror
        As in :func:`decompose_linear`. ``mirror="xyz"`` reproduces the sign convention of
        Thomas's *unmatrix* (all scales negative when ``det L < 0``).

    Returns
    -------
    AffineFactors
        ``translation (..., 3)``, ``rotation (..., 3, 3)``, ``quaternion (..., 4)``, ``shear (..., 3)``
        and ``scale (..., 3)``, with ``compose_affine(f) == M``.

    Notes
    -----
    The parameters are the same numbers as Thomas's unmatrix (scale, shear xy/xz/yz, rotation,
    translation; Graphics Gems II, pp. 320–323) when ``mirror="xyz"``. For keyframing, interpolate
    ``log|scale|``, ``shear`` and ``translation`` linearly or with splines and ``quaternion`` with
    slerp, then call :func:`compose_affine`. A singular linear part raises ``ValueError`` outside
    ``jit`` and gives infinite or NaN shears under it. Differentiable wherever ``L`` is nonsingular.
    """
    L, t = _affine_blocks(M)
    f = decompose_linear(L, method=method, mirror=mirror)
    return AffineFactors(t, f.rotation, _quaternion(f.rotation), f.shear, f.scale)


_quaternion = jax.jit(quat.from_matrix)


def compose_affine(scale, shear=None, rotation=None, translation=None, *, quaternion=None) -> jax.Array:
    """Inverse of :func:`decompose_affine`: the homogeneous ``4 × 4`` matrix ``T @ R @ N @ S``.

    Parameters
    ----------
    scale : (..., 3), or an :class:`AffineFactors`
        Signed scales. An ``AffineFactors`` supplies every argument (its rotation *matrix* is used).
    shear : (..., 3), optional
        ``(xy, xz, yz)``; default no shear.
    rotation : (..., 3, 3) matrix, optional
        Default the identity. For backward compatibility a ``(..., 4)`` array is read as quaternions (prefer
        ``quaternion=``); a trailing ``(4, 4)`` that looks like a homogeneous matrix is refused.
    translation : (..., 3), optional
        Default zero.
    quaternion : (..., 4), optional
        The rotation as a quaternion ``(w, x, y, z)``. It need not be exactly unit: ``q / |q|`` is used, as in
        :func:`gems.transform.quaternion.to_matrix`; a zero quaternion raises (outside ``jit``).

    Returns
    -------
    (..., 4, 4) column-vector matrix; batch shapes broadcast.
    """
    if isinstance(scale, AffineFactors):
        if shear is not None or rotation is not None or translation is not None or quaternion is not None:
            raise ValueError("pass either an AffineFactors or separate components, not both")
        f = scale
        scale, shear, rotation, translation = f.scale, f.shear, f.rotation, f.translation
    s = as_float(scale, "scale")
    check_trailing_shape(s, (3,), "scale")
    shear = jnp.zeros_like(s) if shear is None else shear
    translation = jnp.zeros_like(s) if translation is None else as_float(translation, "translation")
    check_trailing_shape(translation, (3,), "translation")
    return _compose_affine_core(s, shear, compose_linear(s, shear, rotation, quaternion=quaternion), translation)


@jax.jit
def _compose_affine_core(s, shear, L, translation):
    batch = jnp.broadcast_shapes(L.shape[:-2], translation.shape[:-1])
    L = jnp.broadcast_to(L, batch + (3, 3))
    t = jnp.broadcast_to(translation, batch + (3,)).astype(L.dtype)
    top = jnp.concatenate([L, t[..., :, None]], axis=-1)
    bottom = jnp.broadcast_to(jnp.array([0.0, 0.0, 0.0, 1.0], dtype=top.dtype), top.shape[:-2] + (1, 4))
    return jnp.concatenate([top, bottom], axis=-2)


def orthogonalize(L, *, method: str = "householder") -> tuple[jax.Array, jax.Array]:
    """Orthonormalise the columns of ``L`` (``(..., 3, 3)``): ``L = Q @ U`` with ``U`` upper triangular, ``diag(U) >= 0``.

    ``method`` as in :func:`decompose_linear`; ``Q`` may be improper (``det Q = sign det L``). This is
    the gem's Gram–Schmidt step, exposed to compare the three methods' loss of orthogonality.
    """
    _check_method(method, "z")
    L = _linear(L)
    return _orthogonalize_core(L, method)


@functools.partial(jax.jit, static_argnums=(1,))
def _orthogonalize_core(L, method):
    e = _pow2_exponent(L)[..., None, None]
    Rrow, U = _orthogonalize_rowvec(_times_pow2(jnp.swapaxes(L, -1, -2), -e), method)
    return jnp.swapaxes(Rrow, -1, -2), _times_pow2(U, e)
