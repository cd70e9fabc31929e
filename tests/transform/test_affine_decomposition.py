"""Tests for gems.transform.affine_decomposition (GG III.3, Goldman)."""

from __future__ import annotations

import math
from fractions import Fraction as F

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from jax.test_util import check_grads

from gems.transform import affine_decomposition as ad
from gems.transform import quaternion as quat


# ---------------------------------------------------------------------------------------------
# helpers: random matrices, exact rational arithmetic, an independent port of Thomas's unmatrix


def random_linear(seed, n, det_sign=None, cond_max=1e3):
    """``n`` random 3x3 matrices with condition number <= cond_max; half with det < 0 unless det_sign."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        L = rng.normal(size=(3, 3))
        if np.linalg.cond(L) > cond_max:
            continue
        if det_sign is not None and np.sign(np.linalg.det(L)) != det_sign:
            L[:, 0] *= -1
        out.append(L)
    return np.stack(out)


def rel_err(A, B):
    A, B = np.asarray(A, dtype=np.float64), np.asarray(B, dtype=np.float64)
    return np.max(np.linalg.norm(A - B, axis=(-2, -1)) / np.linalg.norm(B, axis=(-2, -1)))


def homog(L, t):
    M = np.zeros(L.shape[:-2] + (4, 4))
    M[..., :3, :3], M[..., :3, 3], M[..., 3, 3] = L, t, 1.0
    return M


def fsqrt(x: F) -> F:
    """Exact square root of a rational that is a perfect square (asserts it is)."""
    assert x >= 0
    a, b = math.isqrt(x.numerator), math.isqrt(x.denominator)
    assert a * a == x.numerator and b * b == x.denominator, f"{x} is not a rational square"
    return F(a, b)


def fdot(a, b):
    return sum(x * y for x, y in zip(a, b))


def fmat(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(len(B))) for j in range(len(B[0]))] for i in range(len(A))]


def feye():
    return [[F(int(i == j)) for j in range(3)] for i in range(3)]


def fadd(A, B, c=F(1)):
    return [[A[i][j] + c * B[i][j] for j in range(3)] for i in range(3)]


def fouter(a, b):
    return [[x * y for y in b] for x in a]


def ftranspose(A):
    return [list(r) for r in zip(*A)]


def rational_rotation(a, b, c, d):
    """The rotation matrix of the integer quaternion (a, b, c, d), exactly (entries over a²+b²+c²+d²)."""
    n = F(a * a + b * b + c * c + d * d)
    return [
        [(a * a + b * b - c * c - d * d) / n, 2 * (b * c - a * d) / n, 2 * (b * d + a * c) / n],
        [2 * (b * c + a * d) / n, (a * a - b * b + c * c - d * d) / n, 2 * (c * d - a * b) / n],
        [2 * (b * d - a * c) / n, 2 * (c * d + a * b) / n, (a * a - b * b - c * c + d * d) / n],
    ]


def random_rational_linear(rng, rank=3):
    """A column-vector L = Q U with Q a rational rotation and U rational upper triangular.

    Gram–Schmidt of such an L stays in the rationals (every length is rational), so the gem can be
    run exactly. rank=2 makes the third diagonal entry 0 (w in the plane of u and v).
    """
    q = [int(x) for x in rng.integers(-5, 6, size=4)]
    if not any(q):
        q[0] = 1
    Q = rational_rotation(*q)
    s = [F(int(rng.integers(1, 9)), int(rng.integers(1, 5))) for _ in range(3)]
    if rank == 2:
        s[2] = F(0)
    elif rng.random() < 0.5:  # a reflection half of the time
        s[2] = -s[2]
    off = [F(int(rng.integers(-6, 7)), int(rng.integers(1, 4))) for _ in range(3)]
    U = [[s[0], off[0], off[1]], [F(0), s[1], off[2]], [F(0), F(0), s[2]]]
    return fmat(Q, U)


def goldman_exact_rowvec(Lrow, r_divisor="s3"):
    """The gem's algorithm, p. 109–110, in exact arithmetic on a row-vector matrix.

    Returns the row-vector S, R, H1, H2 with the sign rule of p. 109 (negate w* and s3 when
    det R = -1). r_divisor="s2" is the formula as printed; "s3" the corrected one.
    """
    u, v, w = Lrow
    s1 = fsqrt(fdot(u, u))
    us = [x / s1 for x in u]
    vp = [v[i] - fdot(v, us) * us[i] for i in range(3)]
    s2 = fsqrt(fdot(vp, vp))
    vs = [x / s2 for x in vp]
    wp = [w[i] - fdot(w, us) * us[i] - fdot(w, vs) * vs[i] for i in range(3)]
    s3 = fsqrt(fdot(wp, wp))
    ws = [x / s3 for x in wp]
    R = [us, vs, ws]
    detR = fdot(us, [vs[1] * ws[2] - vs[2] * ws[1], vs[2] * ws[0] - vs[0] * ws[2], vs[0] * ws[1] - vs[1] * ws[0]])
    if detR < 0:
        ws = [-x for x in ws]
        R = [us, vs, ws]
        s3 = -s3
    S = [[s1, 0, 0], [0, s2, 0], [0, 0, s3]]
    S = [[F(x) for x in r] for r in S]
    tan_theta = fdot(v, us) / s2
    H1 = fadd(feye(), fouter(vs, us), tan_theta)
    g = [fdot(w, us) * us[i] + fdot(w, vs) * vs[i] for i in range(3)]  # tan ψ r* times the divisor
    div = s3 if r_divisor == "s3" else s2
    H2 = fadd(feye(), fouter(ws, [x / div for x in g]))
    return S, R, H1, H2, (s1, s2, s3)


def unmatrix_port(Lrow):
    """Scale and shear of Spencer Thomas's unmatrix.c (Graphics Gems II), ported line by line.

    Row-vector matrix in; returns (scale (3,), shear (xy, xz, yz), rows) after its det < 0 rule
    (negate all three scales and rows).
    """
    row = [np.array(Lrow[i], dtype=np.float64) for i in range(3)]
    sx = np.linalg.norm(row[0])
    row[0] = row[0] / sx
    sxy = row[0] @ row[1]
    row[1] = row[1] - sxy * row[0]
    sy = np.linalg.norm(row[1])
    row[1] = row[1] / sy
    sxy /= sy
    sxz = row[0] @ row[2]
    row[2] = row[2] - sxz * row[0]
    syz = row[1] @ row[2]
    row[2] = row[2] - syz * row[1]
    sz = np.linalg.norm(row[2])
    row[2] = row[2] / sz
    sxz /= sz
    syz /= sz
    scale = np.array([sx, sy, sz])
    if row[0] @ np.cross(row[1], row[2]) < 0:
        scale = -scale
        row = [-r for r in row]
    return scale, np.array([sxy, sxz, syz]), np.stack(row)


# ---------------------------------------------------------------------------------------------
# reconstruction and factor properties


@pytest.mark.parametrize("method", ad.METHODS)
@pytest.mark.parametrize("mirror", ad.MIRRORS)
def test_reconstruction_and_factor_properties(x64, method, mirror):
    L = random_linear(0, 400)
    assert (np.linalg.det(L) < 0).sum() > 150  # both orientations are exercised
    f = ad.decompose_linear(L, method=method, mirror=mirror)
    S = np.asarray(f.scale)
    # both printed forms of the product
    assert rel_err(ad.compose_linear(f.scale, f.shear, f.rotation), L) < 1e-13
    assert rel_err(np.asarray(f.h2) @ np.asarray(f.h1) @ np.asarray(f.rotation) * S[:, None, :], L) < 1e-11
    R = np.asarray(f.rotation)
    np.testing.assert_allclose(np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # the sign of the determinant is carried by the scales: s1 s2 s3 = det L
    np.testing.assert_allclose(np.prod(S, -1), np.linalg.det(L), rtol=1e-11)
    neg = np.linalg.det(L) < 0
    if mirror == "z":
        assert np.all(S[:, :2] > 0) and np.all((S[:, 2] < 0) == neg)
    else:
        assert np.all((S < 0) == neg[:, None])
    # shears: unit determinant, nilpotent generator of rank 1
    for H in (np.asarray(f.h1), np.asarray(f.h2)):
        np.testing.assert_allclose(np.linalg.det(H), 1.0, atol=1e-9)
        G = H - np.eye(3)
        assert np.max(np.abs(G @ G)) < 1e-9 * (1 + np.max(np.abs(G)) ** 2)
        sv = np.linalg.svd(G, compute_uv=False)
        assert np.all(sv[:, 1] <= 1e-9 * (1 + sv[:, 0]))
    assert np.all(np.asarray(f.tan_psi) >= 0)
    np.testing.assert_allclose(np.linalg.norm(np.asarray(f.r_star), axis=-1), 1.0, atol=1e-12)


def test_gem_identities_rowvec(x64):
    """The six identities of p. 110 on the row-vector matrices, and the boundary transposition."""
    L = random_linear(1, 50)
    Rrow, U, s, H1, H2, tan_theta, tan_psi, r_star = ad._decompose_linear_rowvec(jnp.swapaxes(L, -1, -2))
    Rrow, U, H1, H2 = map(np.asarray, (Rrow, U, H1, H2))
    us, vs, ws = Rrow[:, 0], Rrow[:, 1], Rrow[:, 2]
    u, v, w = L[..., :, 0], L[..., :, 1], L[..., :, 2]  # the gem's rows are our columns
    s = np.asarray(s)
    mul = lambda a, H: np.einsum("bi,bij->bj", a, H)  # noqa: E731  row vector times matrix
    dot = lambda a, b: np.sum(a * b, -1)[:, None]  # noqa: E731
    np.testing.assert_allclose(mul(us, H1), us, atol=1e-12)
    np.testing.assert_allclose(mul(vs, H1), vs + dot(v, us) / s[:, 1:2] * us, atol=1e-10)
    np.testing.assert_allclose(mul(ws, H1), ws, atol=1e-12)
    np.testing.assert_allclose(mul(us, H2), us, atol=1e-12)
    np.testing.assert_allclose(mul(vs, H2), vs, atol=1e-12)
    np.testing.assert_allclose(mul(ws, H2), ws + (dot(w, us) * us + dot(w, vs) * vs) / s[:, 2:3], atol=1e-9)
    # the gem's product, row-vector form: L_row = S R H1 H2
    Lrow = np.swapaxes(L, -1, -2)
    assert rel_err(s[:, :, None] * Rrow @ H1 @ H2, Lrow) < 1e-11
    # the public column-vector factors are the transposes
    f = ad.decompose_linear(L)
    np.testing.assert_allclose(np.asarray(f.rotation), np.swapaxes(Rrow, -1, -2), atol=1e-15)
    np.testing.assert_allclose(np.asarray(f.h1), np.swapaxes(H1, -1, -2), atol=1e-15)
    np.testing.assert_allclose(np.asarray(f.h2), np.swapaxes(H2, -1, -2), atol=1e-15)
    # the same shear in world axes (the gem's H2 H1, column form) and in local axes (Thomas's)
    N = np.asarray(ad.local_shear_matrix(f.shear))
    np.testing.assert_allclose(np.asarray(f.h2 @ f.h1), np.asarray(f.rotation) @ N @ np.swapaxes(np.asarray(f.rotation), -1, -2), atol=1e-9)


def test_tensor_and_shear_matrix_conventions(x64):
    rng = np.random.default_rng(2)
    mu, v, w = rng.normal(size=(3, 3))
    T = np.asarray(ad.tensor(v, w))
    np.testing.assert_allclose(mu @ T, (mu @ v) * w, rtol=1e-14)  # the gem's row rule μ(v⊗ω) = (μ·v)ω
    np.testing.assert_allclose(T @ mu, (w @ mu) * v, rtol=1e-14)  # acting on a column vector
    n = np.array([0.0, 0.0, 1.0])
    H = np.asarray(ad.shear_matrix(n, np.array([1.0, 0.0, 0.0]), 0.5))
    np.testing.assert_allclose(H @ np.array([0.0, 0.0, 2.0]), [1.0, 0.0, 2.0])  # slides by tan φ · height
    np.testing.assert_allclose(H @ np.array([3.0, -1.0, 0.0]), [3.0, -1.0, 0.0])  # the plane is fixed
    np.testing.assert_allclose(np.asarray(ad.local_shear_matrix(jnp.array([1.0, 2.0, 3.0]))), [[1, 1, 2], [0, 1, 3], [0, 0, 1]])


# ---------------------------------------------------------------------------------------------
# exact arithmetic: the misprint, and the module against the exact factors


def test_exact_rational_factorisation_and_the_s2_misprint():
    rng = np.random.default_rng(3)
    seen_neg = 0
    for _ in range(25):
        Lcol = random_rational_linear(rng)
        Lrow = ftranspose(Lcol)
        S, R, H1, H2, (s1, s2, s3) = goldman_exact_rowvec(Lrow, "s3")
        seen_neg += s3 < 0
        # L = S R H1 H2 holds *exactly* with the divisor s3 ...
        assert fmat(fmat(fmat(S, R), H1), H2) == Lrow
        # ... R is exactly a rotation ...
        assert fmat(R, ftranspose(R)) == feye()
        # ... and the misprinted divisor s2 breaks the third row (and only it) unless s2 = s3
        S_, R_, H1_, H2_, _ = goldman_exact_rowvec(Lrow, "s2")
        bad = fmat(fmat(fmat(S_, R_), H1_), H2_)
        assert bad[0] == Lrow[0] and bad[1] == Lrow[1]
        g_nonzero = Lrow[2] != [s3 * x for x in R[2]]
        if s2 != s3 and g_nonzero:
            assert bad[2] != Lrow[2]
            # the error is (s3/s2 - 1) times (w·u*)u* + (w·v*)v*, exactly
            g = [Lrow[2][i] - s3 * R[2][i] for i in range(3)]
            assert [bad[2][i] - Lrow[2][i] for i in range(3)] == [(s3 / s2 - 1) * x for x in g]
        # the floating-point module agrees with the exact factors
        with jax.enable_x64(True):
            f = ad.decompose_linear(np.array(Lcol, dtype=np.float64))
            np.testing.assert_allclose(np.asarray(f.scale), [float(s1), float(s2), float(s3)], rtol=1e-13)
            np.testing.assert_allclose(np.asarray(f.rotation), np.array(ftranspose(R), dtype=float), atol=1e-13)
            np.testing.assert_allclose(np.asarray(f.h1), np.array(ftranspose(H1), dtype=float), atol=1e-12)
            np.testing.assert_allclose(np.asarray(f.h2), np.array(ftranspose(H2), dtype=float), atol=1e-12)
    assert 3 <= seen_neg <= 22  # both signs of det L were exercised


def test_h1_uses_u_star_not_omega():
    """Regression for the OCR/typo 'H1 = I + tan θ (v* ⊗ ω*)': only ω* = u* satisfies v* H1 = v* + (v·u*/s2) u*."""
    rng = np.random.default_rng(4)
    Lrow = ftranspose(random_rational_linear(rng))
    S, R, H1, H2, (s1, s2, s3) = goldman_exact_rowvec(Lrow)
    us, vs, ws = R
    v = Lrow[1]
    want = [vs[i] + fdot(v, us) / s2 * us[i] for i in range(3)]
    assert fmat([vs], H1)[0] == want
    # the other unit vectors that could stand for ω* (v* itself, w*) do not give the identity
    for other in (vs, ws):
        H = fadd(feye(), fouter(vs, other), fdot(v, us) / s2)
        assert fmat([vs], H)[0] != want or fdot(v, us) == 0


# ---------------------------------------------------------------------------------------------
# independent references


def test_agrees_with_scipy_householder_qr(x64):
    L = random_linear(5, 100)
    f = ad.decompose_linear(L, method="classical")
    for i in range(len(L)):
        Q, U = scipy.linalg.qr(L[i])
        D = np.sign(np.diag(U))
        Q, U = Q * D, D[:, None] * U  # positive diagonal: the unique QR
        R = np.asarray(f.rotation[i])
        s = np.asarray(f.scale[i])
        np.testing.assert_allclose(np.abs(s), np.diag(U), rtol=1e-10)
        np.testing.assert_allclose(R[:, :2], Q[:, :2], atol=1e-10)  # u*, v*
        np.testing.assert_allclose(R[:, 2] * np.sign(s[2]), Q[:, 2], atol=1e-10)  # w* up to the mirror
        N = np.asarray(ad.local_shear_matrix(f.shear[i]))
        np.testing.assert_allclose(N * np.abs(s), U, atol=1e-10 * np.abs(U).max())


def test_agrees_with_thomas_unmatrix(x64):
    L = random_linear(6, 200)
    f = ad.decompose_linear(L, mirror="xyz")
    for i in range(len(L)):
        scale, shear, rows = unmatrix_port(L[i].T)  # unmatrix works on row-vector matrices
        np.testing.assert_allclose(np.asarray(f.scale[i]), scale, rtol=1e-10)
        np.testing.assert_allclose(np.asarray(f.shear[i]), shear, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(np.asarray(f.rotation[i]), rows.T, atol=1e-10)
    # with the gem's own mirror rule the scales differ in sign only, and only when det < 0
    g = ad.decompose_linear(L, mirror="z")
    np.testing.assert_allclose(np.abs(np.asarray(g.scale)), np.abs(np.asarray(f.scale)), rtol=1e-12)
    neg = np.linalg.det(L) < 0
    assert np.all(np.asarray(g.scale)[neg, 0] > 0) and np.all(np.asarray(f.scale)[neg, 0] < 0)


def test_shear_free_matrices_agree_with_polar_and_svd(x64):
    """Without shear, L = R diag(s) with s > 0 is also the polar decomposition, and s are the singular values."""
    rng = np.random.default_rng(7)
    q = rng.normal(size=(30, 4))
    R = np.asarray(quat.to_matrix(jnp.asarray(q)))
    s = rng.uniform(0.2, 5.0, size=(30, 3))
    L = R * s[:, None, :]
    f = ad.decompose_linear(L)
    np.testing.assert_allclose(np.asarray(f.shear), 0.0, atol=1e-12)
    for i in range(30):
        U, P = scipy.linalg.polar(L[i])
        np.testing.assert_allclose(np.asarray(f.rotation[i]), U, atol=1e-12)
        np.testing.assert_allclose(np.diag(np.asarray(f.scale[i])), P, atol=1e-12)
        np.testing.assert_allclose(np.sort(np.asarray(f.scale[i])), np.sort(scipy.linalg.svdvals(L[i])), rtol=1e-12)
    # with a shear the factorisations differ (negative control for the comparison above)
    Ls = L[0] @ np.array([[1.0, 0.7, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    U, _ = scipy.linalg.polar(Ls)
    assert np.max(np.abs(np.asarray(ad.decompose_linear(Ls).rotation) - U)) > 0.1


def test_other_gram_schmidt_order_gives_other_factors_same_product(x64):
    """p. 112: running Gram–Schmidt in the order w, u, v gives a different factorisation of the same map."""
    L = random_linear(8, 20)
    perm = np.array([2, 0, 1])
    Pi = np.eye(3)[:, perm]  # (L Π) has columns w, u, v
    f = ad.decompose_linear(L)
    g = ad.decompose_linear(L @ Pi)
    rebuilt = np.asarray(ad.compose_linear(g.scale, g.shear, g.rotation)) @ Pi.T
    assert rel_err(rebuilt, L) < 1e-12
    assert np.all(np.max(np.abs(np.asarray(f.scale) - np.asarray(g.scale)), -1) > 1e-3)


# ---------------------------------------------------------------------------------------------
# numerical behaviour: loss of orthogonality and adversarial inputs


def test_orthogonality_loss_classical_vs_modified_vs_householder(x64):
    """Classical Gram–Schmidt (the gem's formulas) loses orthogonality like eps κ², modified like eps κ."""
    rng = np.random.default_rng(9)
    errs = {m: [] for m in ad.METHODS}
    kappas = [1e2, 1e4, 1e6, 1e7]
    for kappa in kappas:
        U1, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        V1, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        L = U1 @ np.diag([1.0, 1.0 / np.sqrt(kappa), 1.0 / kappa]) @ V1.T
        for m in ad.METHODS:
            Q, _ = ad.orthogonalize(L, method=m)
            Q = np.asarray(Q)
            errs[m].append(np.linalg.norm(Q.T @ Q - np.eye(3)))
    eps = np.finfo(np.float64).eps
    assert max(errs["householder"]) < 10 * eps
    assert errs["classical"][-1] > 1e3 * errs["modified"][-1]
    assert errs["classical"][-1] > 1e-6  # eps κ² = 2e-2 at κ = 1e7: orthogonality is gone
    assert max(e / (eps * k) for e, k in zip(errs["modified"], kappas)) < 10


@pytest.mark.parametrize(
    "L",
    [
        np.eye(3),
        -np.eye(3),
        np.diag([1e-8, 1.0, 1e8]),
        np.diag([2.0, -3.0, 0.5]),
        np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),  # a reflection (swap x and y)
        np.array([[1.0, 1e6, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),  # a huge shear
        np.array([[1.0, 1.0, 1.0], [0.0, 1e-9, 0.0], [0.0, 0.0, 1e-9]]),  # near-singular, κ ~ 1e9
        np.array([[0.0, 0.0, 2.0], [0.0, 3.0, 0.0], [-1.0, 0.0, 0.0]]),
    ],
    ids=["identity", "minus-identity", "wide-scales", "negative-scale", "swap-xy", "huge-shear", "near-singular", "antidiagonal"],
)
def test_adversarial_matrices(x64, L):
    for mirror in ad.MIRRORS:
        f = ad.decompose_linear(L, mirror=mirror)
        assert rel_err(ad.compose_linear(f.scale, f.shear, f.rotation), L) < 1e-14
        R = np.asarray(f.rotation)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) > 0
        assert np.prod(np.sign(np.asarray(f.scale))) == np.sign(np.linalg.det(L))


def test_pure_rotation_and_pure_scale_are_recovered(x64):
    q = quat.normalize(jnp.array([0.3, -0.5, 0.7, 0.2]))
    R = quat.to_matrix(q)
    f = ad.decompose_linear(R)
    np.testing.assert_allclose(np.asarray(f.scale), 1.0, rtol=1e-14)
    np.testing.assert_allclose(np.asarray(f.shear), 0.0, atol=1e-14)
    np.testing.assert_allclose(np.asarray(f.rotation), np.asarray(R), atol=1e-14)
    f = ad.decompose_linear(np.diag([2.0, 3.0, -4.0]))
    np.testing.assert_allclose(np.asarray(f.scale), [2.0, 3.0, -4.0])
    np.testing.assert_allclose(np.asarray(f.rotation), np.eye(3), atol=1e-15)


# ---------------------------------------------------------------------------------------------
# rank 2


def test_rank2_exact_rational():
    """L = S R H P exactly (pp. 113–115), P² = P, P = K O, and the text's 'v = w' is w/|w|."""
    rng = np.random.default_rng(10)
    for _ in range(15):
        Lrow = ftranspose(random_rational_linear(rng, rank=2))
        u, v, w = Lrow
        s1 = fsqrt(fdot(u, u))
        us = [x / s1 for x in u]
        vp = [v[i] - fdot(v, us) * us[i] for i in range(3)]
        s2 = fsqrt(fdot(vp, vp))
        vs = [x / s2 for x in vp]
        ws = [us[1] * vs[2] - us[2] * vs[1], us[2] * vs[0] - us[0] * vs[2], us[0] * vs[1] - us[1] * vs[0]]
        S = [[s1, F(0), F(0)], [F(0), s2, F(0)], [F(0), F(0), F(1)]]
        R = [us, vs, ws]
        H = fadd(feye(), fouter(vs, us), fdot(v, us) / s2)
        P = fadd(feye(), fouter(ws, [ws[i] - w[i] for i in range(3)]), F(-1))
        assert fmat(fmat(fmat(S, R), H), P) == Lrow
        assert fmat(P, P) == P
        assert fmat([us], P)[0] == us and fmat([vs], P)[0] == vs and fmat([ws], P)[0] == w
        assert fdot(w, ws) == 0
        K = fadd(feye(), fouter(ws, w))  # tan θ = |w|, direction w/|w|: tan θ (n ⊗ v) = n ⊗ w
        O = fadd(feye(), fouter(ws, ws), F(-1))
        assert fmat(K, O) == P
        # the module agrees (column form: the transposes)
        with jax.enable_x64(True):
            g = ad.decompose_linear_rank2(np.array(ftranspose(Lrow), dtype=np.float64), pivot=False)
            np.testing.assert_allclose(np.asarray(g.projection), np.array(ftranspose(P), dtype=float), atol=1e-13)
            np.testing.assert_allclose(np.asarray(g.h), np.array(ftranspose(H), dtype=float), atol=1e-13)
            np.testing.assert_allclose(np.asarray(g.k), np.array(ftranspose(K), dtype=float), atol=1e-13)
            np.testing.assert_allclose(np.asarray(g.orthogonal), np.array(ftranspose(O), dtype=float), atol=1e-13)


def _rank2(seed, n):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 3, 2)) @ rng.normal(size=(n, 2, 3))


