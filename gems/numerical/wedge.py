"""Cross products in four dimensions and beyond: the wedge product and the generalised cross product (GG III, II.8).

Two generalisations of the 3-D cross product ``u x v`` live here.

* The **wedge product** of two vectors of any dimension n, the antisymmetric n x n matrix
  ``u ^ v = u v^T - v u^T`` (entries ``u_i v_j - u_j v_i``): Goldman's answer (GG III, II.8, pp. 84-88). It keeps
  the algebra of the cross product (antisymmetry, bilinearity, Jacobi, Lagrange) but has n(n-1)/2 independent
  entries, which equals n only for n = 3.
* The **generalised cross product** of n - 1 vectors of R^n (:func:`cross_nd`), the vector ``c`` with
  ``c . w = det[v_1, ..., v_{n-1}, w]`` for every w, computed by cofactor expansion. It is a vector of R^n
  orthogonal to all its arguments, its length is the (n-1)-volume of the parallelotope they span, and for n = 3
  it is ``u x v``. The gem does not give it; it is the other common generalisation.

Conventions: column vectors (``M @ w``), batch dimensions leading. The book writes vectors as rows, so its
``w * (u ^ v)`` is our ``(u ^ v)^T w = -(u ^ v) w``; :func:`contract` is the column form and
:func:`row_contract` the book's.

Errors and ``jit``: only shapes are checked (trailing dimensions, batch dimensions that must broadcast), and they
are checked under ``jit`` too, raising ``ValueError``. No values are checked anywhere: NaN and inf propagate to
the outputs (also through :func:`wedge_norm` and :func:`gram_volume`), parallel or dependent arguments give exact
zeros, and the norms are computed with scaling so that float32 neither overflows nor underflows where the result
is representable.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_trailing_shape

__all__ = [
    "tensor",
    "wedge",
    "wedge_norm",
    "bivector_components",
    "wedge_to_cross3",
    "contract",
    "row_contract",
    "cross_nd",
    "cross_nd_rowform",
    "gram_volume",
]


def _pair(u, v):
    u, v = as_float(u, "u"), as_float(v, "v")
    if u.ndim < 1 or v.ndim < 1:
        raise ValueError(f"u and v must be vectors with shape (..., n), got shapes {u.shape} and {v.shape}")
    if u.shape[-1] != v.shape[-1]:
        raise ValueError(f"u and v must have the same dimension n, got {u.shape[-1]} and {v.shape[-1]}")
    try:
        np.broadcast_shapes(u.shape[:-1], v.shape[:-1])
    except ValueError:
        raise ValueError(
            f"the batch dimensions of u and v must broadcast, got shapes {u.shape} and {v.shape}"
        ) from None
    dt = jnp.result_type(u, v)
    return u.astype(dt), v.astype(dt)


def _scaled_sqrt_sum(x, axes, power, reduce):
    # sqrt(reduce(x / a)) * a^power with a = max|x| (a constant for differentiation: the result is homogeneous of
    # degree `power`, so the gradient is exact); 0 (gradient 0) where x == 0; NaN where x holds NaN, else inf where
    # x holds an infinity
    a = jax.lax.stop_gradient(jnp.max(jnp.abs(x), axis=axes, keepdims=True, initial=0.0))
    ok = a > 0
    a_safe = jnp.where(ok, a, 1.0)
    s = reduce(x / a_safe)
    ok = jnp.squeeze(ok, axes)
    pos = ok & (s > 0)
    r = jnp.sqrt(jnp.where(pos, s, 1.0)) * jnp.squeeze(a_safe, axes) ** power
    a = jnp.squeeze(a, axes)
    r = jnp.where(pos, r, jnp.where(jnp.isnan(s) | jnp.isnan(a), jnp.nan, 0.0).astype(r.dtype))
    return jnp.where(jnp.isinf(a), jnp.inf, r).astype(r.dtype)  # an infinite entry (a NaN-free one, since max|x| = inf)


def _square(m, name="m"):
    m = as_float(m, name)
    if m.ndim < 2 or m.shape[-1] != m.shape[-2]:
        raise ValueError(f"{name} must have shape (..., n, n), got {tuple(m.shape)}")
    return m


def tensor(u, v):
    """Tensor (outer) product ``u (x) v = u v^T``.

    Parameters
    ----------
    u, v : array_like, shape (..., n)
        Vectors (broadcast against each other in the batch dimensions).

    Returns
    -------
    jax.Array, shape (..., n, n)
        ``T[..., i, j] = u_i v_j``. In column form ``T w = (v . w) u``; the book's row form reads
        ``w T = (w . u) v`` (GG III, II.8, p. 84).
    """
    u, v = _pair(u, v)
    return u[..., :, None] * v[..., None, :]


def wedge(u, v):
    """Wedge product ``u ^ v = u v^T - v u^T`` of two vectors of any dimension (GG III, II.8, p. 85).

    Parameters
    ----------
    u, v : array_like, shape (..., n)

    Returns
    -------
    jax.Array, shape (..., n, n)
        The antisymmetric matrix with entries ``u_i v_j - u_j v_i``. It is zero exactly when u and v are parallel.
        In 3-D its entries (1,2), (2,0), (0,1) are the components of ``u x v`` (:func:`wedge_to_cross3`).

    Notes
    -----
    Identities (column form): ``(u ^ v) w = (v . w) u - (u . w) v``;
    ``r^T (u ^ v) s = (r . u)(s . v) - (r . v)(s . u)`` (Lagrange); ``|u ^ v|^2 = |u|^2 |v|^2 - (u . v)^2``
    with the norm of :func:`wedge_norm`; ``(Q u) ^ (Q v) = Q (u ^ v) Q^T`` for every matrix Q.
    """
    u, v = _pair(u, v)
    n = u.shape[-1]
    i, j = np.triu_indices(n, 1)
    b = u[..., i] * v[..., j] - u[..., j] * v[..., i]  # the n(n-1)/2 independent entries
    # assemble [0, b, -b] by a static gather: the diagonal is exactly 0 and M^T == -M bit for bit, even where
    # the compiler fuses the products into FMAs (u_i v_j - u_j v_i rounded differently from u_j v_i - u_i v_j)
    full = jnp.concatenate([jnp.zeros(b.shape[:-1] + (1,), b.dtype), b, -b], axis=-1)
    k = np.zeros((n, n), np.int32)
    k[i, j] = 1 + np.arange(len(i))
    k[j, i] = 1 + len(i) + np.arange(len(i))
    return full[..., k]


def wedge_norm(m):
    """The gem's matrix norm ``|M| = sqrt(sum_ij M_ij^2 / 2)`` (GG III, II.8, p. 86).

    For ``M = u ^ v`` this is ``|u| |v| sin(theta)``, the area of the parallelogram of u and v.

    Parameters
    ----------
    m : array_like, shape (..., n, n)

    Returns
    -------
    jax.Array, shape (...)
        Differentiable everywhere; the gradient at ``M = 0`` is taken as 0 (not NaN). NaN in ``m`` gives NaN.
        The entries are scaled by ``max |M_ij|`` before squaring, so float32 does not overflow or underflow
        where the norm itself is representable (entries near 1e20 or 1e-24).
    """
    m = _square(m)
    return _scaled_sqrt_sum(m, (-2, -1), 1, lambda y: 0.5 * jnp.sum(y * y, axis=(-2, -1)))


def bivector_components(m):
    """The n(n-1)/2 independent entries ``M_ij`` (i < j, row-major order) of an antisymmetric matrix.

    Parameters
    ----------
    m : array_like, shape (..., n, n)

    Returns
    -------
    jax.Array, shape (..., n(n-1)/2)
        For n = 4: ``(M_01, M_02, M_03, M_12, M_13, M_23)``. The input's antisymmetry is not checked.
    """
    m = _square(m)
    i, j = np.triu_indices(m.shape[-1], 1)
    return m[..., i, j]


def wedge_to_cross3(m):
    """The 3-D cross product read off a 3 x 3 wedge: ``(M_12, M_20, M_01)`` (0-based), so that
    ``wedge_to_cross3(wedge(u, v)) == cross(u, v)`` (GG III, II.8, p. 87).

    Parameters
    ----------
    m : array_like, shape (..., 3, 3)

    Returns
    -------
    jax.Array, shape (..., 3)
    """
    m = as_float(m, "m")
    check_trailing_shape(m, (3, 3), "m")
    return jnp.stack([m[..., 1, 2], m[..., 2, 0], m[..., 0, 1]], axis=-1)


def contract(m, w):
    """Column-form product ``M w``; for ``M = u ^ v`` it equals ``(v . w) u - (u . w) v``.

    Parameters
    ----------
    m : array_like, shape (..., n, n)
    w : array_like, shape (..., n)

    Returns
    -------
    jax.Array, shape (..., n)
        Zero for ``M = u ^ v`` (u, v independent) exactly when w is orthogonal to u and v.
    """
    m = _square(m)
    w = as_float(w, "w")
    check_trailing_shape(w, (m.shape[-1],), "w")
    return jnp.einsum("...ij,...j->...i", m, w)


def row_contract(w, m):
    """The book's row-vector product ``w * M`` (GG III, II.8, Eq. 1): for ``M = u ^ v`` it is
    ``(w . u) v - (w . v) u``, i.e. ``-contract(M, w)``.

    Parameters
    ----------
    w : array_like, shape (..., n)
    m : array_like, shape (..., n, n)

    Returns
    -------
    jax.Array, shape (..., n)
    """
    m = _square(m)
    w = as_float(w, "w")
    check_trailing_shape(w, (m.shape[-1],), "w")
    return jnp.einsum("...i,...ij->...j", w, m)


def _minors_index(n):
    # for each i, the columns 0..n-1 without i: shape (n, n-1), static
    return np.array([[j for j in range(n) if j != i] for i in range(n)], dtype=np.int32)


def _vectors(vs):
    vs = as_float(vs, "vectors")
    if vs.ndim < 2 or vs.shape[-2] != vs.shape[-1] - 1 or vs.shape[-1] < 2:
        raise ValueError(
            "vectors must have shape (..., n-1, n) with n >= 2 (n-1 vectors of R^n, one per row), "
            f"got {tuple(vs.shape)}"
        )
    return vs


def _det(a):
    # small exact-structure determinants by the Leibniz formula for k <= 3 (no pivoting: smooth and exact on
    # integers); LU (jnp.linalg.det, whose derivative is well defined at singular matrices) above.
    k = a.shape[-1]
    if k == 1:
        return a[..., 0, 0]
    if k == 2:
        return a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    if k == 3:
        return (
            a[..., 0, 0] * (a[..., 1, 1] * a[..., 2, 2] - a[..., 1, 2] * a[..., 2, 1])
            - a[..., 0, 1] * (a[..., 1, 0] * a[..., 2, 2] - a[..., 1, 2] * a[..., 2, 0])
            + a[..., 0, 2] * (a[..., 1, 0] * a[..., 2, 1] - a[..., 1, 1] * a[..., 2, 0])
        )
    return jnp.linalg.det(a)


def cross_nd(vectors):
    """Generalised cross product of n - 1 vectors of R^n, by cofactor expansion.

    The result ``c`` is the unique vector with ``c . w = det[v_1, ..., v_{n-1}, w]`` for every w (the vectors as
    the columns, or equally the rows, of the determinant, w last). Hence

    * ``c`` is orthogonal to every ``v_k``, and zero exactly when the ``v_k`` are linearly dependent;
    * ``|c|^2 = det(V V^T)`` (Gram), the squared (n-1)-volume of the parallelotope spanned by the ``v_k``;
    * ``det[v_1, ..., v_{n-1}, c] = |c|^2 >= 0``: the frame ends positively oriented (the right-hand rule);
    * it is multilinear and alternating in the ``v_k``; ``cross_nd(V R^T) = det(R) R cross_nd(V)`` for R
      orthogonal (it turns with rotations and flips sign under reflections: a pseudo-vector);
    * for n = 3 it is ``v_1 x v_2``; for n = 2 it is the vector ``v`` turned by +90 degrees, ``(-v_y, v_x)``.

    Parameters
    ----------
    vectors : array_like, shape (..., n-1, n)
        The n - 1 vectors, one per row (``vectors[..., k, :]`` is ``v_{k+1}``), n >= 2.

    Returns
    -------
    jax.Array, shape (..., n)
        ``c_i = (-1)^(n-1+i) det(V with column i deleted)`` (0-based i). Cost: n determinants of size n - 1
        (Leibniz formula up to 3 x 3, LU above), so O(n^4); intended for small n.

    Notes
    -----
    The 3-D cross product's mnemonic puts the basis vectors in the *first* row of the determinant; in n-D that
    gives :func:`cross_nd_rowform`, which is ``(-1)^(n-1)`` times this (the same for odd n, opposite for even n).
    Not in the gem (GG III, II.8), which generalises the cross product by the wedge instead.
    """
    vs = _vectors(vectors)
    n = vs.shape[-1]
    idx = _minors_index(n)
    minors = vs[..., :, idx]  # (..., n-1, n, n-1): for each i, the columns without i
    minors = jnp.moveaxis(minors, -2, -3)  # (..., n, n-1, n-1)
    signs = np.array([(-1.0) ** (n - 1 + i) for i in range(n)])
    return (signs * _det(minors)).astype(vs.dtype)


def cross_nd_rowform(vectors):
    """The generalised cross product with the basis vectors in the first row: ``det[e; v_1; ...; v_{n-1}]``.

    This is the n-D reading of the 3-D mnemonic printed in GG III, II.8, p. 84, equal to
    ``(-1)^(n-1) * cross_nd(vectors)``. For n = 3 both agree with ``u x v``; for n = 4 they differ in sign.

    Parameters
    ----------
    vectors : array_like, shape (..., n-1, n)

    Returns
    -------
    jax.Array, shape (..., n)
    """
    vs = _vectors(vectors)
    n = vs.shape[-1]
    return cross_nd(vs) * (-1.0) ** (n - 1)


def gram_volume(vectors):
    """The k-volume ``sqrt(det(V V^T))`` of the parallelotope spanned by the rows of ``V`` (shape (..., k, n)).

    Parameters
    ----------
    vectors : array_like, shape (..., k, n)

    Returns
    -------
    jax.Array, shape (...)
        Non-negative; for k = 2 it is ``wedge_norm(wedge(v_1, v_2))`` and for k = n - 1 it is ``|cross_nd(V)|``.
        A Gram determinant that rounds below zero (nearly dependent vectors) gives 0; NaN in ``vectors`` gives
        NaN. The vectors are scaled by their largest entry first, so float32 does not overflow or underflow
        where the volume is representable.
    """
    vs = as_float(vectors, "vectors")
    if vs.ndim < 2:
        raise ValueError(f"vectors must have shape (..., k, n), got {tuple(vs.shape)}")
    k = vs.shape[-2]
    if k == 0:  # the empty product: the 0-volume of a point is 1
        return jnp.ones(vs.shape[:-2], vs.dtype)
    return _scaled_sqrt_sum(vs, (-2, -1), k, lambda y: _det(jnp.einsum("...ki,...li->...kl", y, y)))
