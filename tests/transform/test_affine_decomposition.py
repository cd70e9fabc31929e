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
# jitted entry points (one compilation per shape; the eager checks are tested separately)


def _dlin(L, method="householder", mirror="z"):
    """decompose_linear without its eager singularity check (its jitted core, shared with eager calls)."""
    return ad._decompose_linear_core(jnp.asarray(L), method, mirror)


def dlin(L, method="householder", mirror="z"):
    return jax.tree.map(np.asarray, _dlin(L, method, mirror))


def _drank2(L, pivot=True):
    return ad._rank2_core(jnp.asarray(L), pivot)


def drank2(L, pivot=True):
    return jax.tree.map(np.asarray, _drank2(L, pivot))


compose_linear = ad.compose_linear


def rns(f):
    """R N S from the factors, also for a non-orthogonal R (which compose_linear refuses outside jit)."""
    return np.asarray(f.rotation @ ad.local_shear_matrix(f.shear) * f.scale[..., None, :])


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
    L = random_linear(0, 64)
    assert (np.linalg.det(L) < 0).sum() > 20  # both orientations are exercised
    f = dlin(L, method, mirror)
    S = f.scale
    # both printed forms of the product
    assert rel_err(compose_linear(f.scale, f.shear, f.rotation), L) < 1e-13
    assert rel_err(f.h2 @ f.h1 @ f.rotation * S[:, None, :], L) < 1e-11
    R = f.rotation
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
    for H in (f.h1, f.h2):
        np.testing.assert_allclose(np.linalg.det(H), 1.0, atol=1e-9)
        G = H - np.eye(3)
        assert np.max(np.abs(G @ G)) < 1e-9 * (1 + np.max(np.abs(G)) ** 2)
        sv = np.linalg.svd(G, compute_uv=False)
        assert np.all(sv[:, 1] <= 1e-9 * (1 + sv[:, 0]))
    assert np.all(f.tan_psi >= 0)
    np.testing.assert_allclose(np.linalg.norm(f.r_star, axis=-1), 1.0, atol=1e-12)


def test_gem_identities_rowvec(x64):
    """The six identities of p. 110 on the row-vector matrices, and the boundary transposition."""
    L = random_linear(1, 64)
    out = jax.jit(ad._decompose_linear_rowvec)(jnp.swapaxes(jnp.asarray(L), -1, -2))
    Rrow, U, s, H1, H2, tan_theta, tan_psi, r_star = map(np.asarray, out)
    us, vs, ws = Rrow[:, 0], Rrow[:, 1], Rrow[:, 2]
    u, v, w = L[..., :, 0], L[..., :, 1], L[..., :, 2]  # the gem's rows are our columns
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
    f = dlin(L)
    np.testing.assert_allclose(f.rotation, np.swapaxes(Rrow, -1, -2), atol=1e-15)
    np.testing.assert_allclose(f.h1, np.swapaxes(H1, -1, -2), atol=1e-15)
    np.testing.assert_allclose(f.h2, np.swapaxes(H2, -1, -2), atol=1e-15)
    # the same shear in world axes (the gem's H2 H1, column form) and in local axes (Thomas's)
    N = np.asarray(ad.local_shear_matrix(f.shear))
    np.testing.assert_allclose(f.h2 @ f.h1, f.rotation @ N @ np.swapaxes(f.rotation, -1, -2), atol=1e-9)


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


def test_exact_rational_factorisation_and_the_s2_misprint(x64):
    rng = np.random.default_rng(3)
    cases = [random_rational_linear(rng) for _ in range(25)]
    f = dlin(np.array(cases, dtype=np.float64))
    seen_neg = 0
    for i, Lcol in enumerate(cases):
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
        g = [Lrow[2][k] - s3 * R[2][k] for k in range(3)]  # (w·u*)u* + (w·v*)v*
        # the error is (s3/s2 - 1) times that vector, exactly
        assert [bad[2][k] - Lrow[2][k] for k in range(3)] == [(s3 / s2 - 1) * x for x in g]
        if s2 != s3 and any(g):
            assert bad[2] != Lrow[2]
        # the floating-point module agrees with the exact factors
        np.testing.assert_allclose(f.scale[i], [float(s1), float(s2), float(s3)], rtol=1e-13)
        np.testing.assert_allclose(f.rotation[i], np.array(ftranspose(R), dtype=float), atol=1e-13)
        np.testing.assert_allclose(f.h1[i], np.array(ftranspose(H1), dtype=float), atol=1e-12)
        np.testing.assert_allclose(f.h2[i], np.array(ftranspose(H2), dtype=float), atol=1e-12)
    assert 3 <= seen_neg <= 22  # both signs of det L were exercised


def test_h1_uses_u_star_not_omega():
    """Regression for 'H1 = I + tan θ (v* ⊗ ω*)' as printed: only ω* = u* gives v* H1 = v* + (v·u*/s2) u*."""
    rng = np.random.default_rng(4)
    Lrow = ftranspose(random_rational_linear(rng))
    S, R, H1, H2, (s1, s2, s3) = goldman_exact_rowvec(Lrow)
    us, vs, ws = R
    v = Lrow[1]
    assert fdot(v, us) != 0
    want = [vs[i] + fdot(v, us) / s2 * us[i] for i in range(3)]
    assert fmat([vs], H1)[0] == want
    # the other unit vectors that could stand for ω* (v* itself, w*) do not give the identity
    for other in (vs, ws):
        H = fadd(feye(), fouter(vs, other), fdot(v, us) / s2)
        assert fmat([vs], H)[0] != want