def _rebuild_rank2(g):
    return np.asarray(g.projection @ g.h @ g.rotation * g.scale[..., None, :] @ jnp.swapaxes(g.permutation, -1, -2))


def test_rank2_factor_properties(x64):
    L = _rank2(11, 200)
    g = ad.decompose_linear_rank2(L)
    assert rel_err(_rebuild_rank2(g), L) < 1e-12
    P, O, K, R = map(np.asarray, (g.projection, g.orthogonal, g.k, g.rotation))
    np.testing.assert_allclose(P @ P, P, atol=1e-11)
    np.testing.assert_allclose(O, np.swapaxes(O, -1, -2), atol=1e-15)
    np.testing.assert_allclose(O @ O, O, atol=1e-14)
    np.testing.assert_allclose(O @ K, P, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.asarray(g.scale)[:, 2], 1.0)
    np.testing.assert_allclose(np.linalg.matrix_rank(P), 2)


def test_rank2_pivoting_when_u_parallel_to_v(x64):
    u = np.array([1.0, 2.0, -1.0])
    w = np.array([0.5, -1.0, 3.0])
    L = np.stack([u, -2.5 * u, w], axis=-1)  # columns u, v = -2.5 u, w
    g = ad.decompose_linear_rank2(L)
    assert rel_err(_rebuild_rank2(g), L) < 1e-14
    assert not np.allclose(np.asarray(g.permutation), np.eye(3))
    # without pivoting the gem's assumption fails and so does the factorisation (NaN: s2 = 0) ...
    with jax.enable_x64(True):
        bad = jax.jit(lambda L: ad.decompose_linear_rank2(L, pivot=False))(L)
    assert not np.all(np.isfinite(np.asarray(bad.h)))


