"""Tests for gems.transform.projective_decomposition (GG III.2, Goldman)."""

from __future__ import annotations

from fractions import Fraction as F

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from jax.test_util import check_grads

from gems.transform import affine_decomposition as ad
from gems.transform import projective_decomposition as pd
from tests.exact import fraction_det

# ---------------------------------------------------------------------------------------------
# helpers


def rel_err(A, B):
    A, B = np.asarray(A, dtype=np.float64), np.asarray(B, dtype=np.float64)
    return np.max(np.linalg.norm(A - B, axis=(-2, -1)) / np.linalg.norm(B, axis=(-2, -1)))


def random_projective(seed, n, cond_max=1e3):
    """Random column-vector 4x4 projective matrices with a well-conditioned L and d of order 1."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        M = rng.normal(size=(4, 4))
        if np.linalg.cond(M[:3, :3]) < cond_max and np.linalg.cond(M) < cond_max:
            out.append(M)
    return np.stack(out)


def make_singular(M):
    """Replace d by t · Ω, so that d* = 0 and det M = 0 (L unchanged)."""
    M = np.array(M, dtype=np.float64)
    L, t, n = M[..., :3, :3], M[..., :3, 3], M[..., 3, :3]
    omega = np.linalg.solve(np.swapaxes(L, -1, -2), n[..., :, None])[..., 0]
    M[..., 3, 3] = np.sum(t * omega, -1)
    return M


def to_np(x):
    return jax.tree.map(np.asarray, x)


# exact rational linear algebra (row-vector, as the gem writes it)


def fmat(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(len(B))) for j in range(len(B[0]))] for i in range(len(A))]


def fT(A):
    return [list(r) for r in zip(*A)]


def fdot(a, b):
    return sum(x * y for x, y in zip(a, b))


def fsolve(A, b):
    """Solve A x = b exactly (A square, nonsingular) by Gauss–Jordan."""
    n = len(A)
    G = [list(A[i]) + [b[i]] for i in range(n)]
    for c in range(n):
        p = next(r for r in range(c, n) if G[r][c] != 0)
        G[c], G[p] = G[p], G[c]
        G[c] = [x / G[c][c] for x in G[c]]
        for r in range(n):
            if r != c and G[r][c] != 0:
                f = G[r][c]
                G[r] = [G[r][k] - f * G[c][k] for k in range(n + 1)]
    return [G[i][n] for i in range(n)]


def fleft_null(M):
    """A nonzero row vector E with E M = 0 (M singular), by elimination on M^T (the gem's eigenvector)."""
    A = fT(M)  # solve A E^T = 0
    n = len(A)
    A = [list(r) for r in A]
    pivots, row = [], 0
    for c in range(n):
        p = next((r for r in range(row, n) if A[r][c] != 0), None)
        if p is None:
            continue
        A[row], A[p] = A[p], A[row]
        A[row] = [x / A[row][c] for x in A[row]]
        for r in range(n):
            if r != row and A[r][c] != 0:
                f = A[r][c]
                A[r] = [A[r][k] - f * A[row][k] for k in range(n)]
        pivots.append(c)
        row += 1
    free = next(c for c in range(n) if c not in pivots)
    E = [F(0)] * n
    E[free] = F(1)
    for i, c in enumerate(pivots):
        E[c] = -A[i][free]
    return E


def fperspective_rowvec(E, n, c):
    """Row-vector perspective from the point E (3 rationals) onto {X : X·n = c}."""
    en = fdot(E, n)
    top = [[(c - en) * int(i == j) + n[i] * E[j] for j in range(3)] + [n[i]] for i in range(3)]
    return top + [[-c * x for x in E] + [-en]]


def random_rational_projective(rng, singular):
    while True:
        M = [[F(int(rng.integers(-9, 10)), int(rng.integers(1, 4))) for _ in range(4)] for _ in range(4)]
        L = [r[:3] for r in M[:3]]
        if fraction_det(L) == 0:
            continue
        if singular:  # d = T Ω^t, so that d* = 0
            N = [M[i][3] for i in range(3)]
            omega = fsolve(L, N)  # L Ω^t = N^t
            M[3][3] = fdot(M[3][:3], omega)
        return M


def unmatrix_perspective_port(Mrow):
    """The perspective partition of Thomas's unmatrix.c (Graphics Gems II), ported line by line."""
    loc = np.array(Mrow, dtype=np.float64) / Mrow[3][3]
    pmat = loc.copy()
    pmat[:3, 3] = 0
    pmat[3, 3] = 1
    prhs = loc[:, 3]
    return prhs @ np.linalg.inv(pmat).T  # V4MulPointByMatrix(prhs, transpose(inverse(pmat)))


# ---------------------------------------------------------------------------------------------
# blocks and the row/column boundary


def test_blocks_and_the_row_vector_boundary(x64):
    M = random_projective(0, 5)
    L, t, n, d = map(np.asarray, pd.split_blocks(M))
    Mrow = np.swapaxes(M, -1, -2)  # the gem's [[L, N^t], [T, d]]
    np.testing.assert_array_equal(L, np.swapaxes(Mrow[:, :3, :3], -1, -2))
    np.testing.assert_array_equal(t, Mrow[:, 3, :3])  # the gem's translation row T
    np.testing.assert_array_equal(n, Mrow[:, :3, 3])  # the gem's projection column N^t
    np.testing.assert_array_equal(d, Mrow[:, 3, 3])
    np.testing.assert_array_equal(np.asarray(pd.assemble(L, t, n, d)), M)
    # points: P_new = (P L_row + T) / (P · N + d), p. 99, equals the column form
    P = np.random.default_rng(1).normal(size=(5, 3))
    want = (np.einsum("bi,bij->bj", P, Mrow[:, :3, :3]) + Mrow[:, 3, :3]) / (np.sum(P * Mrow[:, :3, 3], -1) + Mrow[:, 3, 3])[:, None]
    np.testing.assert_allclose(np.asarray(pd.apply_projective(M, P)), want, rtol=1e-12)
    # homogeneous matrices are defined up to scale
    np.testing.assert_allclose(np.asarray(pd.apply_projective(-3.0 * M, P)), want, rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# decomposition 2: affine, then pure projective


def test_affine_then_projective_reconstructs(x64):
    M = random_projective(2, 64)
    f = to_np(pd.affine_then_projective(M))
    assert rel_err(f.projective @ f.affine, M) < 1e-13
    np.testing.assert_array_equal(f.affine[:, 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (64, 4)))
    np.testing.assert_array_equal(f.affine[:, :3, :], M[:, :3, :])
    np.testing.assert_array_equal(f.projective[:, :3, :3], np.broadcast_to(np.eye(3), (64, 3, 3)))
    np.testing.assert_array_equal(f.projective[:, :3, 3], 0.0)
    # det M = det L · d* (Schur complement); a fact the text does not state
    np.testing.assert_allclose(np.linalg.det(M), np.linalg.det(M[:, :3, :3]) * f.d_star, rtol=1e-11)
    # the gem's row-vector matrices are the transposes
    A, Ms, omega, d_star, res = map(np.asarray, pd._affine_projective_rowvec(jnp.swapaxes(jnp.asarray(M), -1, -2), None))
    np.testing.assert_allclose(np.swapaxes(A, -1, -2), f.affine, atol=1e-15)
    np.testing.assert_allclose(np.swapaxes(Ms, -1, -2), f.projective, atol=1e-15)
    assert rel_err(A @ Ms, np.swapaxes(M, -1, -2)) < 1e-13  # [[L,0],[T,1]] * [[I,Ω^t],[0,d*]] = M_row
    assert np.max(f.residual) < 1e-12


def test_agrees_with_thomas_unmatrix_perspective_partition(x64):
    """unmatrix.c solves the same equations: its P(x, y, z, w) is (Ω, d*/d) for M normalised by d."""
    M = random_projective(3, 20)
    f = to_np(pd.affine_then_projective(M))
    for i in range(20):
        psol = unmatrix_perspective_port(M[i].T)
        np.testing.assert_allclose(psol[:3], f.omega[i], rtol=1e-10)
        np.testing.assert_allclose(psol[3], f.d_star[i] / M[i, 3, 3], rtol=1e-10)


def test_exact_rational_decomposition_2():
    rng = np.random.default_rng(4)
    for _ in range(10):
        Mrow = random_rational_projective(rng, singular=False)
        L = [r[:3] for r in Mrow[:3]]
        N = [Mrow[i][3] for i in range(3)]
        T, d = Mrow[3][:3], Mrow[3][3]
        omega = fsolve(L, N)
        dstar = d - fdot(T, omega)
        A = [L[0] + [F(0)], L[1] + [F(0)], L[2] + [F(0)], T + [F(1)]]
        Ms = [[F(int(i == j)) for j in range(3)] + [omega[i]] for i in range(3)] + [[F(0)] * 3 + [dstar]]
        assert fmat(A, Ms) == Mrow
        assert fraction_det(Mrow) == fraction_det(L) * dstar
        with jax.enable_x64(True):
            f = to_np(pd.affine_then_projective(np.array(fT(Mrow), dtype=np.float64)))
        np.testing.assert_allclose(f.omega, [float(x) for x in omega], rtol=1e-12)
        np.testing.assert_allclose(f.d_star, float(dstar), rtol=1e-11, atol=1e-13)


def test_pure_projective_geometry(x64):
    """p. 101: the fixed plane, the plane sent to infinity, the image of the plane at infinity, level sets."""
    rng = np.random.default_rng(5)
    omega, dstar = np.array([0.3, -1.2, 0.8]), 0.7
    Ms = np.eye(4)
    Ms[3, :3], Ms[3, 3] = omega, dstar

    def on_plane(c, k):  # k random points with Ω · p = c
        p = rng.normal(size=(k, 3))
        return p + ((c - p @ omega) / (omega @ omega))[:, None] * omega

    P = on_plane(1 - dstar, 10)  # the fixed plane Ω·p + d* = 1
    np.testing.assert_allclose(np.asarray(pd.apply_projective(Ms, P)), P, rtol=1e-12)
    S = on_plane(-dstar, 10)  # S: Ω·p + d* = 0 goes to infinity
    h = np.c_[S, np.ones(10)] @ Ms.T
    np.testing.assert_allclose(h[:, 3], 0.0, atol=1e-14)
    v = rng.normal(size=(10, 3))  # the plane at infinity (directions) goes to Ω·q = 1
    h = np.c_[v, np.zeros(10)] @ Ms.T
    np.testing.assert_allclose((h[:, :3] / h[:, 3:]) @ omega, 1.0, rtol=1e-12)
    for c in (-2.0, 0.5, 3.0):  # the level Ω·p + d* = c goes to the level 1 - d*/c + d*
        q = np.asarray(pd.apply_projective(Ms, on_plane(c - dstar, 10)))
        np.testing.assert_allclose(q @ omega + dstar, 1 - dstar / c + dstar, rtol=1e-12)
    # "Ω·p + d* = signed distance to S" holds only for |Ω| = 1: it is |Ω| times the distance. The distance
    # is measured independently: the shortest displacement x with Ω·(p + x) + d* = 0 (minimum-norm least squares)
    p = rng.normal(size=(10, 3)) * 3

    def distance_to_S(q):
        x = np.stack([np.linalg.lstsq(omega[None, :], [-dstar - qi @ omega], rcond=None)[0] for qi in q])
        np.testing.assert_allclose((q + x) @ omega + dstar, 0.0, atol=1e-12)  # the foot lies on S
        return np.linalg.norm(x, axis=-1) * np.sign(q @ omega + dstar)  # positive on the side where Ω·p + d* > 0

    dist = distance_to_S(p)
    np.testing.assert_allclose(p @ omega + dstar, np.linalg.norm(omega) * dist, rtol=1e-12)
    assert np.all(np.abs((p @ omega + dstar) - dist) > 0.1 * np.abs(dist))  # |Ω| = 1.46: the gem's "=" is wrong
    # the conclusion stands: points at one distance from S go to points at one (new) distance from S
    for c in (-1.5, 0.4, 2.0):
        q = np.asarray(pd.apply_projective(Ms, on_plane(c * np.linalg.norm(omega) - dstar, 10)))
        new = distance_to_S(q)
        np.testing.assert_allclose(new, new[0], rtol=1e-10)
        assert not np.isclose(new[0], c)
    # d* = 0: every image lies on the plane Ω·q = 1 (a perspective from the origin)
    Mp = Ms.copy()
    Mp[3, 3] = 0.0
    np.testing.assert_allclose(np.asarray(pd.apply_projective(Mp, p)) @ omega, 1.0, rtol=1e-12)
    assert np.linalg.det(Mp) == 0


def test_singular_l_with_n_in_the_image(x64):
    """p. 100: the factorisation still exists when L is singular, provided n is in the image of Lᵀ."""
    rng = np.random.default_rng(6)
    L = rng.normal(size=(3, 2)) @ rng.normal(size=(2, 3))
    t = rng.normal(size=3)
    n_in = L.T @ rng.normal(size=3)
    M = np.asarray(pd.assemble(L, t, n_in, 0.7))
    f = to_np(pd.affine_then_projective(M, rcond=1e-10))
    assert rel_err(f.projective @ f.affine, M) < 1e-12
    assert f.residual < 1e-12
    with pytest.raises(ValueError, match="image"):
        pd.affine_then_projective(M)  # a direct solve needs a nonsingular L
    n_out = n_in + np.linalg.svd(L.T)[0][:, 2]  # add a component outside the image of Lᵀ
    with pytest.raises(ValueError, match="image"):
        pd.affine_then_projective(pd.assemble(L, t, n_out, 0.7), rcond=1e-10)
    g = to_np(jax.jit(lambda M: pd.affine_then_projective(M, rcond=1e-10))(np.asarray(pd.assemble(L, t, n_out, 0.7))))
    assert g.residual > 0.5  # under jit the least-squares Ω comes back with its residual


def test_opengl_frustum_is_nonsingular_projective(x64):
    """glFrustum: decomposition 2 applies (d = 0 is fine); there is no perspective factor (d* ≠ 0)."""
    l, r, b, t, n, f = -1.0, 1.0, -0.75, 0.75, 0.5, 20.0
    P = np.array([
        [2 * n / (r - l), 0, (r + l) / (r - l), 0],
        [0, 2 * n / (t - b), (t + b) / (t - b), 0],
        [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
        [0, 0, -1, 0],
    ])
    g = to_np(pd.affine_then_projective(P))
    assert rel_err(g.projective @ g.affine, P) < 1e-14
    assert abs(g.d_star) > 0.1 and abs(np.linalg.det(P)) > 0
    # in eye space the plane sent to infinity is the eye plane z = 0: n·p + d = -z
    assert np.allclose(P[3, :3], [0, 0, -1]) and P[3, 3] == 0
    with pytest.raises(ValueError, match="not singular"):
        pd.perspective_then_affine(P)
    with pytest.raises(ValueError, match="not singular"):
        pd.affine_then_perspective(P)


# ---------------------------------------------------------------------------------------------
# perspective projections


def test_perspective_matrix_geometry(x64):
    rng = np.random.default_rng(7)
    for _ in range(5):
        e, nrm, c = rng.normal(size=3), rng.normal(size=3), rng.normal()
        R = np.asarray(pd.perspective_matrix(e, nrm, c))
        p = rng.normal(size=(20, 3))
        q = np.asarray(pd.apply_projective(R, p))
        np.testing.assert_allclose(q @ nrm, c, rtol=1e-10, atol=1e-10)  # images lie on the plane
        # ... on the line from the eye through p
        np.testing.assert_allclose(np.linalg.norm(np.cross(q - e, p - e), axis=-1), 0.0, atol=1e-9 * (1 + np.abs(q).max()))
        on = p + ((c - p @ nrm) / (nrm @ nrm))[:, None] * nrm
        np.testing.assert_allclose(np.asarray(pd.apply_projective(R, on)), on, rtol=1e-10, atol=1e-12)  # plane fixed
        np.testing.assert_allclose(R @ np.r_[e, 1.0], 0.0, atol=1e-12)  # the eye goes to (0, 0, 0, 0)
        np.testing.assert_allclose(R @ R, (c - e @ nrm) * R, rtol=1e-10, atol=1e-12)
        assert abs(np.linalg.det(R)) < 1e-10 * np.abs(R).max() ** 4
        # the boundary: the column matrix is the transpose of the gem-style row-vector matrix
        Rrow = np.asarray(pd._perspective_rowvec(jnp.asarray(e), jnp.asarray(1.0), jnp.asarray(nrm), jnp.asarray(c)))
        np.testing.assert_array_equal(Rrow.T, R)
    # a homogeneous eye with w = 0 is a direction: parallel projection along it
    dirn = np.array([0.0, 0.0, 1.0])
    R = np.asarray(pd.perspective_matrix(np.r_[dirn, 0.0], np.array([0.0, 0.0, 1.0]), 2.0))
    q = np.asarray(pd.apply_projective(R, np.array([[1.0, -3.0, 7.0]])))
    np.testing.assert_allclose(q, [[1.0, -3.0, 2.0]])


def test_exact_rational_decompositions_3_and_4():
    """M = R A and M = A R' exactly, with E from the gem's eigenvector and A(S) from three mapped points."""
    rng = np.random.default_rng(8)
    for _ in range(8):
        Mrow = random_rational_projective(rng, singular=True)
        assert fraction_det(Mrow) == 0
        L = [r[:3] for r in Mrow[:3]]
        N = [Mrow[i][3] for i in range(3)]
        T, d = Mrow[3][:3], Mrow[3][3]
        A = [L[0] + [F(0)], L[1] + [F(0)], L[2] + [F(0)], T + [F(1)]]
        E4 = fleft_null(Mrow)  # E * M = 0
        assert E4[3] != 0  # "since L is nonsingular, E cannot lie at infinity"
        E = [x / E4[3] for x in E4[:3]]
        # decomposition 3: perspective from E onto S: P·N + d = 1, then A
        R = fperspective_rowvec(E, N, 1 - d)
        assert fmat(R, A) == Mrow
        # decomposition 4: A, then the perspective from A(E) onto A(S)
        AE = fmat([E + [F(1)]], A)[0]
        AE = [x / AE[3] for x in AE[:3]]
        # three points of S, mapped by A; the plane through them
        k = next(i for i in range(3) if N[i] != 0)
        pts = []
        for a, b in ((0, 0), (1, 0), (0, 1)):
            P = [F(a), F(b), F(0)]
            P = P[:k] + [F(0)] + P[k:2]  # free coordinates, then solve for the k-th one
            P[k] = (1 - d - fdot(N, P)) / N[k]
            assert fdot(N, P) + d == 1
            Q = fmat([P + [F(1)]], A)[0]
            pts.append([x / Q[3] for x in Q[:3]])
        u = [pts[1][i] - pts[0][i] for i in range(3)]
        v = [pts[2][i] - pts[0][i] for i in range(3)]
        nrm = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        off = fdot(nrm, pts[0])
        R2 = fperspective_rowvec(AE, nrm, off)
        prod = fmat(A, R2)
        # equal as projective maps: a constant multiple of M (the plane equation fixes no scale) ...
        kk = next(x / y for x, y in zip(sum(prod, []), sum(Mrow, [])) if y != 0)
        assert prod == [[kk * x for x in r] for r in Mrow]
        # ... and the facts that make it decomposition 2: A(E) is the origin, A(S) is Ω·q = 1
        omega = fsolve(L, N)
        assert AE == [0, 0, 0]
        assert all(fdot(omega, p) == 1 for p in pts)
        # the module agrees
        with jax.enable_x64(True):  # scale=1: the gem's own plane P·N + d = 1
            M = np.array(fT(Mrow), dtype=np.float64)
            g3 = to_np(pd.perspective_then_affine(M, scale=1.0))
            g4 = to_np(pd.affine_then_perspective(M, scale=1.0))
        np.testing.assert_allclose(g3.eye, [float(x) for x in E], rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(g3.perspective, np.array(fT(R), dtype=float), rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(g3.affine, np.array(fT(A), dtype=float), rtol=1e-15)
        np.testing.assert_allclose(g4.eye, 0.0, atol=1e-11)


def test_perspective_then_affine_recovers_a_planted_eye_and_plane(x64):
    """Ground truth by construction: a perspective (normalised so R² = R) followed by an affine map."""
    rng = np.random.default_rng(9)
    for _ in range(10):
        e, nrm, c = rng.normal(size=3) * 3, rng.normal(size=3), rng.normal()
        R = np.asarray(pd.perspective_matrix(e, nrm, c)) / (c - e @ nrm)  # idempotent
        np.testing.assert_allclose(R @ R, R, atol=1e-10)
        q = np.asarray(rng.normal(size=4))
        A = np.asarray(ad.compose_affine(rng.uniform(0.5, 2, 3), rng.normal(size=3) * 0.3, q, rng.normal(size=3)))
        M = A @ R
        g = to_np(pd.perspective_then_affine(M, scale=1.0))  # the gem's plane n·p + d = 1
        assert rel_err(g.affine @ g.perspective, M) < 1e-10
        np.testing.assert_allclose(g.eye, e, rtol=1e-9, atol=1e-9)
        # the plane n·p = c, its equation divided by k = c - e·n (M's last row is R's)
        k = c - e @ nrm
        np.testing.assert_allclose(g.plane_normal, nrm / k, rtol=1e-9)
        np.testing.assert_allclose(g.plane_offset, c / k, rtol=1e-9)
        # M kills the eye, and it is the null vector scipy finds
        ns = scipy.linalg.null_space(M)
        assert ns.shape[1] == 1
        np.testing.assert_allclose(ns[:3, 0] / ns[3, 0], e, rtol=1e-8)


def test_pure_perspective_is_its_own_perspective_factor(x64):
    """Decomposing a perspective R (normalised, R² = R): the eye and plane come back, R' = R, A fixes the plane."""
    rng = np.random.default_rng(15)
    for _ in range(5):
        e, nrm, c = rng.normal(size=3) * 2, rng.normal(size=3), rng.normal() + 2.0
        R = np.asarray(pd.perspective_matrix(e, nrm, c)) / (c - e @ nrm)
        g = to_np(pd.perspective_then_affine(R, scale=1.0))
        np.testing.assert_allclose(g.eye, e, rtol=1e-10, atol=1e-10)
        k = c - e @ nrm
        np.testing.assert_allclose(g.plane_normal, nrm / k, rtol=1e-10)
        np.testing.assert_allclose(g.plane_offset, c / k, rtol=1e-10)
        np.testing.assert_allclose(g.perspective, R, atol=1e-10)
        p = rng.normal(size=(6, 3))
        on = p + ((c - p @ nrm) / (nrm @ nrm))[:, None] * nrm
        np.testing.assert_allclose(np.asarray(pd.apply_projective(g.affine, on)), on, atol=1e-10)
        assert not np.allclose(g.affine, np.eye(4))  # ... without being the identity: the factors are not unique


def test_shadow_projection_decompositions(x64):
    """A planar shadow (light at l, ground z = -1) after a model transform: both orders reconstruct M."""
    light = np.array([2.0, 1.0, 6.0])
    ground = (np.array([0.0, 0.0, 1.0]), -1.0)
    shadow = np.asarray(pd.perspective_matrix(light, *ground))
    model = np.asarray(ad.compose_affine(np.array([1.0, 2.0, 0.5]), np.array([0.2, 0.0, 0.1]), np.array([0.9, 0.1, 0.3, 0.2]), np.array([0.5, -1.0, 1.5])))
    M = shadow @ model
    g3 = to_np(pd.perspective_then_affine(M))
    g4 = to_np(pd.affine_then_perspective(M))
    assert rel_err(g3.affine @ g3.perspective, M) < 1e-13
    assert rel_err(g4.perspective @ g4.affine, M) < 1e-13
    # the eye of decomposition 3 is the light pulled back by the model transform
    np.testing.assert_allclose(g3.eye, np.linalg.solve(model[:3, :3], light - model[:3, 3]), rtol=1e-12)
    # decomposition 4 is decomposition 2 with d* = 0 (eye at the origin of the affine image)
    g2 = to_np(pd.affine_then_projective(M))
    s = np.sign(np.linalg.det(M[:3, :3])) * np.linalg.norm(M[3])  # the default plane scale sign(det L) |(n, d)|
    np.testing.assert_allclose(g4.perspective, s * g2.projective, atol=1e-12)
    np.testing.assert_allclose(to_np(pd.affine_then_perspective(M, scale=1.0)).perspective, g2.projective, atol=1e-12)
    np.testing.assert_allclose(g4.eye, 0.0, atol=1e-12)
    assert abs(g2.d_star) < 1e-13


def test_perspective_onto_a_plane_through_the_origin_has_singular_l(x64):
    """det L of the perspective onto n·p = c is (c - e·n)² c: the gem's condition det L ≠ 0 excludes c = 0."""
    rng = np.random.default_rng(14)
    for _ in range(5):
        e, nrm, c = rng.normal(size=3), rng.normal(size=3), rng.normal()
        L = np.asarray(pd.perspective_matrix(e, nrm, c))[:3, :3]
        np.testing.assert_allclose(np.linalg.det(L), (c - e @ nrm) ** 2 * c, rtol=1e-10)
    ground_shadow = np.asarray(pd.perspective_matrix(np.array([2.0, 1.0, 6.0]), np.array([0.0, 0.0, 1.0]), 0.0))
    assert np.linalg.det(ground_shadow[:3, :3]) == 0
    with pytest.raises(ValueError, match="nonsingular"):
        pd.perspective_then_affine(ground_shadow)


def test_decomposition_4_equals_decomposition_2_when_singular(x64):
    M = make_singular(random_projective(10, 64))
    g4 = to_np(pd.affine_then_perspective(M, scale=1.0))  # the gem's plane: then the factors are equal
    g2 = to_np(pd.affine_then_projective(M))
    g3 = to_np(pd.perspective_then_affine(M))
    assert rel_err(g4.perspective @ g4.affine, M) < 1e-11
    assert rel_err(g3.affine @ g3.perspective, M) < 1e-11
    np.testing.assert_allclose(g4.perspective, g2.projective, atol=1e-10)
    np.testing.assert_allclose(g4.eye, 0.0, atol=1e-11)
    np.testing.assert_allclose(g4.plane_offset, 1.0, rtol=1e-11)
    np.testing.assert_allclose(g4.plane_normal, g2.omega, rtol=1e-12)
    # with the default plane (scale |(n, d)|) they are equal up to that scale
    s = np.sign(np.linalg.det(M[:, :3, :3])) * np.linalg.norm(M[:, 3], axis=-1)
    g4d = to_np(pd.affine_then_perspective(M))
    np.testing.assert_allclose(g4d.perspective, s[:, None, None] * g2.projective, atol=1e-10)
    np.testing.assert_allclose(g4d.affine[:, :3], M[:, :3] / s[:, None, None], rtol=1e-13)
    # the eye is M's null vector and the perspective factor kills it
    np.testing.assert_allclose(np.einsum("bij,bj->bi", M, np.c_[g3.eye, np.ones(64)]), 0.0, atol=1e-11)


# ---------------------------------------------------------------------------------------------
# tolerances, bad inputs, jit/vmap/dtypes, gradients


def test_tolerance_contract_for_nearly_singular_matrices(x64):
    M = make_singular(random_projective(11, 1))[0]
    M0 = M.copy()
    M[3, 3] += 1e-15  # d* at rounding level: singular to the default test |d*| <= 8 eps cond(L) (|d| + |t| |Omega|)
    pd.perspective_then_affine(M)
    M = M0.copy()
    M[3, 3] += 1e-11  # d* = 1e-11: refused by default, singular to an explicit rtol = 1e-8 (|d*| <= rtol (|d| + |t . Omega|))
    with pytest.raises(ValueError, match="not singular"):
        pd.perspective_then_affine(M)
    g = to_np(pd.perspective_then_affine(M, rtol=1e-8))
    np.testing.assert_allclose(g.affine @ g.perspective, M, atol=1e-10)
    assert abs(g.d_star - 1e-11) < 1e-13
    with pytest.raises(ValueError, match="not singular"):
        pd.perspective_then_affine(M, rtol=1e-13)
    M[3, 3] += 1e-3
    with pytest.raises(ValueError, match="not singular"):
        pd.perspective_then_affine(M)
    bad = to_np(jax.jit(pd.perspective_then_affine)(M))  # under jit: no check; the corner is off by d*
    np.testing.assert_allclose((bad.affine @ bad.perspective - M)[3, 3], -bad.d_star, rtol=1e-9)


def test_bad_inputs(x64):
    with pytest.raises(ValueError, match=r"\(\.\.\., 4, 4\)"):
        pd.affine_then_projective(np.eye(3))
    with pytest.raises(ValueError, match=r"\(\.\.\., 4, 4\)"):
        pd.split_blocks(np.eye(4)[:3])
    with pytest.raises(ValueError, match="eye"):
        pd.perspective_matrix(np.zeros(2), np.ones(3), 1.0)
    with pytest.raises(ValueError, match="p must"):
        pd.apply_projective(np.eye(4), np.zeros(4))
    with pytest.raises(ValueError, match="lies on the plane"):  # the eye on its own plane: rank 1, no projection
        pd.perspective_matrix(np.array([1.0, 2.0, -1.0]), np.array([0.0, 0.0, 1.0]), -1.0)
    with pytest.raises(ValueError, match="lies on the plane"):  # a direction parallel to the plane
        pd.perspective_matrix(np.array([1.0, 2.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), -1.0)
    with pytest.raises(ValueError, match="normal must be nonzero"):
        pd.perspective_matrix(np.array([1.0, 2.0, 3.0]), np.zeros(3), 1.0)
    R_near = np.asarray(pd.perspective_matrix(np.array([0.3, 0.2, -1.0 + 1e-9]), np.array([0.0, 0.0, 1.0]), -1.0))
    assert np.linalg.matrix_rank(R_near) == 3  # 1e-9 off the plane is a (badly conditioned) perspective, accepted
    R_jit = jax.jit(pd.perspective_matrix)(jnp.array([1.0, 2.0, -1.0]), jnp.array([0.0, 0.0, 1.0]), -1.0)
    assert np.linalg.matrix_rank(np.asarray(R_jit)) <= 1  # under jit: unchecked, the rank-1 matrix comes back
    sing_L = np.eye(4)
    sing_L[2, 2] = 0.0
    sing_L[3, 3] = 0.0
    with pytest.raises(ValueError, match="nonsingular"):
        pd.perspective_then_affine(sing_L)
    with pytest.raises(ValueError, match="nonsingular"):
        pd.affine_then_perspective(sing_L)
    with pytest.raises(ValueError, match="not singular"):
        pd.perspective_then_affine(np.eye(4))
    out = to_np(pd.affine_then_projective(np.full((4, 4), np.nan)))  # NaN propagates, no raise
    assert np.all(np.isnan(out.omega))


def test_jit_vmap_and_dtypes(dtype):
    M = jnp.asarray(make_singular(random_projective(12, 8)), dtype=dtype)
    fns = (pd.affine_then_projective, pd.perspective_then_affine, pd.affine_then_perspective)
    eager = [fn(M) for fn in fns]
    tol = 2e-5 if dtype == jnp.float32 else 1e-12
    for g, rebuild in zip(eager, (lambda g: g.projective @ g.affine, lambda g: g.affine @ g.perspective, lambda g: g.perspective @ g.affine)):
        assert all(a.dtype == dtype for a in g)
        assert rel_err(rebuild(g), np.asarray(M)) < tol
    if dtype == jnp.float32:  # vmap under jit, all three in one program (float64 takes the same code path)
        batched = jax.jit(jax.vmap(lambda m: tuple(fn(m) for fn in fns)))(M)
        for g, gv in zip(eager, batched):
            for a, b in zip(g, gv):
                assert b.dtype == dtype
                np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=2e-4, atol=2e-4)
    R = pd.perspective_matrix(jnp.ones(3, dtype), jnp.ones(3, dtype), jnp.asarray(0.5, dtype))
    assert R.dtype == dtype


def test_gradients(x64):
    M = jnp.asarray(random_projective(13, 1)[0])
    f = jax.jit(pd.affine_then_projective)
    check_grads(lambda M: (f(M).omega, f(M).d_star), (M,), order=1, modes=("fwd", "rev"))
    Ms = jnp.asarray(make_singular(np.asarray(M)))
    # jitted (so unchecked): check_grads perturbs M off the singular set
    gh = jax.jit(lambda M: (pd.perspective_then_affine(M).perspective, pd.perspective_then_affine(M).eye, pd.affine_then_perspective(M).perspective))
    check_grads(gh, (Ms,), order=1, modes=("rev",))
    # structured inputs: the identity and a frustum (zeros, d = 0) for decomposition 2; an axis-aligned shadow
    # (many zero entries, the default plane scale through safe_norm and sign(det L)) for decompositions 3 and 4
    check_grads(lambda M: (f(M).omega, f(M).d_star), (jnp.eye(4),), order=1, modes=("fwd", "rev"))
    frustum = jnp.array([[1.0, 0, 0, 0], [0, 4 / 3, 0, 0], [0, 0, -41 / 39, -20 / 39], [0, 0, -1, 0]])
    check_grads(lambda M: (f(M).omega, f(M).d_star), (frustum,), order=1, modes=("fwd", "rev"))
    shadow = pd.perspective_matrix(jnp.array([2.0, 1.0, 6.0]), jnp.array([0.0, 0.0, 1.0]), -1.0)
    check_grads(gh, (shadow,), order=1, modes=("rev",))
    # Ω = L⁻ᵀ n is linear in n: dΩ/dn = L⁻ᵀ
    J = jax.jacfwd(lambda n: f(M.at[3, :3].set(n)).omega)(M[3, :3])
    np.testing.assert_allclose(np.asarray(J), np.linalg.inv(np.asarray(M[:3, :3])).T, rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# scale: a homogeneous matrix and its multiples (issue 8: the plane n·p + d = 1 compares 1 with entries of M)


SCALES = np.r_[10.0 ** np.arange(-12, 13, 3), -(10.0 ** np.arange(-12, 13, 6))]  # a negative multiple is the same map too


@pytest.mark.parametrize("which", ["shadow", "random"])
def test_perspective_decompositions_are_scale_invariant(x64, which):
    """kM for |k| from 1e-12 to 1e12, either sign: the product is kM to rounding, the eye and the affine factor do not move."""
    if which == "shadow":  # the reviewer's case: 1e12 S rebuilt with error 2.3e-4 when the plane was n·p + d = 1
        M0 = np.asarray(pd.perspective_matrix(np.array([2.0, 1.0, 6.0]), np.array([0.0, 0.0, 1.0]), -1.0))
    else:
        M0 = make_singular(random_projective(16, 1))[0]
    ref3, ref4 = to_np(pd.perspective_then_affine(M0)), to_np(pd.affine_then_perspective(M0))
    for k in SCALES:
        M = k * M0
        g3, g4 = to_np(pd.perspective_then_affine(M)), to_np(pd.affine_then_perspective(M))
        assert rel_err(g3.affine @ g3.perspective, M) < 1e-14, k
        assert rel_err(g4.perspective @ g4.affine, M) < 1e-14, k
        np.testing.assert_allclose(g3.eye, ref3.eye, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(g3.affine, ref3.affine, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(g4.affine, ref4.affine, rtol=1e-13, atol=1e-14)
        assert rel_err(g3.perspective, k * ref3.perspective) < 1e-14
        assert rel_err(g4.perspective, k * ref4.perspective) < 1e-14
        np.testing.assert_allclose(g4.eye, 0.0, atol=1e-13 * np.linalg.norm(ref3.eye))
    # the gem's literal plane n·p + d = 1 (scale=1) is exact at k = 1 and fails at 1e12, which is why it is not the default
    g = to_np(pd.perspective_then_affine(1e12 * M0, scale=1.0))
    assert rel_err(g.affine @ g.perspective, 1e12 * M0) > 1e-8


def test_the_plane_of_the_perspective_factor(x64):
    """Default: S is n·p + d = s, s = sign(det L)|(n, d)|; M acts on S as the affine factor; R = perspective_matrix(eye, plane)."""
    rng = np.random.default_rng(17)
    for M in make_singular(random_projective(18, 6)) * rng.uniform(-3, 3, size=(6, 1, 1)):
        L, t, n, d = (np.asarray(x) for x in pd.split_blocks(M))
        s = np.sign(np.linalg.det(L)) * np.linalg.norm(np.r_[n, d])
        for scale, want in ((None, s), (1.0, 1.0), (2.5, 2.5)):
            g = to_np(pd.perspective_then_affine(M, scale=scale))
            np.testing.assert_allclose(g.plane_normal, n, rtol=1e-13)
            np.testing.assert_allclose(g.plane_offset, want - d, rtol=1e-12, atol=1e-12 * abs(want))
            R = np.asarray(pd.perspective_matrix(g.eye, g.plane_normal, g.plane_offset))
            assert rel_err(R, g.perspective) < 1e-12
            np.testing.assert_allclose(g.affine[:3], M[:3] / want, rtol=1e-13)  # [[L/s, t/s], [0, 1]]
            if scale is None:
                assert np.linalg.det(g.affine) > 0  # the default affine factor preserves orientation
            p = rng.normal(size=(5, 3))
            on = p + ((want - d - p @ n) / (n @ n))[:, None] * n  # points of S
            np.testing.assert_allclose(np.asarray(pd.apply_projective(M, on)), np.asarray(pd.apply_projective(g.affine, on)), rtol=1e-10)
            h = to_np(pd.affine_then_perspective(M, scale=scale))
            assert rel_err(h.perspective @ h.affine, M) < 1e-12
            np.testing.assert_allclose(h.affine, g.affine, rtol=1e-13, atol=1e-15)  # the same affine factor in both orders
            assert rel_err(np.asarray(pd.perspective_matrix(h.eye, h.plane_normal, h.plane_offset)), h.perspective) < 1e-10
    with pytest.raises(ValueError, match="scale"):
        pd.perspective_then_affine(make_singular(random_projective(19, 1))[0], scale=0.0)


# ---------------------------------------------------------------------------------------------
# conditioning (issue 8: decomposition 2 with a nearly singular L; the refusals of decompositions 3/4)


def test_condition_number_bounds_the_error_of_decomposition_2(x64):
    """L = Q diag(1, 1, σ) Qᵀ: the error grows like cond(L) eps, and linear_condition says so beforehand."""
    rng = np.random.default_rng(20)
    Q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    t, n = rng.normal(size=3), rng.normal(size=3)
    eps = np.finfo(np.float64).eps
    errs = {}
    for sigma in 10.0 ** -np.arange(2, 15, 2):
        M = np.asarray(pd.assemble(Q @ np.diag([1.0, 1.0, sigma]) @ Q.T, t, n, 0.7))
        cond = float(pd.linear_condition(M))
        np.testing.assert_allclose(cond, 1 / sigma, rtol=0.05)  # σ_min of the stored L is itself off by ~eps
        f = to_np(pd.affine_then_projective(M))
        errs[sigma] = rel_err(f.projective @ f.affine, M)
        assert errs[sigma] < 10 * cond * eps, (sigma, errs[sigma], cond)
    assert errs[1e-14] > 1e3 * errs[1e-2]  # the loss is real: without the estimate it would go unseen
    assert float(pd.linear_condition(np.eye(4))) == 1.0
    sing = np.eye(4)
    sing[2, 2] = 0.0
    assert float(pd.linear_condition(sing)) == np.inf
    c = np.asarray(pd.linear_condition(random_projective(21, 7)))  # batched, and agrees with numpy
    np.testing.assert_allclose(c, np.linalg.cond(random_projective(21, 7)[:, :3, :3]), rtol=1e-10)


def test_refusals_of_the_perspective_decompositions(x64):
    """The eye 1e8 away, or within 1e-9 of the plane: L is too ill-conditioned and the refusal says so, with cond(L)."""
    model = np.asarray(ad.compose_affine(np.array([1.0, 1.5, 0.8]), np.array([0.2, 0.0, 0.0]), np.array([0.95, 0.1, 0.05, 0.3]), np.array([0.5, -0.5, 0.5])))
    ground = (np.array([0.0, 0.0, 1.0]), -1.0)
    direction = np.array([0.3, 0.2, 1.0]) / np.linalg.norm([0.3, 0.2, 1.0])
    for light in (1e8 * direction, np.array([0.3, 0.2, -1.0 + 1e-9])):
        R = np.asarray(pd.perspective_matrix(light, *ground))
        M = R @ model
        k, c = ground[1] - light @ ground[0], ground[1]
        cond = float(pd.linear_condition(R))
        assert cond >= max(abs(k / c), abs(c / k)) * (1 - 1e-6)  # the eigenvalues of L are k, k, c
        assert cond > 1 / np.sqrt(np.finfo(np.float64).eps)
        for fn in (pd.perspective_then_affine, pd.affine_then_perspective):
            with pytest.raises(ValueError, match=r"ill-conditioned \(cond\(L\) = \d"):
                fn(M)
    # a looser rtol accepts the far light; the product is then as accurate as cond(L) eps allows
    M = np.asarray(pd.perspective_matrix(1e8 * direction, *ground)) @ model
    g = to_np(pd.perspective_then_affine(M, rtol=1e-12))
    assert rel_err(g.affine @ g.perspective, M) < 10 * float(pd.linear_condition(M)) * np.finfo(np.float64).eps
    np.testing.assert_allclose(model[:3, :3] @ g.eye + model[:3, 3], 1e8 * direction, rtol=1e-6)


# ---------------------------------------------------------------------------------------------
# the camera matrix: RQ, P = λ K [R | t] (Hartley and Zisserman), beside Goldman's factorisations


def random_camera(rng):
    from scipy.spatial.transform import Rotation

    K = np.array([[rng.uniform(300, 900), rng.normal() * 5, rng.uniform(200, 400)],
                  [0.0, rng.uniform(300, 900), rng.uniform(150, 300)],
                  [0.0, 0.0, 1.0]])
    R = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
    t = rng.normal(size=3) * 4
    return K, R, t


def test_camera_rq_recovers_k_r_t(x64):
    rng = np.random.default_rng(22)
    for _ in range(10):
        K, R, t = random_camera(rng)
        lam = rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-6, 6)
        P = lam * K @ np.c_[R, t]
        f = to_np(pd.camera_rq(P))
        np.testing.assert_allclose(f.K, K, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(f.R, R, atol=1e-12)
        np.testing.assert_allclose(f.t, t, rtol=1e-10, atol=1e-11)
        np.testing.assert_allclose(f.scale, lam, rtol=1e-11)
        np.testing.assert_allclose(f.center, -R.T @ t, rtol=1e-10, atol=1e-11)
        assert rel_err(f.scale * f.K @ np.c_[f.R, f.t], P) < 1e-14
        assert np.all(np.diag(f.K) > 0) and f.K[2, 2] == 1.0 and np.all(np.tril(f.K, -1) == 0)
        np.testing.assert_allclose(f.R @ f.R.T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(np.linalg.det(f.R), 1.0, rtol=1e-14)
        np.testing.assert_allclose(P @ np.r_[f.center, 1.0], 0.0, atol=1e-12 * np.abs(P).max())


def test_camera_rq_agrees_with_scipy_rq_and_goldman(x64):
    """scipy.linalg.rq, signs fixed by hand; and the camera centre is Goldman's eye of the 4x4 that repeats P's last row."""
    rng = np.random.default_rng(23)
    for _ in range(10):
        P = rng.normal(size=(3, 4))
        f = to_np(pd.camera_rq(P))
        Rs, Qs = scipy.linalg.rq(P[:, :3])
        D = np.diag(np.sign(np.diag(Rs)))
        Ks, Qs = Rs @ D, D @ Qs  # positive diagonal; det Qs = sign det H
        np.testing.assert_allclose(f.K, Ks / Ks[2, 2], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(f.R, np.sign(np.linalg.det(P[:, :3])) * Qs, atol=1e-12)
        M4 = np.r_[P, P[2:3]]  # (u, v, w, w): the image on the plane z = 1, a singular 4x4 with L = P[:, :3]
        g = to_np(pd.perspective_then_affine(M4, rtol=1e-12))
        np.testing.assert_allclose(g.eye, f.center, rtol=1e-9, atol=1e-12)


def test_camera_rq_bad_inputs_batches_and_dtypes(dtype):
    rng = np.random.default_rng(24)
    P = jnp.asarray(np.stack([random_camera(rng)[0] @ np.c_[random_camera(rng)[1], rng.normal(size=3)] for _ in range(6)]), dtype)
    f = pd.camera_rq(P)
    assert all(a.dtype == dtype for a in f) and f.K.shape == (6, 3, 3) and f.center.shape == (6, 3)
    tol = 1e-5 if dtype == jnp.float32 else 1e-13
    assert rel_err(f.scale[:, None, None] * f.K @ jnp.concatenate([f.R, f.t[..., None]], -1), P) < tol
    g = jax.jit(jax.vmap(pd.camera_rq))(P)
    for a, b in zip(f, g):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=10 * tol, atol=10 * tol)
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 4\)"):
        pd.camera_rq(np.eye(4))
    with pytest.raises(ValueError, match="singular"):
        pd.camera_rq(np.c_[np.ones((3, 3)), np.zeros(3)])


def test_camera_rq_gradients(x64):
    rng = np.random.default_rng(25)
    _, R, t = random_camera(rng)
    K = np.array([[1.2, 0.05, 0.3], [0.0, 1.1, 0.2], [0.0, 0.0, 1.0]])  # a well-scaled camera (image units of the focal length)
    P = jnp.asarray(0.8 * K @ np.c_[R, t])
    check_grads(lambda P: tuple(jax.jit(pd.camera_rq)(P)), (P,), order=1, modes=("fwd", "rev"), atol=1e-6, rtol=1e-6)
    check_grads(lambda P: tuple(jax.jit(pd.camera_rq)(P)), (jnp.asarray(np.c_[np.eye(3), np.zeros(3)]),), order=1, modes=("fwd", "rev"), atol=1e-6, rtol=1e-6)


# ---------------------------------------------------------------------------------------------
# review of III.2 (B+): extreme scales, the residual's gradient, the zero last row, the float32 singularity test


@pytest.mark.parametrize("k", [1e-300, 1e-200, 1e-160, 1e160, 1e200, 1e300, -1e300])
def test_perspective_decompositions_at_extreme_scales(x64, k):
    """|M| near the ends of float64 (the default plane scale |(n, d)| once squared its entries): same factors as for M."""
    M0 = np.asarray(pd.perspective_matrix(np.array([2.0, 1.0, 6.0]), np.array([0.0, 0.0, 1.0]), -1.0))
    ref3, ref4 = to_np(pd.perspective_then_affine(M0)), to_np(pd.affine_then_perspective(M0))
    M = k * M0
    g3, g4 = to_np(pd.perspective_then_affine(M)), to_np(pd.affine_then_perspective(M))
    for g in (g3, g4):
        assert all(np.all(np.isfinite(x)) for x in g), k
    assert np.max(np.abs(g3.affine @ g3.perspective - M)) <= 1e-14 * np.max(np.abs(M)), k
    assert np.max(np.abs(g4.perspective @ g4.affine - M)) <= 1e-14 * np.max(np.abs(M)), k
    np.testing.assert_allclose(g3.eye, ref3.eye, rtol=1e-13)
    np.testing.assert_allclose(g3.affine, ref3.affine, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(g4.affine, ref4.affine, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(g3.perspective / k, ref3.perspective, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(g3.plane_offset / k, ref3.plane_offset, rtol=1e-13)
    f = to_np(pd.affine_then_projective(M))  # decomposition 2: the residual test must not overflow or underflow either
    np.testing.assert_allclose(f.omega, to_np(pd.affine_then_projective(M0)).omega, rtol=1e-13, atol=1e-15)
    assert np.isfinite(f.residual) and f.residual <= 1e-14 * np.max(np.abs(M))


def test_residual_gradient_is_finite_at_nonsingular_l(x64):
    """The residual |Lᵀ Ω - n| is 0 for every nonsingular L: its gradient there is 0, not NaN (norm of a zero vector)."""
    for M in (jnp.eye(4), jnp.asarray(random_projective(31, 1)[0])):
        g = jax.grad(lambda m: pd.affine_then_projective(m).residual)(M)
        assert np.all(np.isfinite(np.asarray(g)))
        np.testing.assert_allclose(np.asarray(g), 0.0, atol=1e-12)
    g = jax.grad(lambda m: pd.affine_then_projective(m, rcond=1e-12).residual)(jnp.eye(4))
    assert np.all(np.isfinite(np.asarray(g)))


def test_zero_last_row_is_refused(x64):
    """M = diag(1, 1, 1, 0) sends every point to infinity: no perspective factor onto a finite plane, refused eagerly."""
    for fn in (pd.perspective_then_affine, pd.affine_then_perspective):
        with pytest.raises(ValueError, match="last row"):
            fn(np.diag([1.0, 1.0, 1.0, 0.0]))
        with pytest.raises(ValueError, match="last row"):
            fn(np.stack([make_singular(random_projective(32, 1))[0], np.diag([2.0, 1.0, 1.0, 0.0])]))


def test_float32_singularity_test_is_tight():
    """float32: a d* off by 1e-4 (relative) is not singular and is refused; a singular matrix rounded to float32 is accepted."""
    S = np.asarray(pd.perspective_matrix(np.array([2.0, 1.0, 6.0]), np.array([0.0, 0.0, 1.0]), -1.0), dtype=np.float64) / -7.0
    model = np.asarray(ad.compose_affine(jnp.array([1.0, 1.5, 0.8]), jnp.array([0.2, 0.0, 0.0]),
                                         jnp.array([0.95, 0.1, 0.05, 0.3]), jnp.array([0.5, -0.5, 0.5])), dtype=np.float64)
    M64 = S @ model
    singular = [M64] + list(make_singular(random_projective(33, 10)))
    for M in singular:
        for fn in (pd.perspective_then_affine, pd.affine_then_perspective):
            g = fn(jnp.asarray(M, jnp.float32))  # the float32 rounding of a singular matrix: accepted
            assert g.eye.dtype == jnp.float32
    for M in [M for M in singular if np.linalg.cond(M[:3, :3]) < 15][:6]:  # the shadow (cond 14) and five random ones
        Mx = M.copy()
        Mx[3, 3] += 1e-4 * np.max(np.abs(M))
        for fn in (pd.perspective_then_affine, pd.affine_then_perspective):
            with pytest.raises(ValueError, match="not singular"):
                fn(jnp.asarray(Mx, jnp.float32))


def test_plane_through_the_origin_after_a_translation(x64):
    """GG III.2 pp. 106-107 "the standard case": a shadow onto z = 0 has singular L, but T_v M (v = (0, 0, 1)) does not;
    its fourth decomposition R' A' gives M = (T_-v R' T_v)(T_-v A'): a perspective from A'(E) - v onto z = 0 after an affine map."""
    model = np.asarray(ad.compose_affine(jnp.array([1.0, 1.5, 0.8]), jnp.array([0.2, 0.0, 0.0]),
                                         jnp.array([0.95, 0.1, 0.05, 0.3]), jnp.array([0.5, -0.5, 0.5])))
    M = np.asarray(pd.perspective_matrix(np.array([2.0, 1.0, 6.0]), np.array([0.0, 0.0, 1.0]), 0.0)) @ model
    with pytest.raises(ValueError, match="nonsingular"):
        pd.affine_then_perspective(M)
    v = np.array([0.0, 0.0, 1.0])
    T = lambda w: np.asarray(pd.assemble(np.eye(3), w, np.zeros(3), 1.0))  # noqa: E731
    g = to_np(pd.affine_then_perspective(T(v) @ M))
    R = np.asarray(pd.perspective_matrix(g.eye - v, g.plane_normal, g.plane_offset - g.plane_normal @ v))
    A = T(-v) @ g.affine
    assert rel_err(R @ A, M) < 1e-14
    np.testing.assert_allclose(R, T(-v) @ g.perspective @ T(v), atol=1e-14)
    np.testing.assert_allclose(A[3], [0, 0, 0, 1], atol=0)  # affine and nonsingular
    assert abs(np.linalg.det(A)) > 0.1
    np.testing.assert_allclose(g.eye - v, [0.0, 0.0, -1.0], atol=1e-14)
    nrm = g.plane_normal / np.linalg.norm(g.plane_normal)
    np.testing.assert_allclose(np.abs(nrm), [0, 0, 1], atol=1e-14)  # the plane z = 0
    assert abs(g.plane_offset - g.plane_normal @ v) < 1e-14
    z = np.asarray(pd.apply_projective(M, np.random.default_rng(34).normal(size=(10, 3))))[:, 2]
    np.testing.assert_allclose(z, 0.0, atol=1e-12)


def test_affine_factor_is_three_scales_two_shears_one_rotation_one_translation(x64):
    """p. 106: by GG III.3 the affine factor is three scales, two shears (Goldman's h1, h2), one rotation, one translation."""
    M = make_singular(random_projective(35, 1))[0]
    g = to_np(pd.affine_then_perspective(M))
    L, t = g.affine[:3, :3], g.affine[:3, 3]
    f = ad.decompose_linear(L)
    assert np.asarray(f.scale).shape == (3,)
    rebuilt = np.asarray(f.h2) @ np.asarray(f.h1) @ np.asarray(f.rotation) @ np.diag(np.asarray(f.scale))
    np.testing.assert_allclose(rebuilt, L, atol=1e-13)
    for h in (np.asarray(f.h1), np.asarray(f.h2)):  # each a shear: unipotent, I + a rank-one nilpotent
        np.testing.assert_allclose(np.linalg.det(h), 1.0, atol=1e-12)
        assert np.linalg.matrix_rank(h - np.eye(3), tol=1e-12) <= 1
        np.testing.assert_allclose((h - np.eye(3)) @ (h - np.eye(3)), 0.0, atol=1e-12)
    fa = ad.decompose_affine(g.affine)  # and with the translation: the whole affine factor
    np.testing.assert_allclose(np.asarray(ad.compose_affine(fa.scale, fa.shear, fa.quaternion, t)), g.affine, atol=1e-13)


def test_perspective_factorisation_is_not_unique(x64):
    """p. 107: the decomposition is not unique: every plane scale s gives other factors with the same product."""
    M = make_singular(random_projective(36, 1))[0]
    fs = [to_np(pd.perspective_then_affine(M, scale=s)) for s in (None, 1.0, -2.0)]
    for g in fs:
        assert rel_err(g.affine @ g.perspective, M) < 1e-13
    assert rel_err(fs[0].affine, fs[1].affine) > 1e-3 and rel_err(fs[1].affine, fs[2].affine) > 1e-3
    np.testing.assert_allclose(fs[0].eye, fs[1].eye, rtol=1e-12)  # the eye is determined; the plane and A are not