# ---------------------------------------------------------------------------------------------
# independent references


def test_agrees_with_scipy_householder_qr(x64):
    L = random_linear(5, 64)
    f = dlin(L, method="classical")
    for i in range(len(L)):
        Q, U = scipy.linalg.qr(L[i])
        D = np.sign(np.diag(U))
        Q, U = Q * D, D[:, None] * U  # positive diagonal: the unique QR
        R, s = f.rotation[i], f.scale[i]
        np.testing.assert_allclose(np.abs(s), np.diag(U), rtol=1e-10)
        np.testing.assert_allclose(R[:, :2], Q[:, :2], atol=1e-10)  # u*, v*
        np.testing.assert_allclose(R[:, 2] * np.sign(s[2]), Q[:, 2], atol=1e-10)  # w* up to the mirror
        N = np.asarray(ad.local_shear_matrix(f.shear[i]))
        np.testing.assert_allclose(N * s, np.diag([1.0, 1.0, np.sign(s[2])]) @ U, atol=1e-10 * np.abs(U).max())


def test_agrees_with_thomas_unmatrix(x64):
    L = random_linear(6, 64)
    f = dlin(L, mirror="xyz")
    for i in range(len(L)):
        scale, shear, rows = unmatrix_port(L[i].T)  # unmatrix works on row-vector matrices
        np.testing.assert_allclose(f.scale[i], scale, rtol=1e-10)
        np.testing.assert_allclose(f.shear[i], shear, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(f.rotation[i], rows.T, atol=1e-10)
    # with the gem's own mirror rule the scales differ in sign only, and only when det < 0
    g = dlin(L, mirror="z")
    np.testing.assert_allclose(np.abs(g.scale), np.abs(f.scale), rtol=1e-12)
    neg = np.linalg.det(L) < 0
    assert neg.any() and np.all(g.scale[neg, 0] > 0) and np.all(f.scale[neg, 0] < 0)


def test_shear_free_matrices_agree_with_polar_and_svd(x64):
    """Without shear, L = R diag(s) with s > 0 is also the polar decomposition, and s are the singular values."""
    rng = np.random.default_rng(7)
    q = rng.normal(size=(30, 4))
    R = np.asarray(quat.to_matrix(jnp.asarray(q)))
    s = rng.uniform(0.2, 5.0, size=(30, 3))
    L = R * s[:, None, :]
    f = dlin(L)
    np.testing.assert_allclose(f.shear, 0.0, atol=1e-12)
    for i in range(30):
        U, P = scipy.linalg.polar(L[i])
        np.testing.assert_allclose(f.rotation[i], U, atol=1e-12)
        np.testing.assert_allclose(np.diag(f.scale[i]), P, atol=1e-12)
        np.testing.assert_allclose(np.sort(f.scale[i]), np.sort(scipy.linalg.svdvals(L[i])), rtol=1e-12)
    # with a shear the factorisations differ (negative control for the comparison above)
    Ls = L[0] @ np.array([[1.0, 0.7, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    U, _ = scipy.linalg.polar(Ls)
    assert np.max(np.abs(dlin(Ls).rotation - U)) > 0.1


def test_other_gram_schmidt_order_gives_other_factors_same_product(x64):
    """p. 112: running Gram–Schmidt in the order w, u, v gives a different factorisation of the same map."""
    L = random_linear(8, 64)
    Pi = np.eye(3)[:, [2, 0, 1]]  # (L Π) has columns w, u, v
    f, g = dlin(L), dlin(L @ Pi)
    assert rel_err(np.asarray(compose_linear(g.scale, g.shear, g.rotation)) @ Pi.T, L) < 1e-12
    assert np.all(np.max(np.abs(f.scale - g.scale), -1) > 1e-3)


# ---------------------------------------------------------------------------------------------
# numerical behaviour: loss of orthogonality and adversarial inputs


def test_orthogonality_loss_classical_vs_modified_vs_householder(x64):
    """Classical Gram–Schmidt (the gem's formulas) loses orthogonality like eps κ², modified like eps κ.

    Columns (1, δ, 0), (1, 0, δ), (1, 0, 0): κ ≈ 3/δ (a Läuchli-type matrix).
    """
    orth = jax.jit(lambda L: [ad.orthogonalize(L, method=m)[0] for m in ad.METHODS])
    errs = {m: [] for m in ad.METHODS}
    deltas = [1e-4, 1e-6]
    for d in deltas:
        L = np.array([[1.0, 1.0, 1.0], [d, 0.0, 0.0], [0.0, d, 0.0]])
        for m, Q in zip(ad.METHODS, orth(L)):
            Q = np.asarray(Q)
            errs[m].append(np.linalg.norm(Q.T @ Q - np.eye(3)))
    eps = np.finfo(np.float64).eps
    assert max(errs["householder"]) < 10 * eps
    assert errs["classical"][1] > 1e-6 and errs["classical"][1] / errs["classical"][0] > 1e3  # ~ κ²
    assert errs["modified"][1] < 1e-9 and errs["modified"][1] / errs["modified"][0] < 3e3  # ~ κ
    assert max(e * d / eps for e, d in zip(errs["modified"], deltas)) < 10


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
        f = ad.decompose_linear(L, mirror=mirror)  # eager: the singularity check must let these through
        assert rel_err(rns(f), L) < 1e-14  # R need not be orthogonal here (compose_linear would refuse it)
        R = np.asarray(f.rotation)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) > 0
        assert np.prod(np.sign(np.asarray(f.scale))) == np.sign(np.linalg.det(L))


def test_pure_rotation_and_pure_scale_are_recovered(x64):
    q = quat.normalize(jnp.array([0.3, -0.5, 0.7, 0.2]))
    R = np.asarray(quat.to_matrix(q))
    f = dlin(R)
    np.testing.assert_allclose(f.scale, 1.0, rtol=1e-14)
    np.testing.assert_allclose(f.shear, 0.0, atol=1e-14)
    np.testing.assert_allclose(f.rotation, R, atol=1e-14)
    f = dlin(np.diag([2.0, 3.0, -4.0]))
    np.testing.assert_allclose(f.scale, [2.0, 3.0, -4.0])
    np.testing.assert_allclose(f.rotation, np.eye(3), atol=1e-15)


# ---------------------------------------------------------------------------------------------
# rank 2


def test_rank2_exact_rational(x64):
    """L = S R H P exactly (pp. 113–115), P² = P, P = K O, and the text's 'v = w' is w/|w|."""
    rng = np.random.default_rng(10)
    cases = [ftranspose(random_rational_linear(rng, rank=2)) for _ in range(15)]
    g = drank2(np.array([ftranspose(c) for c in cases], dtype=np.float64), pivot=False)
    for i, Lrow in enumerate(cases):
        u, v, w = Lrow
        s1 = fsqrt(fdot(u, u))
        us = [x / s1 for x in u]
        vp = [v[k] - fdot(v, us) * us[k] for k in range(3)]
        s2 = fsqrt(fdot(vp, vp))
        vs = [x / s2 for x in vp]
        ws = [us[1] * vs[2] - us[2] * vs[1], us[2] * vs[0] - us[0] * vs[2], us[0] * vs[1] - us[1] * vs[0]]
        S = [[s1, F(0), F(0)], [F(0), s2, F(0)], [F(0), F(0), F(1)]]
        R = [us, vs, ws]
        H = fadd(feye(), fouter(vs, us), fdot(v, us) / s2)
        P = fadd(feye(), fouter(ws, [ws[k] - w[k] for k in range(3)]), F(-1))
        assert fmat(fmat(fmat(S, R), H), P) == Lrow
        assert fmat(P, P) == P
        assert fmat([us], P)[0] == us and fmat([vs], P)[0] == vs and fmat([ws], P)[0] == w
        assert fdot(w, ws) == 0
        K = fadd(feye(), fouter(ws, w))  # tan θ = |w|, direction w/|w|: tan θ (n ⊗ v) = n ⊗ w
        O = fadd(feye(), fouter(ws, ws), F(-1))
        assert fmat(K, O) == P
        # the module agrees (column form: the transposes)
        for got, want in ((g.projection, P), (g.h, H), (g.k, K), (g.orthogonal, O)):
            np.testing.assert_allclose(got[i], np.array(ftranspose(want), dtype=float), atol=1e-13)


def _rank2(seed, n):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 3, 2)) @ rng.normal(size=(n, 2, 3))


def _rebuild_rank2(g):
    return g.projection @ g.h @ g.rotation * g.scale[..., None, :] @ np.swapaxes(g.permutation, -1, -2)


def test_rank2_factor_properties(x64):
    L = _rank2(11, 64)
    g = drank2(L)
    assert rel_err(_rebuild_rank2(g), L) < 1e-12
    P, O, K, R = g.projection, g.orthogonal, g.k, g.rotation
    np.testing.assert_allclose(P @ P, P, atol=1e-11)
    np.testing.assert_allclose(O, np.swapaxes(O, -1, -2), atol=1e-15)
    np.testing.assert_allclose(O @ O, O, atol=1e-14)
    np.testing.assert_allclose(O @ K, P, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_allclose(g.scale[:, 2], 1.0)
    np.testing.assert_allclose(np.linalg.matrix_rank(P), 2)
    ad.decompose_linear_rank2(L[:3])  # eager: the rank check accepts them


def test_rank2_pivoting_when_u_parallel_to_v(x64):
    u = np.array([1.0, 2.0, -1.0])
    w = np.array([0.5, -1.0, 3.0])
    L = np.stack([u, -2.5 * u, w], axis=-1)  # columns u, v = -2.5 u, w
    g = jax.tree.map(np.asarray, ad.decompose_linear_rank2(L))
    assert rel_err(_rebuild_rank2(g), L) < 1e-14
    assert not np.allclose(g.permutation, np.eye(3))
    # without pivoting the gem's assumption fails: s2 is a rounding error and the shear meaningless
    bad = drank2(L, pivot=False)
    assert bad.scale[1] < 1e-14 and not np.max(np.abs(bad.h)) < 1e10


def test_rank2_with_w_zero_is_an_orthogonal_projection(x64):
    """p. 114: if w = 0 the parallel projection is the orthogonal projection onto the u*v*-plane."""
    L = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [3.0, -1.0, 0.0]])
    g = drank2(L, pivot=False)
    np.testing.assert_allclose(g.projection, g.orthogonal, atol=1e-15)
    np.testing.assert_allclose(g.k, np.eye(3), atol=1e-15)
    assert rel_err(_rebuild_rank2(g), L) < 1e-14