def test_rank2_with_w_zero_is_an_orthogonal_projection(x64):
    """p. 114: if w = 0 the parallel projection is the orthogonal projection onto the u*v*-plane."""
    L = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [3.0, -1.0, 0.0]])
    g = ad.decompose_linear_rank2(L, pivot=False)
    np.testing.assert_allclose(np.asarray(g.projection), np.asarray(g.orthogonal), atol=1e-15)
    np.testing.assert_allclose(np.asarray(g.k), np.eye(3), atol=1e-15)
    assert rel_err(_rebuild_rank2(g), L) < 1e-14


def test_rank2_rejects_other_ranks(x64):
    with pytest.raises(ValueError, match="rank 2"):
        ad.decompose_linear_rank2(random_linear(12, 1)[0])
    with pytest.raises(ValueError, match="rank 2"):
        ad.decompose_linear_rank2(np.outer([1.0, 2.0, 3.0], [0.0, 1.0, -1.0]))
    # the formulas still multiply back for a full-rank L, but P is then no projection (negative control)
    L = random_linear(12, 1)[0]
    g = jax.jit(lambda L: ad.decompose_linear_rank2(L, pivot=False))(L)
    assert rel_err(_rebuild_rank2(g), L) < 1e-12
    P = np.asarray(g.projection)
    assert np.max(np.abs(P @ P - P)) > 1e-3


