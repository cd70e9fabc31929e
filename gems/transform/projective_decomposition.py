"""Decomposing projective transformations into affine, pure projective and perspective factors (GG III.2).

Goldman's gem (GG III.2, pp. 98–107) splits a projective map of 3-space into an affine map and a
*pure projective* map, and a singular one into an affine map and a *perspective projection* (from an
eye point onto a plane), in either order. The affine factor is then taken apart by GG III.3
(:mod:`gems.transform.affine_decomposition`).

Conventions. The gem multiplies *row* vectors, ``P*_new = P* M_row`` with
``M_row = [[L, Nᵗ], [T, d]]``. This package uses *column* vectors: a homogeneous point
``(x, y, z, 1)`` is multiplied on the left, ``p_new = M @ p``, with the transpose

    M = [[L, t], [nᵀ, d]],     p ↦ (L p + t) / (n · p + d),

(``L`` here is the transpose of the gem's ``L``; ``t = Tᵗ``, ``n = Nᵗ``). A product of factors is
written right to left, so the gem's "affine * projective" (affine first) is ``M = M* @ A`` here. The
function names say the order of *application*, which is the same in both conventions. The gem's own
row-vector formulas are kept in the private ``*_rowvec`` functions and transposed at the boundary.

Planes are pairs ``(normal, offset)`` meaning ``{p : normal · p = offset}``.

Beside Goldman's factorisations the module has the one every computer-vision text uses for a 3x4 camera
matrix, ``P = λ K [R | t]`` by an RQ decomposition (:func:`camera_rq`), and the condition number of the
linear block, which bounds the accuracy of all of them (:func:`linear_condition`).

References: Goldman, GG III.2 (1992); Goldman, "Matrices and transformations", Graphics Gems (1990)
(the perspective matrix); Thomas, "Decomposing a matrix into simple transformations", Graphics Gems II
(1991); Hartley and Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed. (2004), §6.2.4 (RQ).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_trailing_shape, is_concrete
from gems.safe_math import safe_norm

__all__ = [
    "split_blocks",
    "assemble",
    "apply_projective",
    "perspective_matrix",
    "ProjectiveFactors",
    "affine_then_projective",
    "PerspectiveFactors",
    "perspective_then_affine",
    "affine_then_perspective",
    "linear_condition",
    "CameraFactors",
    "camera_rq",
]


def _matrix(M, name="M") -> jax.Array:
    M = as_float(M, name)
    check_trailing_shape(M, (4, 4), name)
    return M


def _T(X):
    return jnp.swapaxes(X, -1, -2)


def _norm(x, axis=-1):
    """Euclidean norm along ``axis``, scaled by ``max |x|`` so that it neither overflows nor underflows
    (``|x|²`` does for ``|x|`` beyond about 1e154 or below 1e-154), with gradient 0 instead of NaN at ``x = 0``."""
    m = jax.lax.stop_gradient(jnp.max(jnp.abs(x), axis=axis, keepdims=True))
    m = jnp.where(m > 0, m, jnp.ones_like(m))
    return jnp.squeeze(m, axis) * safe_norm(x / m, axis=axis)


def _np_norm(x, axis=-1):
    """NumPy twin of :func:`_norm` for the eager checks (``axis`` an int or a tuple of ints)."""
    x = np.asarray(x)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = np.max(np.abs(x), axis=axis, keepdims=True)
        m = np.where(m > 0, m, 1.0)
        return np.squeeze(m, axis) * np.linalg.norm(x / m, axis=axis)


def split_blocks(M) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """``(L (..., 3, 3), t (..., 3), n (..., 3), d (...))`` of a column-vector ``M = [[L, t], [nᵀ, d]]``."""
    M = _matrix(M)
    return M[..., :3, :3], M[..., :3, 3], M[..., 3, :3], M[..., 3, 3]


def assemble(L, t, n, d) -> jax.Array:
    """Inverse of :func:`split_blocks`: ``[[L, t], [nᵀ, d]]``, shape ``(..., 4, 4)``; batch shapes broadcast."""
    L, t, n, d = as_float(L, "L"), as_float(t, "t"), as_float(n, "n"), as_float(d, "d")
    check_trailing_shape(L, (3, 3), "L")
    check_trailing_shape(t, (3,), "t")
    check_trailing_shape(n, (3,), "n")
    batch = jnp.broadcast_shapes(L.shape[:-2], t.shape[:-1], n.shape[:-1], d.shape)
    dt = jnp.result_type(L, t, n, d)
    L = jnp.broadcast_to(L, batch + (3, 3)).astype(dt)
    t = jnp.broadcast_to(t, batch + (3,)).astype(dt)
    n = jnp.broadcast_to(n, batch + (3,)).astype(dt)
    d = jnp.broadcast_to(d, batch).astype(dt)
    top = jnp.concatenate([L, t[..., :, None]], axis=-1)
    bottom = jnp.concatenate([n, d[..., None]], axis=-1)[..., None, :]
    return jnp.concatenate([top, bottom], axis=-2)


def apply_projective(M, p) -> jax.Array:
    """Map points ``p`` (``(..., 3)``) by ``M`` (``(..., 4, 4)``), with the homogeneous divide.

    ``(L p + t) / (n · p + d)``. Points that ``M`` sends to infinity (denominator 0) come out as
    ``±inf`` or NaN, as in IEEE division.
    """
    M = _matrix(M)
    p = as_float(p, "p")
    check_trailing_shape(p, (3,), "p")
    h = jnp.einsum("...ij,...j->...i", M[..., :, :3], p) + M[..., :, 3]
    return h[..., :3] / h[..., 3:]


# ---------------------------------------------------------------------------------------------
# perspective projections


def _perspective_rowvec(e, ew, n, c):
    """The perspective matrix in the gem's row-vector form, from the eye ``(e, ew)`` onto ``{X : X·n = c}``.

    ``[[(c ew - e·n) I + n ⊗ e, ew nᵗ], [-c e, -e·n]]``; for ``ew = 0`` the parallel projection along
    ``e``. (GG III.2 refers to Goldman 1990 for this matrix; it is derived in the chapter.)
    """
    en = jnp.sum(e * n, axis=-1)
    top = (c * ew - en)[..., None, None] * jnp.eye(3, dtype=e.dtype) + n[..., :, None] * e[..., None, :]
    top = jnp.concatenate([top, (ew[..., None] * n)[..., :, None]], axis=-1)
    bottom = jnp.concatenate([-c[..., None] * e, -en[..., None]], axis=-1)[..., None, :]
    return jnp.concatenate([top, bottom], axis=-2)


def perspective_matrix(eye, normal, offset) -> jax.Array:
    """The perspective projection from ``eye`` onto the plane ``{p : normal · p = offset}``, column form.

    Parameters
    ----------
    eye : (..., 3) point, or (..., 4) homogeneous point ``(e, e_w)``
        The centre of projection; ``e_w = 0`` is a direction and gives the parallel projection along it.
    normal : (..., 3)
        Plane normal (any length).
    offset : (...)
        Plane offset ``c``.

    Returns
    -------
    (..., 4, 4)
        ``[[(c e_w - e·n) I + e nᵀ, -c e], [e_w nᵀ, -e·n]]``: fixes every point of the plane, maps every
        other point ``p`` to where the line from the eye through ``p`` meets the plane, and sends the eye
        itself to the homogeneous zero vector. It satisfies ``R @ R = (c e_w - e·n) R``.

    Raises
    ------
    ValueError
        Outside ``jit``, when ``normal`` is zero or the eye lies on the plane (``c e_w = e·n`` to rounding,
        ``|c e_w - e·n| <= 8 eps (|c e_w| + |e| |n|)``; for ``e_w = 0``, a direction parallel to the plane):
        the matrix would have rank ≤ 1 and project nothing. Under ``jit`` nothing is checked.

    Notes
    -----
    The line from ``e`` through ``p`` meets the plane at ``e + λ (p - e)`` with
    ``λ = (c - n·e) / (n·p - n·e)``; clearing the denominator gives the matrix. GG III.2 (p. 103) does
    not print it and refers to Goldman, "Matrices and transformations" (Graphics Gems, 1990).

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> R = perspective_matrix(jnp.array([0.0, 0.0, 5.0]), jnp.array([0.0, 0.0, 1.0]), 0.0)
    >>> [round(float(x), 6) + 0.0 for x in apply_projective(R, jnp.array([1.0, 2.0, 2.5]))]
    [2.0, 4.0, 0.0]
    """
    e = as_float(eye, "eye")
    if e.ndim < 1 or e.shape[-1] not in (3, 4):
        raise ValueError(f"eye must have shape (..., 3) or (..., 4), got {tuple(e.shape)}")
    n = as_float(normal, "normal")
    check_trailing_shape(n, (3,), "normal")
    c = as_float(offset, "offset")
    if e.shape[-1] == 4:
        e, ew = e[..., :3], e[..., 3]
    else:
        ew = jnp.ones_like(e[..., 0])
    batch = jnp.broadcast_shapes(e.shape[:-1], n.shape[:-1], c.shape)
    dt = jnp.result_type(e, n, c)
    e, ew = jnp.broadcast_to(e, batch + (3,)).astype(dt), jnp.broadcast_to(ew, batch).astype(dt)
    n, c = jnp.broadcast_to(n, batch + (3,)).astype(dt), jnp.broadcast_to(c, batch).astype(dt)
    if is_concrete(e, ew, n, c):
        en, nn = np.asarray(e, np.float64), np.asarray(n, np.float64)
        cw = np.asarray(c, np.float64) * np.asarray(ew, np.float64)
        k = cw - np.sum(en * nn, axis=-1)
        size = np.abs(cw) + np.linalg.norm(en, axis=-1) * np.linalg.norm(nn, axis=-1)
        finite = np.isfinite(k) & np.isfinite(size)
        if np.any(finite & ~np.any(nn != 0, axis=-1)):
            raise ValueError("normal must be nonzero: the plane normal . p = offset needs a normal")
        if np.any(finite & (np.abs(k) <= 8 * np.finfo(np.dtype(dt)).eps * size)):
            raise ValueError(
                "the eye lies on the plane (offset * e_w = eye . normal): the perspective from it onto the plane "
                "has rank <= 1 and projects nothing"
            )
    return _T(_perspective_rowvec(e, ew, n, c))


# ---------------------------------------------------------------------------------------------
# decomposition 2: affine, then pure projective


class ProjectiveFactors(NamedTuple):
    """``M = projective @ affine`` (apply the affine map first), GG III.2's second decomposition.

    Attributes
    ----------
    affine : (..., 4, 4)
        ``[[L, t], [0, 1]]``.
    projective : (..., 4, 4)
        The pure projective map ``[[I, 0], [Ωᵀ, d*]]``: ``q ↦ q / (Ω · q + d*)``.
    omega : (..., 3)
        ``Ω`` with ``Lᵀ Ω = n`` (the gem's ``L Ωᵗ = Nᵗ``).
    d_star : (...)
        ``d* = d - t · Ω``; ``det M = det L · d*``.
    residual : (...)
        ``|Lᵀ Ω - n|``: zero when ``n`` lies in the image of ``Lᵀ`` (always, for nonsingular ``L``).
        Computed without overflow or underflow, with gradient 0 (not NaN) where it is 0.

    The pure projective map fixes the plane ``Ω · q = 1 - d*`` pointwise, sends the plane
    ``Ω · q = -d*`` to infinity and the plane at infinity onto ``Ω · q = 1``.
    """

    affine: jax.Array
    projective: jax.Array
    omega: jax.Array
    d_star: jax.Array
    residual: jax.Array


def _affine_projective_rowvec(Mrow, rcond):
    """The gem's product formula (p. 100) on ``Mrow = [[L, Nᵗ], [T, d]]``: returns ``(A, M*, Ω, d*, res)``.

    ``[[L, Nᵗ], [T, d]] = [[L, 0], [T, 1]] [[I, Ωᵗ], [0, d - T Ωᵗ]]`` with ``L Ωᵗ = Nᵗ``.
    """
    L, N, T, d = Mrow[..., :3, :3], Mrow[..., :3, 3], Mrow[..., 3, :3], Mrow[..., 3, 3]
    if rcond is None:
        omega = jnp.linalg.solve(L, N[..., :, None])[..., 0]
    else:
        omega = jnp.einsum("...ij,...j->...i", jnp.linalg.pinv(L, rtol=rcond), N)
    res = _norm(jnp.einsum("...ij,...j->...i", L, omega) - N, axis=-1)
    d_star = d - jnp.sum(T * omega, axis=-1)
    z = jnp.zeros_like(N)
    A = jnp.concatenate([jnp.concatenate([L, z[..., :, None]], -1), jnp.concatenate([T, jnp.ones_like(d)[..., None]], -1)[..., None, :]], -2)
    eye = jnp.broadcast_to(jnp.eye(3, dtype=L.dtype), L.shape)
    Ms = jnp.concatenate([jnp.concatenate([eye, omega[..., :, None]], -1), jnp.concatenate([z, d_star[..., None]], -1)[..., None, :]], -2)
    return A, Ms, omega, d_star, res


def _tol(x, rtol):
    return float(np.sqrt(np.finfo(np.asarray(x).dtype).eps)) if rtol is None else rtol


@jax.jit
def _condition_core(M):
    sv = jnp.linalg.svd(M[..., :3, :3], compute_uv=False)
    return jnp.where(sv[..., -1] > 0, sv[..., 0] / jnp.where(sv[..., -1] > 0, sv[..., -1], 1.0), jnp.inf)


def linear_condition(M) -> jax.Array:
    """The 2-norm condition number ``σ_max(L) / σ_min(L)`` of the linear block of ``M`` (``inf`` if singular).

    Parameters
    ----------
    M : array_like, shape (..., 4, 4)

    Returns
    -------
    (...)
        ``cond(L)``. It is the accuracy estimate of every factorisation here: each solves a linear system
        with ``L`` (``Lᵀ Ω = n``, ``L e = -t``), so the factors, and the product rebuilt from them, carry a
        relative error of order ``cond(L) · eps`` (a bound, usually pessimistic by a small factor).

    Notes
    -----
    :func:`affine_then_projective` accepts any nonsingular ``L`` (its refusal test looks only at the
    residual of the solve, which a backward-stable solve keeps small even when the solution is
    inaccurate): with ``L = Q diag(1, 1, σ) Qᵀ`` the rebuilt product is off by 1e-8 to 1e-7 at ``σ = 1e-10``
    and 1e-3 at ``σ = 1e-14``, in line with ``cond(L) eps``. Check ``linear_condition`` when that matters.
    :func:`perspective_then_affine` and :func:`affine_then_perspective` refuse ``cond(L) > 1 / rtol``.
    An estimate, not meant to be differentiated (it is not differentiable where singular values coincide,
    e.g. at ``L = I``).
    """
    M = _matrix(M)
    return _condition_core(M)


def affine_then_projective(M, *, rcond=None, rtol=None) -> ProjectiveFactors:
    """GG III.2's second decomposition: an affine map followed by a pure projective map.

    Parameters
    ----------
    M : array_like, shape (..., 4, 4)
        Column-vector projective matrices ``[[L, t], [nᵀ, d]]``.
    rcond : float, optional
        ``None`` (default) solves ``Lᵀ Ω = n`` directly, which needs a nonsingular ``L``. A number
        uses the pseudo-inverse with that relative cut-off instead, so a singular ``L`` works as long
        as ``n`` is in the image of ``Lᵀ`` (p. 100).
    rtol : float, optional
        Outside ``jit``, raise ``ValueError`` when ``residual > rtol (|n| + |L| |Ω|)``, i.e. when
        ``n`` is not in the image of ``Lᵀ`` (or ``L`` is singular and ``rcond`` is ``None``).
        Default ``sqrt(eps)``.

    Returns
    -------
    ProjectiveFactors
        ``affine``, ``projective`` ``(..., 4, 4)`` with ``M = projective @ affine``; ``omega (..., 3)``,
        ``d_star (...)``, ``residual (...)``.

    Notes
    -----
    Under ``jit`` nothing is checked: a singular ``L`` with ``rcond=None`` gives inf/NaN, and with
    ``rcond`` set a ``n`` outside the image gives the least-squares ``Ω`` and a nonzero ``residual``.
    Matrices with NaN or inf entries are not refused, even eagerly: they propagate to NaN factors.
    Differentiable in ``M`` where ``L`` is nonsingular (a linear solve).

    Accuracy: a nearly singular ``L`` is *not* refused (the residual test passes), but ``Ω``, ``d*`` and
    the rebuilt product lose digits in proportion to the condition number of ``L``: the relative error is
    below about ``cond(L) · eps``. :func:`linear_condition` returns ``cond(L)``; check it when ``L`` may be
    close to singular. The factorisation is exact for every scale of ``M`` (no normalisation is needed:
    ``Ω`` does not change with the scale and ``d*`` scales with it).

    ``det M = det L · d*`` (the Schur complement of ``L``), so for nonsingular ``L`` the map ``M`` is
    singular exactly when ``d* = 0``; the projective factor is then the perspective projection from
    the origin onto the plane ``Ω · q = 1`` (p. 102).
    """
    M = _matrix(M)
    A, Ms, omega, d_star, res = _affine_projective_core(M, None if rcond is None else float(rcond))
    if is_concrete(M):
        Mn = np.asarray(M)
        Ln, n = Mn[..., :3, :3], Mn[..., 3, :3]
        with np.errstate(invalid="ignore", over="ignore"):
            scale = _np_norm(n) + _np_norm(Ln, axis=(-2, -1)) * _np_norm(np.asarray(omega))
            bad = np.isfinite(Mn).all((-2, -1)) & ~(np.asarray(res) <= _tol(Mn, rtol) * scale)
        if np.any(bad):
            raise ValueError(
                "n is not in the image of L^T (or L is singular): M has no affine * pure-projective "
                "factorisation" + ("" if rcond is not None else "; pass rcond to allow a singular L")
            )
    return ProjectiveFactors(A, Ms, omega, d_star, res)


@functools.partial(jax.jit, static_argnums=(1,))
def _affine_projective_core(M, rcond):
    A, Ms, omega, d_star, res = _affine_projective_rowvec(_T(M), rcond)
    return _T(A), _T(Ms), omega, d_star, res


# ---------------------------------------------------------------------------------------------
# decompositions 3 and 4: perspective and affine, in either order


class PerspectiveFactors(NamedTuple):
    """A singular projective map as a perspective projection and an affine map.

    For :func:`perspective_then_affine`, ``M = affine @ perspective``; for
    :func:`affine_then_perspective`, ``M = perspective @ affine``. In both,
    ``perspective == perspective_matrix(eye, plane_normal, plane_offset)`` (up to rounding).

    Attributes
    ----------
    perspective : (..., 4, 4)
        The perspective projection from ``eye`` onto ``{p : plane_normal · p = plane_offset}``.
    affine : (..., 4, 4)
        ``[[L / s, t / s], [0, 1]]`` where ``s`` is the scale of the plane (``s = 1``: the gem's ``[[L, t], [0, 1]]``).
    eye : (..., 3)
        Centre of projection (a point; it cannot be at infinity when ``L`` is nonsingular).
    plane_normal : (..., 3)
    plane_offset : (...)
    d_star : (...)
        ``d - t · L⁻ᵀ n``; the factorisation is exact when it is 0 (``M`` singular).
    """

    perspective: jax.Array
    affine: jax.Array
    eye: jax.Array
    plane_normal: jax.Array
    plane_offset: jax.Array
    d_star: jax.Array


@jax.jit
def _eye_core(M):
    L, t, n, d = split_blocks(M)
    e = -jnp.linalg.solve(L, t[..., :, None])[..., 0]
    omega = jnp.linalg.solve(_T(L), n[..., :, None])[..., 0]
    d_star = d - jnp.sum(t * omega, axis=-1)
    return L, t, n, d, e, omega, d_star


def _eye_and_plane(M, rtol):
    """Eye ``E = (-L⁻¹ t, 1)`` (``M E = 0``), ``Ω = L⁻ᵀ n``, ``d*``, and the eager checks."""
    L, t, n, d, e, omega, d_star = _eye_core(M)
    if is_concrete(M):
        Mn = np.asarray(M)
        Ln = Mn[..., :3, :3]
        finite = np.isfinite(Mn).all((-2, -1))
        sv = np.linalg.svd(np.where(finite[..., None, None], Ln, 0.0), compute_uv=False)
        tol = _tol(M, rtol)
        bad = finite & ~(sv[..., -1] > tol * sv[..., 0])
        if np.any(bad):
            with np.errstate(divide="ignore"):
                cond = float(np.max(np.where(bad, sv[..., 0] / sv[..., -1], 0.0)))
            raise ValueError(
                "L (the upper-left 3x3 block) must be nonsingular for a perspective factor, and it is singular "
                f"or too ill-conditioned (cond(L) = {cond:.3g} > 1/rtol = {1 / tol:.3g}): the eye -L^-1 t would carry a relative "
                "error of about cond(L) eps (a plane through or near the origin, an eye very far away or "
                "very near its plane); pass a smaller rtol to accept it"
            )
        if np.any(finite & ~np.any(Mn[..., 3, :] != 0, axis=-1)):
            raise ValueError(
                "the last row (n, d) of M is zero: M sends every point to infinity (the perspective would be onto "
                "the plane at infinity), so it has no perspective factor onto a finite plane"
            )
        tn, on = Mn[..., :3, 3], np.asarray(omega, Mn.dtype)
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            if rtol is None:  # rounding level: d* = d - t . Omega, with Omega = L^-T n good to about cond(L) eps
                cond_l = np.where(finite, sv[..., 0] / np.where(sv[..., -1] > 0, sv[..., -1], 1.0), 1.0)
                scale = np.abs(Mn[..., 3, 3]) + _np_norm(tn) * _np_norm(on)
                limit = _D_STAR_ULPS * np.finfo(Mn.dtype).eps * cond_l * scale
            else:
                limit = tol * (np.abs(Mn[..., 3, 3]) + np.abs(np.sum(tn * on, axis=-1)))
            bad = finite & ~(np.abs(np.asarray(d_star)) <= np.maximum(limit, np.finfo(Mn.dtype).tiny))
        if np.any(bad):
            raise ValueError(
                "M is not singular (d* = d - t.L^-T n != 0, and det M = det L * d*): it has no perspective "
                "factor; use affine_then_projective"
            )
    return L, t, n, d, e, omega, d_star


_D_STAR_ULPS = 8  # the default singularity test: |d*| <= 8 eps cond(L) (|d| + |t| |Omega|)


def _default_scale(L, n, d):
    """``sign(det L) |(n, d)|`` (1 where ``(n, d) = 0``): the default plane ``n · p + d = s``.

    It is odd in ``M``, ``s(kM) = k s(M)``, so the factors of ``kM`` are those of ``M`` for every ``k != 0``,
    and ``det(L / s) > 0``: the affine factor preserves orientation.
    """
    s = _norm(jnp.concatenate([n, d[..., None]], axis=-1), axis=-1)  # scaled: no overflow at |M| ~ 1e300
    sign = jnp.where(jnp.linalg.slogdet(L)[0] < 0, -1.0, 1.0).astype(L.dtype)  # det L itself over/underflows at |L| ~ 1e±103
    return jnp.where(s > 0, sign * s, jnp.ones_like(s))


def _plane_scale(M, scale):
    """``s``: the plane of the perspective factor is ``n · p + d = s``; ``None`` (the default) is left to the core."""
    if scale is None:
        return None
    s = as_float(scale, "scale")
    if is_concrete(s) and not np.all(np.isfinite(np.asarray(s)) & (np.asarray(s) != 0)):
        raise ValueError(f"scale must be a nonzero finite number (the plane is n.p + d = scale), got {np.asarray(s)}")
    return jnp.broadcast_to(s, M.shape[:-2]).astype(M.dtype)


def _affine_of(L, t):
    z = jnp.zeros_like(t)
    return assemble(L, t, z, jnp.ones_like(t[..., 0]))


def _unit_perspective(e, nu):
    """``perspective_matrix(e, ν, 1 + ν·e)``, built with ``c - ν·e = 1`` exactly (no cancellation)."""
    en = jnp.sum(nu * e, axis=-1)
    top = jnp.eye(3, dtype=e.dtype) + e[..., :, None] * nu[..., None, :]
    top = jnp.concatenate([top, (-(1 + en))[..., None, None] * e[..., :, None]], axis=-1)
    bottom = jnp.concatenate([nu, -en[..., None]], axis=-1)[..., None, :]
    return jnp.concatenate([top, bottom], axis=-2)


def perspective_then_affine(M, *, rtol=None, scale=None) -> PerspectiveFactors:
    """GG III.2's third decomposition: a perspective projection followed by an affine map, ``M = A @ R``.

    Parameters
    ----------
    M : array_like, shape (..., 4, 4)
        A singular column-vector projective matrix ``[[L, t], [nᵀ, d]]`` with ``L`` nonsingular.
    rtol : float, optional
        Outside ``jit``, ``ValueError`` unless ``σ_min(L) > rtol σ_max(L)`` (i.e. ``cond(L) < 1/rtol``)
        and ``|d*| <= rtol (|d| + |t · Ω|)``. Default: ``sqrt(eps)`` for the condition number, and for
        ``d*`` the rounding-level test ``|d*| <= 8 eps cond(L) (|d| + |t| |Ω|)`` (``d*`` is computed to
        about ``eps cond(L) (|d| + |t| |Ω|)``; a fixed ``sqrt(eps)`` would accept, in float32, a matrix
        whose ``d*`` is 1e-4 of its size, with factors off by as much). A ``ValueError`` also when the
        last row ``(n, d)`` is zero: such an ``M`` sends every point to infinity and has no perspective
        factor onto a finite plane (under ``jit`` it comes back with ``plane_normal = 0``).
    scale : float or array (...), optional
        ``s``: the plane of the perspective is ``S: n · p + d = s``, on which ``M`` acts as the affine
        factor ``[[L, t], [0, s]]``, i.e. ``[[L/s, t/s], [0, 1]]``. ``scale=1`` is the gem's plane
        ``n · p + d = 1`` (p. 103). The default ``s = sign(det L) |(n, d)|`` normalises ``M``'s last row
        first, with the sign that makes the affine factor orientation-preserving (``det(L/s) > 0``).

    Returns
    -------
    PerspectiveFactors
        ``M = affine @ perspective``: the eye ``E`` with ``M (E, 1) = 0`` (the gem's eigenvector for
        the eigenvalue 0, here in closed form ``E = -L⁻¹ t``), the plane ``n · p = s + n · e``
        (``= s - d`` when ``d* = 0``) and ``affine = [[L/s, t/s], [0, 1]]``.

    Notes
    -----
    Why normalise. The gem's plane ``n · p + d = 1`` compares a fixed 1 with entries that scale with
    ``M``: for ``k M`` the perspective factor holds entries of size ``k`` beside entries of size 1, and
    the product loses about ``log10 k`` digits (``1e12 M`` is rebuilt with a relative error near 1e-4).
    With ``s = sign(det L) |(n, d)|`` the factors of ``k M`` (any ``k != 0``) are those of ``M`` with the
    perspective multiplied by ``k``, and the product is accurate to about ``cond(L) · eps`` at every scale
    that float64 holds, ``|M|`` from 1e-300 to 1e300: ``|(n, d)|`` is computed scaled by ``max |(n, d)|``
    (squaring the entries would overflow beyond about 1e154 and underflow below 1e-154), and the sign of
    ``det L`` is taken from ``slogdet``. The
    planes ``n · p = c`` are all parallel, and the central projection from ``E`` between two of them is a
    homothety, so the choice of ``s`` moves only that homothety from one factor to the other.

    Exact (``affine @ perspective == M`` up to rounding) when ``d* = 0``. Under ``jit`` nothing is
    checked: for a nonsingular ``M`` the product differs from ``M`` in the corner entry by ``-d*``, and
    a singular ``L`` gives inf/NaN. Matrices with NaN or inf entries are not refused, even eagerly: they
    propagate to NaN factors. Differentiable where ``L`` is nonsingular.

    Refusals. Outside ``jit`` a matrix is refused when ``cond(L) >= 1/rtol`` (see
    :func:`linear_condition`). For ``M = A R`` with ``R`` the perspective from ``e`` onto ``ν · p = c``,
    the linear block of ``R`` has the eigenvalues ``k, k, c`` with ``k = c - ν · e``, so
    ``cond(L) >= max(|k/c|, |c/k|)``: a plane through the origin (``c = 0``), an eye very far away
    (``|e|`` = 1e8 for a plane at distance 1) or very near its plane (``|k|`` = 1e-9) is refused at the
    default ``rtol``. A smaller ``rtol`` accepts the matrix, with an error of order ``cond(L) eps``.
    """
    M = _matrix(M)
    L, t, n, d, e, _, d_star = _eye_and_plane(M, rtol)
    return _perspective_then_affine_core(L, t, n, d, e, d_star, _plane_scale(M, scale))


@jax.jit
def _perspective_then_affine_core(L, t, n, d, e, d_star, s):
    s = _default_scale(L, n, d) if s is None else s
    nh = n / s[..., None]
    R = s[..., None, None] * _unit_perspective(e, nh)  # = perspective_matrix(e, n, s + n·e)
    c = s + jnp.sum(n * e, axis=-1)
    return PerspectiveFactors(R, _affine_of(L / s[..., None, None], t / s[..., None]), e, n, c, d_star)


def affine_then_perspective(M, *, rtol=None, scale=None) -> PerspectiveFactors:
    """GG III.2's fourth decomposition: an affine map followed by a perspective projection, ``M = R' @ A``.

    The standard modelling-then-viewing order. The eye is ``A(E)`` and the plane ``A(S)``, the images
    under the affine factor of the third decomposition's eye and plane (p. 104).

    Parameters
    ----------
    M, rtol, scale
        As in :func:`perspective_then_affine` (the same affine factor ``[[L/s, t/s], [0, 1]]``).

    Returns
    -------
    PerspectiveFactors
        ``M = perspective @ affine``; ``eye = (L e + t)/s`` and the plane ``(s Ω) · q = s c'`` with
        ``Ω = L⁻ᵀ n`` and ``c' = 1 + (n · e + Ω · t)/s``: the image of ``S``. In exact arithmetic the eye is
        the origin and ``c' = 1``.

    Notes
    -----
    When ``d* = 0`` the eye ``A(E)`` is the origin and the plane is ``Ω · q = 1``, so this is the second
    decomposition (:func:`affine_then_projective`) with ``d* = 0``, up to the scale ``s``: with
    ``scale=1`` the factors are equal, otherwise ``perspective`` is ``s`` times the second
    decomposition's projective factor. No eigenvector is needed. The eye and plane are computed here
    from their definitions, so the two can be compared; the refusals are those of
    :func:`perspective_then_affine`.
    """
    M = _matrix(M)
    return _affine_then_perspective_core(*_eye_and_plane(M, rtol), _plane_scale(M, scale))


@jax.jit
def _affine_then_perspective_core(L, t, n, d, e, omega, d_star, s):
    s = _default_scale(L, n, d) if s is None else s
    Lh, th = L / s[..., None, None], t / s[..., None]
    eye = jnp.einsum("...ij,...j->...i", Lh, e) + th
    c = 1 + (jnp.sum(n * e, axis=-1) + jnp.sum(omega * t, axis=-1)) / s  # A(S): n·p = s + n·e, mapped by A
    R = perspective_matrix(eye, s[..., None] * omega, s * c)
    return PerspectiveFactors(R, _affine_of(Lh, th), eye, s[..., None] * omega, s * c, d_star)


# ---------------------------------------------------------------------------------------------
# the camera matrix P = λ K [R | t]: RQ decomposition


class CameraFactors(NamedTuple):
    """``P = scale · K @ [R | t]``, the computer-vision factorisation of a 3x4 camera matrix.

    Attributes
    ----------
    K : (..., 3, 3)
        Intrinsics: upper triangular with a positive diagonal and ``K[2, 2] = 1`` (focal lengths, skew,
        principal point, in the units of ``P``'s image).
    R : (..., 3, 3)
        Rotation (``det R = +1``), world to camera.
    t : (..., 3)
        Translation, world to camera: a world point ``X`` is at ``R X + t`` in camera coordinates.
    scale : (...)
        ``λ``, possibly negative: ``P`` is defined up to scale.
    center : (...), 3
        The camera centre ``C = -Rᵀ t``, with ``P (C, 1) = 0``.
    """

    K: jax.Array
    R: jax.Array
    t: jax.Array
    scale: jax.Array
    center: jax.Array


def _rq3(H):
    """``H = U Q``, ``U`` upper triangular, ``Q`` orthogonal, from the QR decomposition of ``(J H)ᵀ`` (``J`` flips)."""
    Q0, R0 = jnp.linalg.qr(_T(H[..., ::-1, :]))
    return _T(R0)[..., ::-1, ::-1], _T(Q0)[..., ::-1, :]


@jax.jit
def _camera_core(P):
    H, p4 = P[..., :3], P[..., 3]
    sigma = jnp.where(jnp.linalg.det(H) < 0, -1.0, 1.0).astype(P.dtype)
    U, Q = _rq3(sigma[..., None, None] * H)
    D = jnp.where(jnp.diagonal(U, axis1=-2, axis2=-1) < 0, -1.0, 1.0).astype(P.dtype)
    K0 = U * D[..., None, :]
    R = D[..., :, None] * Q
    t = jax.scipy.linalg.solve_triangular(K0, (sigma[..., None] * p4)[..., None], lower=False)[..., 0]
    k22 = K0[..., 2, 2]
    K = (K0 / k22[..., None, None]).at[..., 2, 2].set(1.0)
    center = -jnp.einsum("...ji,...j->...i", R, t)
    return CameraFactors(K, R, t, sigma * k22, center)


def camera_rq(P) -> CameraFactors:
    """Factor a 3x4 camera matrix as ``P = λ K [R | t]`` by an RQ decomposition of its left 3x3 block.

    Parameters
    ----------
    P : array_like, shape (..., 3, 4)
        A finite projective camera (column vectors: image point ``x ~ P (X, 1)``) whose left block
        ``H = P[..., :3]`` is nonsingular.

    Returns
    -------
    CameraFactors
        ``K (..., 3, 3)`` upper triangular with positive diagonal and ``K[2, 2] = 1``, ``R (..., 3, 3)``
        with ``det R = +1``, ``t (..., 3)``, ``scale (...)`` and ``center (..., 3)``, with
        ``P = scale K [R | t]`` and ``P (center, 1) = 0``.

    Notes
    -----
    ``H = λ K R`` with ``K`` upper triangular and ``R`` orthogonal is an RQ decomposition, obtained here
    from the QR decomposition of ``(J H)ᵀ`` where ``J`` reverses the rows: ``(J H)ᵀ = Q₀ R₀`` gives
    ``H = (J R₀ᵀ J)(J Q₀ᵀ)``. It is unique once the signs are fixed: the sign of ``λ`` is that of
    ``det H`` (so that ``det R = +1``), and a diagonal ``D = ±1`` makes the diagonal of ``K`` positive.
    Then ``t = (λ K)⁻¹ p₄``. This is the standard decomposition of Hartley and Zisserman (2004, §6.2.4);
    as a 4x4 map that repeats ``P``'s last row, ``(u, v, w, w)``, the camera is singular and its
    Goldman eye (:func:`perspective_then_affine`) is ``center``.

    Outside ``jit`` a numerically singular ``H`` (``σ_min <= 100 eps σ_max``: an affine camera, centre at
    infinity) raises ``ValueError``; under ``jit`` it gives inf/NaN. NaN or inf entries are not refused:
    they propagate. Differentiable where ``H`` is nonsingular. The relative accuracy is about
    ``cond(H) eps``.

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> f = camera_rq(jnp.array([[800.0, 0, 320, 0], [0, 800, 240, 0], [0, 0, 1, 5]]))
    >>> [round(float(x), 6) for x in f.t], round(float(f.scale), 6)
    ([-2.0, -1.5, 5.0], 1.0)
    """
    P = as_float(P, "P")
    check_trailing_shape(P, (3, 4), "P")
    if is_concrete(P):
        Pn = np.asarray(P)
        finite = np.isfinite(Pn).all((-2, -1))
        sv = np.linalg.svd(np.where(finite[..., None, None], Pn[..., :3], 0.0), compute_uv=False)
        if np.any(finite & ~(sv[..., -1] > 100 * np.finfo(Pn.dtype).eps * sv[..., 0])):
            raise ValueError(
                "P[..., :3] is singular: the camera centre is at infinity (an affine camera), so P has no "
                "K [R | t] factorisation with a finite centre"
            )
    return _camera_core(P)