def test_rank2_rejects_other_ranks(x64):
    L = random_linear(12, 1)[0]
    with pytest.raises(ValueError, match="rank 2"):
        ad.decompose_linear_rank2(L)
    with pytest.raises(ValueError, match="rank 2"):
        ad.decompose_linear_rank2(np.outer([1.0, 2.0, 3.0], [0.0, 1.0, -1.0]))
    # the formulas still multiply back for a full-rank L, but P is then no projection (negative control)
    g = drank2(L, pivot=False)
    assert rel_err(_rebuild_rank2(g), L) < 1e-12
    assert np.max(np.abs(g.projection @ g.projection - g.projection)) > 1e-3


# ---------------------------------------------------------------------------------------------
# affine maps: the keyframing interface


def test_decompose_compose_affine_round_trips(x64):
    rng = np.random.default_rng(13)
    L = random_linear(13, 64)
    t = rng.normal(size=(64, 3)) * 10
    M = homog(L, t)
    dec, comp = ad.decompose_affine, ad.compose_affine  # eager calls run the modules' jitted cores
    for mirror in ad.MIRRORS:
        f = jax.tree.map(np.asarray, dec(M, mirror=mirror))
        np.testing.assert_array_equal(f.translation, t)
        assert rel_err(comp(ad.AffineFactors(*f)), M) < 1e-13
        assert rel_err(comp(f.scale, f.shear, f.quaternion, f.translation), M) < 1e-13
        np.testing.assert_allclose(np.asarray(quat.to_matrix(f.quaternion)), f.rotation, atol=1e-13)
        assert np.all(f.quaternion[:, 0] >= 0)
        np.testing.assert_allclose(np.linalg.norm(f.quaternion, axis=-1), 1.0, atol=1e-14)
    # 3 x 4 input, the same factors; eager call with its checks
    g = ad.decompose_affine(M[:5, :3, :])
    np.testing.assert_allclose(np.asarray(g.scale), np.asarray(ad.decompose_affine(M[:5]).scale))
    # parameters -> matrix -> parameters
    q = np.asarray(quat.canonical(quat.normalize(jnp.asarray(rng.normal(size=(64, 4))))))
    s = rng.uniform(0.1, 4, size=(64, 3)) * np.array([1, 1, -1]) ** rng.integers(0, 2, size=(64, 1))
    h = rng.normal(size=(64, 3))
    f = jax.tree.map(np.asarray, dec(comp(s, h, q, t)))
    np.testing.assert_allclose(f.scale, s, rtol=1e-11)
    np.testing.assert_allclose(f.shear, h, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(f.quaternion, q, atol=1e-12)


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
    L = random_linear(14, 8)
    M = jnp.asarray(homog(L, np.ones((8, 3))), dtype=dtype)
    f = ad.decompose_affine(M)
    fv = jax.jit(jax.vmap(ad.decompose_affine))(M)
    for a, c in zip(f, fv):
        assert a.dtype == dtype and c.dtype == dtype
        np.testing.assert_allclose(np.asarray(a), np.asarray(c), rtol=1e-5, atol=1e-5)
    tol = 2e-6 if dtype == jnp.float32 else 1e-14
    C = ad.compose_affine(f)
    assert C.dtype == dtype and rel_err(C, M) < tol
    if dtype == jnp.float32:  # the two Gram-Schmidt variants in single precision (float64: everywhere else)
        for m in ("classical", "modified"):
            g = _dlin(M[:, :3, :3], method=m)
            assert g.scale.dtype == dtype and rel_err(compose_linear(g.scale, g.shear, g.rotation), L) < 10 * tol


def test_gradients(x64):
    """The public affine interface, every output (quaternion and translation included), both modes. The three
    methods' linear factors are checked against central differences in the structured-matrix test below."""
    L = random_linear(15, 1)[0]
    A = homog(L, np.array([1.0, -2.0, 0.5]))[:3]  # the 3 x 4 form: every entry is free
    f = jax.jit(ad.decompose_affine)
    fwd, rev = jax.jit(jax.jacfwd(f))(jnp.asarray(A)), jax.jit(jax.jacrev(f))(jnp.asarray(A))
    h, num = 1e-6, []
    for i in range(3):
        for j in range(4):
            E = np.zeros((3, 4))
            E[i, j] = h
            num.append([(np.asarray(p) - np.asarray(m)) / (2 * h) for p, m in zip(f(A + E), f(A - E))])
    for k, key in enumerate(ad.AffineFactors._fields):
        want = np.stack([n[k] for n in num], -1).reshape(np.shape(fwd[k]))
        for mode, got in (("jacfwd", fwd[k]), ("jacrev", rev[k])):
            err = np.max(np.abs(np.asarray(got) - want))
            assert err < 1e-7, f"{mode} of {key} is off by {err:.3g}"


def test_gradients_rank2(x64):
    L = jnp.asarray(_rank2(16, 1)[0])
    check_grads(lambda L: _drank2(L).h, (L,), order=1, modes=("rev",))


# Structured inputs: the identity, shear-free scales, a pure xy shear (xz = yz = 0 in all three), a reflection,
# a matrix whose first two columns are orthogonal but w is not, and a generic one.
STRUCTURED = {
    "identity": np.eye(3),
    "scales": np.diag([2.0, 1.0, 0.5]),
    "xy-shear": np.array([[1.0, 0.3, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
    "mirror": np.diag([1.0, 1.0, -1.0]),
    "yz-shear": np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.4], [0.0, 0.0, 1.0]]),
    "generic": np.array([[1.2, 0.9, -0.3], [0.4, 1.1, 0.8], [-0.5, 0.3, 1.4]]),
}
SMOOTH_FACTORS = ("scale", "rotation", "shear", "h1", "h2", "tan_theta")  # differentiable at every nonsingular L


def _central_jacobian(f, L, h=1e-6):
    """d f / d L by central differences, shape f(L).shape + (3, 3)."""
    cols = []
    for i in range(3):
        for j in range(3):
            E = np.zeros((3, 3))
            E[i, j] = h
            cols.append((np.asarray(f(L + E)) - np.asarray(f(L - E))) / (2 * h))
    return np.stack(cols, -1).reshape(np.shape(f(L)) + (3, 3))


@pytest.mark.parametrize("method", ad.METHODS)
def test_gradients_of_every_factor_at_structured_matrices(x64, method):
    """jacfwd and jacrev of every smooth factor against central differences, at the identity, at zero shear,
    at xz = yz = 0 (where a direction-based H2 = I + tan(psi) r* w*^T has the wrong derivative) and elsewhere."""
    smooth = lambda L: tuple(getattr(_dlin(L, method), k) for k in SMOOTH_FACTORS)  # noqa: E731
    jf, jr = jax.jit(jax.jacfwd(smooth)), jax.jit(jax.jacrev(smooth))
    for name, L in STRUCTURED.items():
        fwd, rev = jf(jnp.asarray(L)), jr(jnp.asarray(L))
        # closed form: s1 = |u|, so d s1 / d u = u* and s1 does not depend on v, w
        ds1 = np.asarray(rev[0])[0]
        np.testing.assert_allclose(ds1[:, 0], L[:, 0] / np.linalg.norm(L[:, 0]), rtol=1e-12)
        np.testing.assert_allclose(ds1[:, 1:], 0.0, atol=1e-15)
        for k, key in enumerate(SMOOTH_FACTORS):
            num = _central_jacobian(lambda A: smooth(jnp.asarray(A))[k], L)
            for mode, got in (("jacfwd", fwd[k]), ("jacrev", rev[k])):
                err = np.max(np.abs(np.asarray(got) - num))
                assert err < 1e-7, f"{method}, {name}: {mode} of {key} is off by {err:.3g}"


def test_tan_psi_and_r_star_are_not_differentiable_where_the_xz_yz_shear_vanishes(x64):
    """Where (w.u*) = (w.v*) = 0, tan(psi) = |g|/|s3| has a kink and the unit direction r* jumps (documented):
    the one-sided derivatives of tan(psi) are +1 and -1 along L[0, 2], and r* flips from u* to -u*."""
    f = jax.jit(lambda L: _dlin(L)[6:8])  # tan_psi, r_star
    h = 1e-7
    for L in (np.eye(3), np.diag([2.0, 1.0, 0.5])):
        E = np.zeros((3, 3))
        E[0, 2] = h
        (t0, r0), (tp, rp), (tm, rm) = (tuple(map(np.asarray, f(jnp.asarray(A)))) for A in (L, L + E, L - E))
        s3 = L[2, 2]
        np.testing.assert_allclose([(tp - t0) / h, (tm - t0) / -h], [1 / s3, -1 / s3], rtol=1e-6)
        np.testing.assert_allclose(rp, [1.0, 0.0, 0.0], atol=1e-9)
        np.testing.assert_allclose(rm, [-1.0, 0.0, 0.0], atol=1e-9)
        np.testing.assert_allclose(r0, [1.0, 0.0, 0.0], atol=1e-15)  # the documented choice r* = u* at g = 0
        # yet h2 = I + tan(psi) r* w*^T is smooth across it (the product of the two kinks)
        f2 = lambda A: np.asarray(_dlin(jnp.asarray(A)).h2)  # noqa: E731
        dh2 = (f2(L + E) - f2(L - E)) / (2 * h)
        np.testing.assert_allclose(dh2, np.outer([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]) / s3, atol=1e-6)


B_SCALED = np.array([[1.0, 0.2, 0.3], [0.1, 1.0, 0.4], [0.0, 0.3, 1.0]])


@pytest.mark.parametrize("c", [1e-300, 1e-160, 1e-100, 1e100, 1e155, 1e300])
def test_extreme_scales_are_accepted_and_scale_exactly(x64, c):
    """Regression: the singularity check and the Gram-Schmidt norms squared entries without rescaling, so
    1e155 B was refused by every method and 1e-160 B by classical Gram-Schmidt. The factors of c B are those of
    B with the scales multiplied by c, for every method."""
    for method in ad.METHODS:
        ref = dlin(B_SCALED, method)
        f = jax.tree.map(np.asarray, ad.decompose_linear(c * B_SCALED, method=method))  # eager: with the check
        np.testing.assert_allclose(f.scale / c, ref.scale, rtol=1e-14)
        for key in ("rotation", "shear", "h1", "h2", "tan_theta", "tan_psi", "r_star"):
            np.testing.assert_allclose(getattr(f, key), getattr(ref, key), rtol=1e-13, atol=1e-14, err_msg=key)
        assert rel_err(np.asarray(ad.compose_linear(f.scale, f.shear, f.rotation)) / c, B_SCALED) < 1e-14
        ad.decompose_affine(homog(c * B_SCALED, np.ones(3)), method=method)
    # negative control: a singular matrix at the same scale is still refused
    S = c * np.stack([B_SCALED[:, 0], B_SCALED[:, 1], B_SCALED[:, 0] - 2 * B_SCALED[:, 1]], -1)
    with pytest.raises(ValueError, match="singular"):
        ad.decompose_linear(S)


@pytest.mark.parametrize("c", [1e-30, 1e30])
def test_extreme_scales_float32(c):
    """In float32 squares over- and underflow already beyond about 1e19 and 1e-19."""
    B = jnp.asarray(c * B_SCALED, dtype=jnp.float32)
    ref = dlin(jnp.asarray(B_SCALED, dtype=jnp.float32))
    for method in ad.METHODS:
        f = jax.tree.map(np.asarray, ad.decompose_linear(B, method=method))
        np.testing.assert_allclose(f.scale / c, ref.scale, rtol=1e-5)
        np.testing.assert_allclose(f.shear, ref.shear, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(f.rotation, ref.rotation, atol=1e-6)


def test_rank2_extreme_scales(x64):
    L = _rank2(17, 1)[0]
    ref = drank2(L)
    for c in (1e-160, 1e155):
        g = jax.tree.map(np.asarray, ad.decompose_linear_rank2(c * L))
        np.testing.assert_array_equal(g.permutation, ref.permutation)
        np.testing.assert_allclose(g.scale[:2] / c, ref.scale[:2], rtol=1e-13)
        np.testing.assert_allclose(g.rotation, ref.rotation, atol=1e-13)
        np.testing.assert_allclose(g.h, ref.h, atol=1e-12)
        # P = I - (w* - w) w*^T mixes the unit w* with w, so the product P H R S is exact only up to about
        # eps max(1, |w|) max(1, |L|) (documented): far from unit scale the factors stay right, the product does not
        LP, got = c * L @ g.permutation, g.projection @ g.h @ g.rotation * g.scale[None, :]
        bound = 1e-14 * max(1.0, np.abs(LP[:, 2]).max()) * max(1.0, np.abs(LP).max())
        assert np.max(np.abs(got - LP)) < bound


def test_error_messages_keep_small_numbers(x64):
    """Regression: the rank-2 message rounded sigma2 = 1e-8 to '0.0'."""
    with pytest.raises(ValueError, match=r"1e-08"):
        ad.decompose_linear_rank2(np.diag([1e8, 1e-8, 0.0]))
    with pytest.raises(ValueError, match=r"s3 = 0 .*column 3"):
        ad.decompose_linear(np.diag([1.0, 1.0, 0.0]))


# ---------------------------------------------------------------------------------------------
# singular and bad inputs


def test_singular_linear_part_raises_eagerly_and_is_documented_under_jit(x64):
    u, v = np.array([1.0, 2.0, 3.0]), np.array([0.0, 1.0, 1.0])
    L = np.stack([u, v, 2 * u - v], axis=-1)  # w in the plane of u and v
    with pytest.raises(ValueError, match="singular"):
        ad.decompose_linear(L)
    with pytest.raises(ValueError, match="singular"):
        ad.decompose_affine(homog(L, np.zeros(3)))
    with pytest.raises(ValueError, match="singular"):
        ad.decompose_linear(np.stack([u, -3 * u, v], axis=-1))  # u ∥ v: s2 vanishes
    # under jit: Householder still gives a rotation, and s3 at rounding level (huge or infinite shears)
    f = dlin(L)
    np.testing.assert_allclose(f.rotation.T @ f.rotation, np.eye(3), atol=1e-14)
    assert abs(f.scale[2]) < 1e-14 * np.linalg.norm(L)
    # a zero column: classical Gram-Schmidt divides 0 by 0
    Z = np.diag([1.0, 1.0, 0.0])
    assert np.all(np.isnan(dlin(Z, method="classical").rotation[:, 2]))
    h = dlin(Z)
    assert h.scale[2] == 0.0 and np.all(np.isfinite(h.rotation)) and not np.all(np.isfinite(h.shear))
    # nearly singular but numerically regular matrices are accepted (negative control for the check)
    ad.decompose_linear(np.diag([1.0, 1.0, 1e-10]))
    ad.decompose_linear(np.stack([u, v, 2 * u - v + 1e-9], axis=-1))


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
    np.testing.assert_allclose(np.asarray(jax.jit(ad.decompose_affine)(P).scale), 1.0)  # under jit the last row is ignored
    f = ad.decompose_affine(jnp.eye(4))
    with pytest.raises(ValueError, match="either"):
        ad.compose_affine(f, shear=jnp.zeros(3))
    with pytest.raises(ValueError, match="rotation"):
        ad.compose_affine(jnp.ones(3), rotation=jnp.eye(2))
    with pytest.raises(ValueError, match="scale"):
        ad.compose_affine(jnp.ones(2))
    # NaN propagates instead of raising
    out = ad.decompose_linear(jnp.full((3, 3), jnp.nan))
    assert np.all(np.isnan(np.asarray(out.scale)))


def test_world_axis_product_needs_an_orthogonal_frame(x64):
    """Gram-Schmidt reproduces L = R N S to rounding whatever the frame's orthogonality, but Goldman's world-axis
    product H2 H1 R S = R N (R^T R) S also needs R^T R = I: the non-default methods lose it at kappa ~ 3e7."""
    L = np.array([[1.0, 1.0, 1.0], [1e-7, 0.0, 0.0], [0.0, 1e-7, 0.0]])
    for method in ad.METHODS:
        f = dlin(L, method)
        assert np.max(np.abs(np.asarray(rns(f)) - L)) < 1e-14
        world = np.max(np.abs(f.h2 @ f.h1 @ f.rotation * f.scale[None, :] - L))
        if method == "householder":
            assert world < 1e-14
        else:
            assert world > 1e-3, (method, world)


def test_the_singular_affine_factors_have_rank_two(x64):
    """p. 116 lists two scales, two shears, a rotation, an orthogonal projection and a translation for 'every singular
    affine map': with nonzero scales that product always has rank exactly 2, so ranks 0 and 1 are not covered."""
    rng = np.random.default_rng(18)
    for _ in range(20):
        s = rng.uniform(0.1, 5, size=3) * rng.choice([-1, 1], size=3)
        S = np.diag([s[0], s[1], 1.0])  # the gem's two scales
        n, d = rng.normal(size=(2, 3))
        d -= (d @ n) / (n @ n) * n
        n, d = n / np.linalg.norm(n), d / np.linalg.norm(d)
        H = np.eye(3) + rng.normal() * np.outer(d, n)  # shear with normal n along d (shear_matrix's form)
        H2 = np.eye(3) + rng.normal() * np.outer(n, d)
        R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R *= np.sign(np.linalg.det(R))  # a rotation
        m = rng.normal(size=3)
        O = np.eye(3) - np.outer(m, m) / (m @ m)  # orthogonal projection onto a plane
        L = O @ H2 @ H @ R @ S
        assert np.linalg.matrix_rank(L) == 2
    # and the module refuses a rank-1 map instead of returning such factors (eagerly)
    with pytest.raises(ValueError, match="rank 2"):
        ad.decompose_linear_rank2(np.outer([1.0, 2.0, -1.0], [0.5, 0.5, 1.0]))


# ---------------------------------------------------------------------------------------------
# review of the chapter (B+): regressions, each failed on the code before its fix


L_REVIEW = np.array([[1.2, -0.1, 0.2], [0.8, 1.1, 0.2], [-0.2, 0.1, 0.6]])


@pytest.mark.parametrize("c", [3e307, 1e308])
def test_entries_near_the_overflow_threshold_scale_exactly(x64, c):
    """Regression: at 3e307 Householder returned scales off by 0.12, shears off by 0.59 and a 'rotation' with
    |R^T R - I| = 0.32 (at 1e308 infinite shears); classical and modified at 6e307 returned zero shears. The core
    now factors L 2^-e (exact) and multiplies the scales by 2^e."""
    B = L_REVIEW / np.abs(L_REVIEW).max()  # largest entry 1: c B is finite
    for method in ad.METHODS:
        ref = dlin(B, method)
        f = jax.tree.map(np.asarray, ad.decompose_linear(c * B, method=method))
        np.testing.assert_allclose(f.scale / c, ref.scale, rtol=1e-14, err_msg=method)
        for key in ("rotation", "shear", "h1", "h2", "tan_theta", "tan_psi", "r_star"):
            np.testing.assert_allclose(getattr(f, key), getattr(ref, key), rtol=1e-13, atol=1e-14, err_msg=key)
        Q, U = (np.asarray(x) for x in ad.orthogonalize(c * B, method=method))
        np.testing.assert_allclose(Q.T @ Q, np.eye(3), atol=1e-13)
        np.testing.assert_allclose(U / c, np.asarray(ad.orthogonalize(B, method=method)[1]), rtol=1e-13, atol=1e-14)


def test_entries_near_the_float32_overflow_threshold():
    """Regression: float32 at 2e38 gave infinite shears."""
    B = jnp.asarray(L_REVIEW / np.linalg.norm(L_REVIEW, axis=0).max(), dtype=jnp.float32)  # column norms <= 1
    ref = dlin(B)
    for method in ad.METHODS:
        f = jax.tree.map(np.asarray, ad.decompose_linear(jnp.float32(3e38) * B, method=method))
        assert np.all(np.isfinite(f.shear)), method
        np.testing.assert_allclose(f.scale / 3e38, ref.scale, rtol=1e-5)
        np.testing.assert_allclose(f.shear, ref.shear, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(f.rotation, ref.rotation, atol=1e-6)


def test_gradient_of_the_rescaled_core_at_the_identity_and_large_entries(x64):
    """The power of two is held constant: d scale / dL is the same at L and (up to 2^e) at 2^e L."""
    g1 = jax.jacobian(lambda L: ad.decompose_linear(L).scale)(jnp.eye(3))
    g2 = jax.jacobian(lambda L: ad.decompose_linear(L).scale)(2.0**600 * jnp.eye(3))
    np.testing.assert_allclose(np.asarray(g2), np.asarray(g1), atol=1e-14)
    # jnp.ldexp's derivative is wrong at x = 0 (an off-diagonal zero of the identity): the scaling avoids it
    g3 = jax.jacobian(lambda L: ad.decompose_linear(L).shear)(2.0**600 * jnp.eye(3))
    np.testing.assert_allclose(np.asarray(g3) * 2.0**600, np.asarray(jax.jacobian(lambda L: ad.decompose_linear(L).shear)(jnp.eye(3))), atol=1e-14)


def test_a_4x4_rotation_matrix_is_not_read_as_four_quaternions(x64):
    """Regression: compose_linear(..., rotation=np.eye(4)) returned shape (4, 3, 3) and compose_affine (4, 4, 4)."""
    with pytest.raises(ValueError, match="quaternion="):
        ad.compose_linear(jnp.ones(3), jnp.zeros(3), np.eye(4))
    with pytest.raises(ValueError, match="quaternion="):
        ad.compose_affine(jnp.ones(3), rotation=np.eye(4))
    # quaternions by keyword, also a batch of four
    q = quat.normalize(jnp.array([[1.0, 0, 0, 0], [0.9, 0.3, -0.2, 0.4], [0.0, 1, 0, 0], [0.5, 0.5, 0.5, 0.5]]))
    by_kw = ad.compose_affine(jnp.ones(3), quaternion=q)
    assert by_kw.shape == (4, 4, 4)
    np.testing.assert_allclose(np.asarray(by_kw[:, :3, :3]), np.asarray(quat.to_matrix(q)), atol=1e-15)
    np.testing.assert_allclose(np.asarray(ad.compose_affine(jnp.ones(3), rotation=q)), np.asarray(by_kw))  # old form
    np.testing.assert_allclose(np.asarray(ad.compose_linear(jnp.ones(3), jnp.zeros(3), quaternion=q[1])),
                               np.asarray(quat.to_matrix(q[1])), atol=1e-15)
    with pytest.raises(ValueError, match="not both"):
        ad.compose_linear(jnp.ones(3), jnp.zeros(3), jnp.eye(3), quaternion=q[0])
    with pytest.raises(ValueError, match=r"\(\.\.\., 4\)"):
        ad.compose_affine(jnp.ones(3), quaternion=jnp.eye(3))


def test_compose_rejects_non_rotations_and_zero_quaternions(x64):
    """Regression: 2 I was accepted as a rotation and a zero quaternion gave a NaN matrix, silently."""
    with pytest.raises(ValueError, match="rotation"):
        ad.compose_linear(jnp.ones(3), jnp.zeros(3), 2 * jnp.eye(3))
    with pytest.raises(ValueError, match="det"):
        ad.compose_affine(jnp.ones(3), rotation=jnp.diag(jnp.array([1.0, 1.0, -1.0])))
    with pytest.raises(ValueError, match="zero"):
        ad.compose_affine(jnp.ones(3), rotation=jnp.zeros(4))
    with pytest.raises(ValueError, match="zero"):
        ad.compose_linear(jnp.ones(3), jnp.zeros(3), quaternion=jnp.zeros((2, 4)))
    # negative controls: rotations to rounding (float32 too) and non-unit quaternions are fine
    R32 = quat.to_matrix(quat.normalize(jnp.array([0.9, 0.3, -0.2, 0.4], dtype=jnp.float32)))
    ad.compose_linear(jnp.ones(3, jnp.float32), jnp.zeros(3, jnp.float32), R32)
    ad.compose_affine(jnp.ones(3), rotation=jnp.array([2.0, 0.0, 0.0, 0.0]))
    # under jit nothing is checked
    jax.jit(ad.compose_affine)(jnp.ones(3), None, 2 * jnp.eye(3))


def test_affine_bottom_row_of_nan_is_refused(x64):
    """Regression: a last row of NaN was dropped and finite factors returned."""
    M = homog(L_REVIEW, np.ones(3))
    M[3] = np.nan
    with pytest.raises(ValueError, match="not affine"):
        ad.decompose_affine(M)
    # NaN in the affine part still propagates
    M2 = homog(L_REVIEW, np.ones(3))
    M2[0, 0] = np.nan
    assert np.all(np.isnan(np.asarray(ad.decompose_affine(M2).scale)))


def test_rank2_without_pivoting_refuses_parallel_u_and_v(x64):
    """Regression: pivot=False with u ∥ v passed the rank check (the rank is 2) and returned s2 = 5e-16,
    tan theta = 5.6e15."""
    L = np.array([[1.0, 2.0, 0.0], [1.0, 2.0, 1.0], [0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match="parallel"):
        ad.decompose_linear_rank2(L, pivot=False)
    r = drank2(L)  # with pivoting it is fine
    assert np.max(np.abs(r.h)) < 10
    ad.decompose_linear_rank2(np.array([[1.0, 0.3, 1.3], [0.0, 1.0, 1.0], [0.0, 0.0, 0.0]]), pivot=False)  # control


def test_subnormal_input_and_overflowing_scale_messages_say_why(x64):
    """The CPU flushes subnormals to zero: L 1e-310 is refused, and the message must say so; a column norm above
    the largest float is an overflow, not a singular matrix."""
    with pytest.raises(ValueError, match="subnormal"):
        ad.decompose_linear(L_REVIEW * 1e-310)
    with pytest.raises(ValueError, match="overflows"):
        ad.decompose_linear(np.array([[1.5e308, 0.0, 0.0], [1.5e308, 1.0, 0.0], [0.0, 0.0, 1.0]]))  # |column 1| = 2.1e308