# ---------------------------------------------------------------------------------------------
# affine maps: the keyframing interface


def test_decompose_compose_affine_round_trips(x64):
    rng = np.random.default_rng(13)
    L = random_linear(13, 100)
    t = rng.normal(size=(100, 3)) * 10
    M = homog(L, t)
    for mirror in ad.MIRRORS:
        f = ad.decompose_affine(M, mirror=mirror)
        np.testing.assert_allclose(np.asarray(f.translation), t, rtol=0, atol=0)
        assert rel_err(ad.compose_affine(f), M) < 1e-13
        assert rel_err(ad.compose_affine(f.scale, f.shear, f.quaternion, f.translation), M) < 1e-13
        np.testing.assert_allclose(np.asarray(quat.to_matrix(f.quaternion)), np.asarray(f.rotation), atol=1e-13)
        assert np.all(np.asarray(f.quaternion)[:, 0] >= 0)
        np.testing.assert_allclose(np.linalg.norm(np.asarray(f.quaternion), axis=-1), 1.0, atol=1e-14)
    # 3 x 4 input, the same factors
    g = ad.decompose_affine(M[:, :3, :])
    np.testing.assert_allclose(np.asarray(g.scale), np.asarray(ad.decompose_affine(M).scale))
    # parameters -> matrix -> parameters
    q = quat.canonical(quat.normalize(jnp.asarray(rng.normal(size=(100, 4)))))
    s = rng.uniform(0.1, 4, size=(100, 3)) * np.array([1, 1, -1]) ** rng.integers(0, 2, size=(100, 1))
    h = rng.normal(size=(100, 3))
    f = ad.decompose_affine(ad.compose_affine(s, h, q, t))
    np.testing.assert_allclose(np.asarray(f.scale), s, rtol=1e-11)
    np.testing.assert_allclose(np.asarray(f.shear), h, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(np.asarray(f.quaternion), np.asarray(q), atol=1e-12)


def test_compose_affine_order_and_broadcasting(x64):
    s = jnp.array([2.0, 3.0, 4.0])
    h = jnp.array([0.5, 0.0, 0.0])
    q = quat.from_axis_angle(jnp.array([0.0, 0.0, 1.0]), jnp.pi / 2)
    t = jnp.array([10.0, 0.0, 0.0])
    M = np.asarray(ad.compose_affine(s, h, q, t))
    # e_y: scaled to (0,3,0), sheared to (1.5,3,0), rotated 90° about z to (-3,1.5,0), translated
    np.testing.assert_allclose(M @ np.array([0.0, 1.0, 0.0, 1.0]), [7.0, 1.5, 0.0, 1.0], atol=1e-14)
    B = ad.compose_affine(jnp.ones((5, 3)), rotation=jnp.eye(3), translation=jnp.zeros((2, 1, 3)))
    assert B.shape == (2, 5, 4, 4)
    np.testing.assert_allclose(np.asarray(ad.compose_affine(jnp.ones(3))), np.eye(4))


# ---------------------------------------------------------------------------------------------
# jit, vmap, dtypes, gradients


def test_jit_vmap_and_dtypes(dtype):
    L = jnp.asarray(random_linear(14, 16), dtype=dtype)
    M = jnp.asarray(homog(np.asarray(L, dtype=np.float64), np.ones((16, 3))), dtype=dtype)
    f = ad.decompose_affine(M)
    fj = jax.jit(ad.decompose_affine)(M)
    fv = jax.vmap(ad.decompose_affine)(M)
    for a, b, c in zip(f, fj, fv):
        assert a.dtype == dtype and b.dtype == dtype
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(np.asarray(a), np.asarray(c), rtol=1e-5, atol=1e-5)
    tol = 2e-5 if dtype == jnp.float32 else 1e-13
    assert rel_err(ad.compose_affine(f), M) < tol
    assert ad.compose_affine(f).dtype == dtype
    for m in ad.METHODS:
        g = jax.jit(lambda L: ad.decompose_linear(L, method=m))(L)
        assert g.scale.dtype == dtype and rel_err(ad.compose_linear(g.scale, g.shear, g.rotation), L) < 10 * tol


@pytest.mark.parametrize("method", ad.METHODS)
def test_gradients(x64, method):
    L = jnp.asarray(random_linear(15, 1)[0])
    M = jnp.asarray(homog(np.asarray(L), np.array([1.0, -2.0, 0.5])))
    f = lambda M: ad.decompose_affine(M, method=method)  # noqa: E731
    for field in ("scale", "shear", "translation"):
        check_grads(lambda M: getattr(f(M), field), (M,), order=2, modes=("fwd", "rev"))
    check_grads(lambda M: f(M).quaternion, (M,), order=1, modes=("fwd", "rev"))
    check_grads(lambda L: ad.decompose_linear(L, method=method).h2, (L,), order=1, modes=("fwd", "rev"))
    # closed form: s1 = |u|, so ds1/du = u* (and s1 does not depend on v, w)
    g = np.asarray(jax.grad(lambda L: ad.decompose_linear(L, method=method).scale[0])(L))
    np.testing.assert_allclose(g[:, 0], np.asarray(L[:, 0]) / np.linalg.norm(L[:, 0]), rtol=1e-12)
    np.testing.assert_allclose(g[:, 1:], 0.0, atol=1e-15)


def test_gradients_rank2(x64):
    L = jnp.asarray(_rank2(16, 1)[0])
    check_grads(lambda L: ad.decompose_linear_rank2(L, pivot=False).projection, (L,), order=1, modes=("fwd", "rev"))
    check_grads(lambda L: ad.decompose_linear_rank2(L).h, (L,), order=1, modes=("fwd", "rev"))


# ---------------------------------------------------------------------------------------------
# singular and bad inputs


def test_singular_linear_part_raises_eagerly_and_is_documented_under_jit(x64):
    L = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]).T  # columns dependent
    with pytest.raises(ValueError, match="singular"):
        ad.decompose_linear(L)
    with pytest.raises(ValueError, match="singular"):
        ad.decompose_affine(homog(L, np.zeros(3)))
    # under jit: Householder still gives a rotation and s3 at rounding level (huge or infinite shears)
    f = jax.jit(ad.decompose_linear)(L)
    R = np.asarray(f.rotation)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert abs(float(f.scale[2])) < 1e-14 * np.linalg.norm(L)
    # a zero column: classical Gram-Schmidt divides 0 by 0
    Z = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    g = jax.jit(lambda L: ad.decompose_linear(L, method="classical"))(Z)
    assert np.all(np.isnan(np.asarray(g.rotation)[:, 2]))
    h = jax.jit(ad.decompose_linear)(Z)
    assert float(h.scale[2]) == 0.0 and np.all(np.isfinite(np.asarray(h.rotation)))
    # a nearly singular but numerically regular matrix is accepted (negative control for the check)
    ad.decompose_linear(np.diag([1.0, 1.0, 1e-10]))


