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

References: Goldman, GG III.2 (1992); Goldman, "Matrices and transformations", Graphics Gems (1990)
(the perspective matrix); Thomas, "Decomposing a matrix into simple transformations", Graphics Gems II
(1991).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_trailing_shape, is_concrete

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
]


def _matrix(M, name="M") -> jax.Array:
    M = as_float(M, name)
    check_trailing_shape(M, (4, 4), name)
    return M


def _T(X):
    return jnp.swapaxes(X, -1, -2)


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
        itself to the homogeneous zero vector. It satisfies ``R @ R = (c e_w - e·n) R``. The eye must not
        lie on the plane (then ``c e_w = e·n`` and the matrix has rank ≤ 1; nothing is checked).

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
    res = jnp.linalg.norm(jnp.einsum("...ij,...j->...i", L, omega) - N, axis=-1)
    d_star = d - jnp.sum(T * omega, axis=-1)
    z = jnp.zeros_like(N)
    A = jnp.concatenate([jnp.concatenate([L, z[..., :, None]], -1), jnp.concatenate([T, jnp.ones_like(d)[..., None]], -1)[..., None, :]], -2)
    eye = jnp.broadcast_to(jnp.eye(3, dtype=L.dtype), L.shape)
    Ms = jnp.concatenate([jnp.concatenate([eye, omega[..., :, None]], -1), jnp.concatenate([z, d_star[..., None]], -1)[..., None, :]], -2)
    return A, Ms, omega, d_star, res


def _tol(x, rtol):
    return float(np.sqrt(np.finfo(np.asarray(x).dtype).eps)) if rtol is None else rtol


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
    Differentiable in ``M`` where ``L`` is nonsingular (a linear solve).

    ``det M = det L · d*`` (the Schur complement of ``L``), so for nonsingular ``L`` the map ``M`` is
    singular exactly when ``d* = 0``; the projective factor is then the perspective projection from
    the origin onto the plane ``Ω · q = 1`` (p. 102).
    """
    M = _matrix(M)
    A, Ms, omega, d_star, res = _affine_projective_core(M, None if rcond is None else float(rcond))
    if is_concrete(M):
        Mn = np.asarray(M)
        Ln, n = Mn[..., :3, :3], Mn[..., 3, :3]
        scale = np.linalg.norm(n, axis=-1) + np.linalg.norm(Ln, axis=(-2, -1)) * np.linalg.norm(np.asarray(omega), axis=-1)
        with np.errstate(invalid="ignore"):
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
    :func:`affine_then_perspective`, ``M = perspective @ affine``.

    Attributes
    ----------
    perspective : (..., 4, 4)
        The perspective projection from ``eye`` onto ``{p : plane_normal · p = plane_offset}``.
    affine : (..., 4, 4)
        ``[[L, t], [0, 1]]``.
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
    """Eye ``E = (-L⁻¹ t, 1)`` (``M E = 0``), the plane ``S: n · p = 1 - d``, and the checks."""
    L, t, n, d, e, omega, d_star = _eye_core(M)
    if is_concrete(M):
        Mn = np.asarray(M)
        Ln = Mn[..., :3, :3]
        finite = np.isfinite(Mn).all((-2, -1))
        sv = np.linalg.svd(np.where(finite[..., None, None], Ln, 0.0), compute_uv=False)
        tol = _tol(M, rtol)
        if np.any(finite & ~(sv[..., -1] > tol * sv[..., 0])):
            raise ValueError("L (the upper-left 3x3 block) must be nonsingular for a perspective factor")
        scale = np.abs(Mn[..., 3, 3]) + np.abs(np.sum(Mn[..., :3, 3] * np.asarray(omega), axis=-1))
        with np.errstate(invalid="ignore"):
            bad = finite & ~(np.abs(np.asarray(d_star)) <= tol * np.maximum(scale, np.finfo(Mn.dtype).tiny))
        if np.any(bad):
            raise ValueError(
                "M is not singular (d* = d - t.L^-T n != 0, and det M = det L * d*): it has no perspective "
                "factor; use affine_then_projective"
            )
    return L, t, n, d, e, omega, d_star


def _affine_of(L, t):
    z = jnp.zeros_like(t)
    return assemble(L, t, z, jnp.ones_like(t[..., 0]))


def perspective_then_affine(M, *, rtol=None) -> PerspectiveFactors:
    """GG III.2's third decomposition: a perspective projection followed by an affine map, ``M = A @ R``.

    Parameters
    ----------
    M : array_like, shape (..., 4, 4)
        A singular column-vector projective matrix ``[[L, t], [nᵀ, d]]`` with ``L`` nonsingular.
    rtol : float, optional
        Outside ``jit``, ``ValueError`` unless ``σ_min(L) > rtol σ_max(L)`` and
        ``|d*| <= rtol (|d| + |t · Ω|)``. Default ``sqrt(eps)``.

    Returns
    -------
    PerspectiveFactors
        ``M = affine @ perspective``: the eye ``E`` with ``M (E, 1) = 0`` (the gem's eigenvector for
        the eigenvalue 0, here in closed form ``E = -L⁻¹ t``) and the plane ``S: n · p = 1 - d`` on which
        ``M`` acts as the affine map (p. 103).

    Notes
    -----
    Exact (``affine @ perspective == M`` up to rounding) when ``d* = 0``. Under ``jit`` nothing is
    checked: for a nonsingular ``M`` the product differs from ``M`` in the corner entry by ``d*``, and a
    singular ``L`` gives inf/NaN. Differentiable where ``L`` is nonsingular.
    """
    M = _matrix(M)
    L, t, n, d, e, _, d_star = _eye_and_plane(M, rtol)
    return _perspective_then_affine_core(L, t, n, d, e, d_star)


@jax.jit
def _perspective_then_affine_core(L, t, n, d, e, d_star):
    c = 1 - d
    R = perspective_matrix(e, n, c)
    return PerspectiveFactors(R, _affine_of(L, t), e, n, c, d_star)


def affine_then_perspective(M, *, rtol=None) -> PerspectiveFactors:
    """GG III.2's fourth decomposition: an affine map followed by a perspective projection, ``M = R' @ A``.

    The standard modelling-then-viewing order. The eye is ``A(E)`` and the plane ``A(S)``, the images
    under the affine factor of the third decomposition's eye and plane (p. 104).

    Parameters
    ----------
    M, rtol
        As in :func:`perspective_then_affine`.

    Returns
    -------
    PerspectiveFactors
        ``M = perspective @ affine``; ``eye = L E + t`` and the plane ``Ω · q = 1 - d*`` (``Ω = L⁻ᵀ n``),
        the image of ``n · p = 1 - d``.

    Notes
    -----
    When ``d* = 0`` the eye ``A(E)`` is the origin and the plane is ``Ω · q = 1``, so this is the second
    decomposition (:func:`affine_then_projective`) with ``d* = 0``: no eigenvector is needed. The eye and
    plane are computed here from their definitions, so the two can be compared.
    """
    M = _matrix(M)
    return _affine_then_perspective_core(*_eye_and_plane(M, rtol))


@jax.jit
def _affine_then_perspective_core(L, t, n, d, e, omega, d_star):
    eye = jnp.einsum("...ij,...j->...i", L, e) + t
    c = (1 - d) + jnp.sum(omega * t, axis=-1)  # A(S): n·p = 1-d  <=>  Ω·(L p + t) = 1 - d + Ω·t
    R = perspective_matrix(eye, omega, c)
    return PerspectiveFactors(R, _affine_of(L, t), eye, omega, c, d_star)