def test_bad_inputs():
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 3\)"):
        ad.decompose_linear(jnp.eye(4))
    with pytest.raises(ValueError, match=r"\(\.\.\., 4, 4\) or \(\.\.\., 3, 4\)"):
        ad.decompose_affine(jnp.eye(3))
    with pytest.raises(ValueError, match="method"):
        ad.decompose_linear(jnp.eye(3), method="qr")
    with pytest.raises(ValueError, match="mirror"):
        ad.decompose_linear(jnp.eye(3), mirror="x")
    P = jnp.eye(4).at[3, 2].set(1.0)
    with pytest.raises(ValueError, match="not affine"):
        ad.decompose_affine(P)
    jax.jit(ad.decompose_affine)(P)  # under jit the last row is ignored, as documented
    f = ad.decompose_affine(jnp.eye(4))
    with pytest.raises(ValueError, match="either"):
        ad.compose_affine(f, shear=jnp.zeros(3))
    with pytest.raises(ValueError, match="rotation"):
        ad.compose_affine(jnp.ones(3), rotation=jnp.eye(2))
    with pytest.raises(ValueError):
        ad.decompose_linear([["a", "b", "c"]] * 3)
    # NaN propagates instead of raising
    out = ad.decompose_linear(jnp.full((3, 3), jnp.nan))
    assert np.all(np.isnan(np.asarray(out.scale)))
