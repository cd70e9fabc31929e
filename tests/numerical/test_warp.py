"""Tests for gems.numerical.warp (GG III, II.7, Shirley: nonuniform random point sets via warping).

* Change of variables by autodiff: ``area_factor(warp, uv) · pdf(warp(uv)) = 1`` at random points and at
  structured ones (the centre and the edges of the square, where the parameterisation is regular).
* Statistics (fixed keys, α = 1e-3 per test): each warp's output is mapped through the target's CDFs,
  derived here independently of the warp's algebra, and tested for uniformity (KS on marginals, χ² on a
  grid for the joint law); every test has a negative control that the same test, same size, rejects.
* Reparameterisation gradients against finite differences (common random numbers) and closed forms.
"""

import math

import emcee
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy import stats as st

from gems.numerical import warp as W

ALPHA = 1e-3
N = 20_000
Z_CRIT = st.norm.isf(ALPHA / 2)

A0, A1, A2 = np.array([0.0, 0.0, 0.0]), np.array([2.0, 0.0, 1.0]), np.array([0.5, 1.5, 0.0])
SECTOR = (0.4, 1.3, 0.5, 2.5)  # theta1, theta2, phi1, phi2 of the sphere sector
ANNULUS = (0.5, 2.0, 0.3, 2.0)  # r1, r2, theta1, theta2

# name: (warp, pdf, input dimension, structured points where the map is regular)
CENTRE, EDGES = [(0.5, 0.5)], [(0.0, 0.5), (1.0, 0.5), (0.5, 0.0), (0.5, 1.0)]
WARPS = {
    "disk": (lambda p: W.disk(p, 2.0), lambda x: W.disk_pdf(x, 2.0), 2, CENTRE + [(0.0, 0.5), (1.0, 0.5), (0.5, 1.0)]),
    "concentric": (lambda p: W.concentric_disk(p, 2.0), lambda x: W.disk_pdf(x, 2.0), 2, EDGES + [(0.0, 0.0), (1.0, 1.0), (0.2, 0.5)]),
    "annulus": (lambda p: W.annulus_sector(p, *ANNULUS), lambda x: W.annulus_sector_pdf(x, *ANNULUS), 2, CENTRE + EDGES),
    "phong": (lambda p: W.phong(p, 7.0), lambda x: W.phong_pdf(x, 7.0), 2, CENTRE + [(0.5, 0.0), (0.5, 1.0)]),
    "cosine": (W.cosine_hemisphere, lambda x: W.phong_pdf(x, 1.0), 2, CENTRE + [(0.5, 0.0), (0.5, 1.0)]),
    "hemisphere": (W.uniform_hemisphere, W.hemisphere_pdf, 2, CENTRE + [(1.0, 0.5), (0.5, 0.0), (0.5, 1.0)]),
    "tent": (W.tent, W.tent_pdf, 2, CENTRE + [(0.5, 0.25), (0.25, 0.75)]),
    "triangle": (lambda p: W.triangle(p, A0, A1, A2), lambda x: W.triangle_pdf(x, A0, A1, A2), 2, CENTRE + [(0.0, 0.5), (0.5, 0.0), (0.5, 1.0)]),
    "sphere": (W.sphere, W.sphere_pdf, 2, CENTRE + [(0.5, 0.0), (0.5, 1.0)]),
    "sector": (lambda p: W.sphere_sector(p, *SECTOR), lambda x: W.sphere_sector_pdf(x, *SECTOR), 2, CENTRE + EDGES),
    "ball": (lambda p: W.ball(p, 1.5), lambda x: W.ball_pdf(x, 1.5), 3, [(0.5, 0.5, 0.5), (0.5, 0.0, 1.0), (0.5, 1.0, 0.5)]),
    "conditional": (lambda p: W.conditional_2d(lambda x, y: x * x + y * y, p, order=4), lambda q: 1.5 * (q[..., 0] ** 2 + q[..., 1] ** 2), 2, CENTRE + EDGES),
}


def uniform(seed, k=2, n=N):
    return jax.random.uniform(jax.random.key(seed), (n, k))


def ks_p(x, cdf):
    return st.kstest(np.asarray(x, np.float64).ravel(), cdf).pvalue


def chi2_p(coords, bins=8):
    return W.grid_chi2_test(coords, bins).pvalue


# ---------------------------------------------------------------------------------------------
# change of variables by autodiff


@pytest.mark.parametrize("name", list(WARPS))
def test_change_of_variables_by_jacfwd(name, x64):
    fn, pdf, k, structured = WARPS[name]
    rng = np.random.default_rng(1)
    pts = np.concatenate([rng.uniform(0.001, 0.999, (32, k)), np.array(structured, np.float64)])
    check = jax.jit(lambda p: (lambda fac, x: fac * pdf(x))(*W.area_factor(fn, p, with_value=True)))
    prod = np.asarray(check(jnp.asarray(pts)))
    np.testing.assert_allclose(prod, 1.0, atol=1e-9, err_msg=name)


def test_the_naive_disk_and_the_book_rule_fail_the_jacobian_check(x64):
    pts = jnp.asarray(np.random.default_rng(2).uniform(0.05, 0.95, (16, 2)))
    naive = np.asarray(jax.jit(lambda p: W.area_factor(W.disk_naive, p) * W.disk_pdf(W.disk_naive(p)))(pts))
    assert np.abs(naive - 1).max() > 0.5  # the area factor is 2 pi v, not pi
    np.testing.assert_allclose(naive, 2 * np.asarray(pts[:, 1]), rtol=1e-12)
    f = lambda x, y: x * x + y * y
    book = lambda p: W.conditional_2d(f, p, rule="book", order=4)  # 4 Gauss-Legendre nodes: exact for these polynomials
    prod = np.asarray(jax.jit(lambda p: (lambda fac, x: fac * 1.5 * jnp.sum(x**2, -1))(*W.area_factor(book, p, with_value=True)))(pts))
    assert np.abs(prod - 1).max() > 0.05
    # for a separable density the book's rule is right: it gives the same points as the correct one
    g = lambda x, y: (1 + x) * (2 - y) ** 2
    both = jax.jit(lambda p: [W.conditional_2d(g, p, rule=r, order=4) for r in ("book", "correct")])(pts)
    np.testing.assert_allclose(np.asarray(both[0]), np.asarray(both[1]), atol=1e-12)


def test_counterexample_in_exact_rationals():
    # f = x + y on the unit square, x = 1, y = 1/2: the conditional CDF (2xy + y²)/(2x + 1) against the printed
    # F(x, y)/F(x, 1) with F(x, y) = (x²y + xy²)/2, in exact arithmetic (the notes' values 5/12 and 3/8)
    from fractions import Fraction as Fr

    x, y = Fr(1), Fr(1, 2)
    big_f = lambda a, b: (a * a * b + a * b * b) / 2
    assert (2 * x * y + y * y) / (2 * x + 1) == Fr(5, 12)
    assert big_f(x, y) / big_f(x, Fr(1)) == Fr(3, 8)


def test_table1_densities_integrate_to_one_by_quadrature():
    # scipy quadrature of the stated densities over their domains (in their own coordinates, Jacobians included)
    from scipy import integrate

    assert math.isclose(integrate.dblquad(lambda r, t: r / (np.pi * 2.0**2), 0, 2 * np.pi, 0, 2.0)[0], 1, rel_tol=1e-9)
    assert math.isclose(integrate.dblquad(lambda t, s: 2.0, 0, 1, 0, lambda s: 1 - s)[0], 1, rel_tol=1e-9)  # (s, t)
    r1, r2, t1, t2 = ANNULUS
    assert math.isclose(integrate.dblquad(lambda r, t: 2 / ((t2 - t1) * (r2**2 - r1**2)) * r, t1, t2, r1, r2)[0], 1, rel_tol=1e-9)
    for n in (0.0, 1.0, 7.5):
        val = integrate.dblquad(lambda th, ph: (n + 1) / (2 * np.pi) * np.cos(th) ** n * np.sin(th), 0, 2 * np.pi, 0, np.pi / 2)[0]
        assert math.isclose(val, 1, rel_tol=1e-9)
    th1, th2, p1, p2 = SECTOR
    val = integrate.dblquad(lambda th, ph: np.sin(th) / ((p2 - p1) * (np.cos(th1) - np.cos(th2))), p1, p2, th1, th2)[0]
    assert math.isclose(val, 1, rel_tol=1e-9)
    assert math.isclose(integrate.dblquad(lambda y, x: (1 - abs(x)) * (1 - abs(y)), -1, 1, -1, 1)[0], 1, rel_tol=1e-9)
    val = integrate.tplquad(lambda r, th, ph: 3 / (4 * np.pi * 1.5**3) * r * r * np.sin(th), 0, 2 * np.pi, 0, np.pi, 0, 1.5)[0]
    assert math.isclose(val, 1, rel_tol=1e-9)
    # the printed hemisphere sector covers pi steradians, the hemisphere 2 pi
    assert math.isclose(integrate.dblquad(lambda th, ph: np.sin(th), 0, np.pi, 0, np.pi / 2)[0], np.pi, rel_tol=1e-9)


def test_book_conditional_counterexample_x_plus_y(x64):
    # notes: f = x + y; at x = 1 the conditional CDF at y = 1/2 is 5/12, the printed rule gives 3/8:
    # so v = 5/12 (correct rule) and v = 3/8 (printed rule) must both land on y = 1/2
    f = lambda x, y: x + y
    uv = jnp.array([[1.0, 5 / 12], [1.0, 3 / 8]])
    good, book = (np.asarray(W.conditional_2d(f, uv, rule=r, order=4)) for r in ("correct", "book"))
    np.testing.assert_allclose([good[0, 1], book[1, 1]], 0.5, atol=1e-12)
    np.testing.assert_allclose([good[0, 0], book[1, 0]], 1.0, atol=1e-12)
    assert abs(good[1, 1] - 0.5) > 0.02 and abs(book[0, 1] - 0.5) > 0.02


# ---------------------------------------------------------------------------------------------
# statistics, each with a negative control


def test_disk_polar_and_concentric_pass_naive_fails():
    uv = uniform(10)
    for fn in (W.disk, W.concentric_disk):
        xy = np.asarray(fn(uv, 2.0), np.float64)
        r2 = np.sum(xy**2, 1) / 4.0
        th = np.mod(np.arctan2(xy[:, 1], xy[:, 0]), 2 * np.pi) / (2 * np.pi)
        assert ks_p(r2, st.uniform.cdf) > ALPHA and chi2_p(np.stack([r2, th], 1)) > ALPHA
        assert r2.max() <= 1 + 1e-6
    xy = np.asarray(W.disk_naive(uv, 2.0), np.float64)
    r2 = np.sum(xy**2, 1) / 4.0
    th = np.mod(np.arctan2(xy[:, 1], xy[:, 0]), 2 * np.pi) / (2 * np.pi)
    assert ks_p(r2, st.uniform.cdf) < 1e-10 and chi2_p(np.stack([r2, th], 1)) < 1e-10


def test_annulus_sector_marginals():
    r1, r2, t1, t2 = ANNULUS
    xy = np.asarray(W.annulus_sector(uniform(11), *ANNULUS), np.float64)
    r, th = np.linalg.norm(xy, axis=1), np.arctan2(xy[:, 1], xy[:, 0])
    fr = (r**2 - r1**2) / (r2**2 - r1**2)
    assert ks_p(fr, st.uniform.cdf) > ALPHA and ks_p(th, st.uniform(t1, t2 - t1).cdf) > ALPHA
    assert ks_p((r - r1) / (r2 - r1), st.uniform.cdf) < 1e-10  # a uniform radius is not what it gives
    # negative controls, the same two tests on wrong warps of the same numbers: r = r1 + v(r2 − r1) (no square
    # root) and θ = θ1 + u θ2 (the offset forgotten in the span)
    u, v = np.asarray(uniform(11), np.float64).T
    r_bad = r1 + v * (r2 - r1)
    assert ks_p((r_bad**2 - r1**2) / (r2**2 - r1**2), st.uniform.cdf) < ALPHA
    assert ks_p(t1 + u * t2, st.uniform(t1, t2 - t1).cdf) < ALPHA


@pytest.mark.parametrize("n", [0.0, 1.0, 10.0, 100.0])
def test_phong_lobe_marginals_and_mean(n):
    """The lobe's law for several exponents, with the power of each test stated.

    Power (N = 20 000, α = 1e-3; the tests see ``z^{n+1}``, so what counts is the relative error in n + 1):
    the joint χ² (8 × 8 cells) and the KS test reject an error of 10 % in n + 1 with power ≈ 1 (5 %: χ²
    about one time in two, KS more often; 2.5 %, i.e. a 5 % error in n at n = 1, almost never). The sharper
    test is on ``t = −(n + 1) log cos θ``, which is Exp(1) for the right exponent and ``(n + 1)/(n' + 1)``
    times Exp(1) for a wrong n': its mean over 3N points rejects a relative error of 2.5 % in n + 1 with
    power ≈ 0.997 (this key: 6.5 standard errors), while errors under about 1 % in n + 1 mostly pass
    unnoticed. Every test has its control below, at the same N and α.
    """
    d = np.asarray(W.phong(uniform(12), n), np.float64)
    z = d[:, 2]
    phi = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi) / (2 * np.pi)
    # ∫_0^θ (n+1)/(2π) cos^n t sin t dt · 2π = 1 − cos^{n+1} θ, so P(z ≤ c) = c^{n+1}
    assert chi2_p(np.stack([z ** (n + 1), phi], 1)) > ALPHA
    assert ks_p(z, lambda c: np.clip(c, 0, 1) ** (n + 1)) > ALPHA
    mean, se = z.mean(), z.std() / math.sqrt(N)
    assert abs(mean - (n + 1) / (n + 2)) < Z_CRIT * se
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1, atol=1e-6)
    u = np.asarray(uniform(12)[:, 0], np.float64)
    # negative control: the exponent without the sin θ of the solid angle, cos θ = (1 − u)^{1/n}
    if 0 < n <= 10:  # (for large n the two exponents are too close to tell apart at this N)
        assert ks_p((1 - u) ** (1 / n), lambda c: np.clip(c, 0, 1) ** (n + 1)) < 1e-10
    # negative controls for every test above: the module's warp of the same u with n + 1 off by 10 %
    z_bad = (1 - u) ** (1 / (1.1 * (n + 1)))
    assert chi2_p(np.stack([z_bad ** (n + 1), phi], 1)) < ALPHA
    assert ks_p(z_bad, lambda c: np.clip(c, 0, 1) ** (n + 1)) < ALPHA
    assert abs(z_bad.mean() - (n + 1) / (n + 2)) > Z_CRIT * z_bad.std() / math.sqrt(N)
    # the Exp(1) test over 3N points (two more keys, same shape: no new compilation), and its control: the
    # exponent n off by 5 % (n = 0: n + 1 off by 5 %), the reviewer's undetected mutant at n = 1
    zs = np.concatenate([z] + [np.asarray(W.phong(uniform(s), n), np.float64)[:, 2] for s in (112, 212)])
    us = np.concatenate([np.asarray(uniform(s)[:, 0], np.float64) for s in (12, 112, 212)])
    n_bad = 1.05 * n if n else 0.05
    for zz, ok in ((zs, True), ((1 - us) ** (1 / (n_bad + 1)), False)):
        t = -(n + 1) * np.log(zz)
        assert (abs(t.mean() - 1) < Z_CRIT / math.sqrt(len(t))) == ok, ok


def test_phong_n0_is_the_uniform_hemisphere_and_large_n_is_rayleigh():
    uv = uniform(13)
    np.testing.assert_allclose(np.asarray(W.phong(uv, 0.0)), np.asarray(W.uniform_hemisphere(uv)), atol=1e-6)
    n = 1e4
    theta = np.arccos(np.clip(np.asarray(W.phong(uv, n), np.float64)[:, 2], -1, 1))
    assert ks_p(theta * math.sqrt(n), st.rayleigh.cdf) > ALPHA  # cos^n θ ≈ exp(−nθ²/2)
    # negative controls, same test and size on wrong warps of the same u: θ from the Gaussian profile alone
    # (half-normal: the sin θ of the solid angle forgotten), and the module's formula with n + 1 off by 10 %
    u = np.asarray(uv[:, 0], np.float64)
    assert ks_p(st.halfnorm.ppf(u), st.rayleigh.cdf) < ALPHA
    assert ks_p(np.arccos((1 - u) ** (1 / (1.1 * (n + 1)))) * math.sqrt(n), st.rayleigh.cdf) < ALPHA


def test_uniform_hemisphere_passes_and_the_printed_phi2_fails():
    uv = uniform(14)

    def coords(d):
        d = np.asarray(d, np.float64)
        return np.stack([d[:, 2], np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi) / (2 * np.pi)], 1)

    assert chi2_p(coords(W.uniform_hemisphere(uv))) > ALPHA
    assert chi2_p(coords(W.book_hemisphere(uv))) < 1e-10
    assert np.asarray(W.book_hemisphere(uv))[:, 1].min() >= -1e-6  # it never leaves y >= 0: a quarter sphere


def test_cosine_integral_over_the_hemisphere_is_pi_and_the_book_recipe_covers_pi_steradians():
    uv = uniform(15)
    d = np.asarray(W.uniform_hemisphere(uv), np.float64)
    est, se = 2 * np.pi * d[:, 2].mean(), 2 * np.pi * d[:, 2].std() / math.sqrt(N)
    assert abs(est - np.pi) < Z_CRIT * se
    # negative control, same test and size: a hemisphere uniform in θ (cos θ = cos(πu/2)) gives 4 instead of π
    zb = np.cos(np.pi / 2 * np.asarray(uv[:, 0], np.float64))
    assert abs(2 * np.pi * zb.mean() - np.pi) > Z_CRIT * 2 * np.pi * zb.std() / math.sqrt(N)
    # the printed recipe's own density 1/((phi2 - phi1)(cos 0 - cos pi/2)) = 1/pi: total solid angle pi
    assert math.isclose(1 / float(W.sphere_sector_pdf(jnp.array([0.0, 0.6, 0.8]), 0.0, math.pi / 2, 0.0, math.pi)), math.pi, rel_tol=1e-6)
    assert math.isclose(1 / float(W.hemisphere_pdf(jnp.array([0.0, 0.6, 0.8]))), 2 * math.pi, rel_tol=1e-6)
    # cosine-weighted importance sampling of the same integral has zero variance: cos/(cos/pi) = pi
    c = np.asarray(W.cosine_hemisphere(uv), np.float64)[:, 2]
    np.testing.assert_allclose(c / (c / np.pi), np.pi)


def tent_cdf(x):
    x = np.clip(x, -1, 1)
    return np.where(x < 0, (1 + x) ** 2 / 2, 1 - (1 - x) ** 2 / 2)


def test_tent_passes_and_uniform_and_the_unbarred_formula_fail():
    xy = np.asarray(W.tent(uniform(16)), np.float64)
    assert np.abs(xy).max() <= 1
    assert ks_p(xy[:, 0], tent_cdf) > ALPHA and ks_p(xy[:, 1], tent_cdf) > ALPHA
    assert chi2_p(tent_cdf(xy)) > ALPHA  # the joint law: independence included
    # negative controls: a uniform square, and the printed density (1 - x)/2 per axis (no absolute values)
    sq = np.asarray(uniform(16), np.float64) * 2 - 1
    assert ks_p(sq[:, 0], tent_cdf) < 1e-10
    assert ks_p(xy[:, 0], lambda x: 1 - (1 - np.clip(x, -1, 1)) ** 2 / 4) < 1e-10
    # the joint test's control: both coordinates warped from u (right marginals, fully dependent)
    assert chi2_p(tent_cdf(np.asarray(W.tent(np.asarray(uniform(16))[:, [0, 0]]), np.float64))) < ALPHA


def test_tent_matches_scipy_triang():
    xy = np.asarray(W.tent(uniform(17)), np.float64)
    ref = st.triang(0.5, loc=-1, scale=2).rvs(size=(N, 2), random_state=0)
    assert st.ks_2samp(xy[:, 0], ref[:, 0]).pvalue > ALPHA and st.ks_2samp(xy[:, 1], ref[:, 1]).pvalue > ALPHA
    # negative control, same test and sizes: the tent without its absolute values, density (1 − x)/2, whose
    # inverse CDF is x = 1 − 2√(1 − u)
    bad = 1 - 2 * np.sqrt(1 - np.asarray(uniform(17), np.float64))
    assert st.ks_2samp(bad[:, 0], ref[:, 0]).pvalue < ALPHA and st.ks_2samp(bad[:, 1], ref[:, 1]).pvalue < ALPHA


def subtriangle_counts(s, t, k):
    """Counts in the k² congruent sub-triangles of s, t ≥ 0, s + t ≤ 1 (equal areas)."""
    i, j = np.floor(s * k).astype(int), np.floor(t * k).astype(int)
    upper = (s * k - i) + (t * k - j) > 1
    i, j = np.clip(i, 0, k - 1), np.clip(j, 0, k - 1)
    cell = np.where(upper, k * k + i * k + j, i * k + j)
    counts = np.bincount(cell, minlength=2 * k * k)
    valid = np.array([c for c in range(2 * k * k) if (c < k * k and (c // k) + (c % k) <= k - 1) or (c >= k * k and ((c - k * k) // k) + ((c - k * k) % k) <= k - 2)])
    assert counts.sum() == counts[valid].sum() and len(valid) == k * k
    return counts[valid]


def test_triangle_uniform_inside_and_the_sqrt_free_variant_fails():
    uv = uniform(18)
    p = np.asarray(W.triangle(uv, A0, A1, A2), np.float64)
    e = np.stack([A1 - A0, A2 - A0], 1)
    stc, *_ = np.linalg.lstsq(e, (p - A0).T, rcond=None)
    s, t = stc
    assert s.min() >= -1e-6 and t.min() >= -1e-6 and (s + t).max() <= 1 + 1e-6
    assert st.chisquare(subtriangle_counts(s, t, 6)).pvalue > ALPHA
    u, v = np.asarray(uv, np.float64).T
    assert st.chisquare(subtriangle_counts(u, (1 - u) * v, 6)).pvalue < 1e-10  # s = u: crowds the apex a2


def test_sphere_and_sector():
    uv = uniform(19)
    d = np.asarray(W.sphere(uv), np.float64)
    phi = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi) / (2 * np.pi)
    assert chi2_p(np.stack([(d[:, 2] + 1) / 2, phi], 1)) > ALPHA
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1, atol=1e-6)
    bad = np.pi * np.asarray(uv[:, 0], np.float64)  # a uniform polar angle crowds the poles
    assert ks_p((np.cos(bad) + 1) / 2, st.uniform.cdf) < 1e-10
    assert chi2_p(np.stack([(np.cos(bad) + 1) / 2, phi], 1)) < ALPHA  # the joint test's own control
    t1, t2, p1, p2 = SECTOR
    d = np.asarray(W.sphere_sector(uv, *SECTOR), np.float64)
    z_law = st.uniform(np.cos(t2), np.cos(t1) - np.cos(t2)).cdf
    assert ks_p(d[:, 2], z_law) > ALPHA
    assert ks_p(np.arctan2(d[:, 1], d[:, 0]), st.uniform(p1, p2 - p1).cdf) > ALPHA
    # negative controls, same tests and size on wrong sector warps of the same numbers: θ uniform in
    # [θ1, θ2] (the uniform-in-θ mistake), and φ = φ1 + v φ2 (the span written as φ2)
    u, v = np.asarray(uv, np.float64).T
    assert ks_p(np.cos(t1 + u * (t2 - t1)), z_law) < ALPHA
    assert ks_p(p1 + v * p2, st.uniform(p1, p2 - p1).cdf) < ALPHA


def test_ball_joint_law_and_the_cube_root_matters():
    uvw = uniform(20, 3)
    p = np.asarray(W.ball(uvw, 1.5), np.float64)
    r = np.linalg.norm(p, axis=1)
    z, phi = p[:, 2] / r, np.mod(np.arctan2(p[:, 1], p[:, 0]), 2 * np.pi) / (2 * np.pi)
    assert chi2_p(np.stack([(r / 1.5) ** 3, (z + 1) / 2, phi], 1), bins=4) > ALPHA
    wrong = 1.5 * np.asarray(uvw[:, 2], np.float64)  # r = R w
    assert ks_p((wrong / 1.5) ** 3, st.uniform.cdf) < 1e-10
    # the joint test's own control (same test, bins and size): the module's directions with r = R w^{1/2},
    # the square root of the disk used in 3-D
    r_bad = np.sqrt(np.asarray(uvw[:, 2], np.float64))
    assert chi2_p(np.stack([r_bad**3, (z + 1) / 2, phi], 1), bins=4) < ALPHA


def test_conditional_method_correct_passes_book_rule_fails():
    # f = 3/2 (x² + y²): F_X(x) = (x³ + x)/2, G(y | x) = (x² y + y³/3)/(x² + 1/3), in closed form
    f = lambda x, y: x * x + y * y
    uv = uniform(21, n=8000)
    for rule, ok in (("correct", True), ("book", False)):
        xy = np.asarray(W.conditional_2d(f, uv, rule=rule, order=4), np.float64)
        x, y = xy.T
        coords = np.stack([(x**3 + x) / 2, (x * x * y + y**3 / 3) / (x * x + 1 / 3)], 1)
        p = chi2_p(coords, bins=6)
        assert (p > ALPHA) if ok else (p < 1e-10), rule


def test_emcee_samples_the_same_tent_density():
    def log_prob(p):
        inside = np.all(np.abs(p) < 1, axis=-1)
        with np.errstate(divide="ignore"):
            return np.where(inside, np.sum(np.log(np.clip(1 - np.abs(p), 0, None)), axis=-1), -np.inf)

    rng = np.random.default_rng(3)
    sampler = emcee.EnsembleSampler(16, 2, log_prob, vectorize=True)
    sampler.random_state = np.random.RandomState(3).get_state()
    sampler.run_mcmc(rng.uniform(-0.5, 0.5, (16, 2)), 1500, progress=False)
    tau = float(np.max(sampler.get_autocorr_time(discard=300, quiet=True)))
    chain = sampler.get_chain(discard=300, thin=max(1, int(math.ceil(tau))), flat=True)
    assert 1 < tau < 50
    xy = np.asarray(W.tent(uniform(22, n=len(chain))), np.float64)
    assert st.ks_2samp(chain[:, 0], xy[:, 0]).pvalue > ALPHA
    sq = np.asarray(uniform(22, n=len(chain)), np.float64) * 2 - 1
    assert st.ks_2samp(chain[:, 0], sq[:, 0]).pvalue < ALPHA  # same size: the test can tell


# ---------------------------------------------------------------------------------------------
# gradients: reparameterisation


def test_reparameterisation_gradient_in_the_phong_exponent(x64):
    uv = uniform(23, n=50_000)
    k, n = 3.0, 4.0

    est = jax.jit(lambda nn: jnp.mean(W.phong(uv, nn)[:, 2] ** k))
    g = float(jax.jit(jax.grad(est))(n))
    h = 1e-4
    fd = (float(est(n + h)) - float(est(n - h))) / (2 * h)  # common random numbers: the same uv
    assert abs(g - fd) < 1e-7
    per = np.asarray(jax.jit(jax.vmap(jax.grad(lambda nn, p: W.phong(p[None], nn)[0, 2] ** k), (None, 0)))(n, uv))
    closed = k / (n + k + 1) ** 2  # d/dn (n + 1)/(n + k + 1)
    assert abs(per.mean() - closed) < Z_CRIT * per.std() / math.sqrt(len(per))
    assert abs(per.mean() - g) < 1e-12
    # and the estimate itself
    zk = np.asarray(W.phong(uv, n))[:, 2] ** k
    assert abs(float(est(n)) - (n + 1) / (n + k + 1)) < Z_CRIT * zk.std() / math.sqrt(len(zk))


def test_reparameterisation_gradient_in_the_disk_radius(x64):
    uv = uniform(24, n=50_000)
    radius = 1.7
    est = jax.jit(lambda r: jnp.mean(jnp.sum(W.disk(uv, r) ** 2, -1)))  # E|p|² = R²/2
    g = float(jax.jit(jax.grad(est))(radius))
    fd = (float(est(radius + 1e-5)) - float(est(radius - 1e-5))) / 2e-5
    assert abs(g - fd) < 1e-8
    v = np.asarray(uv[:, 1])
    se = 2 * radius * v.std() / math.sqrt(len(v))
    assert abs(g - radius) < Z_CRIT * se


def test_check_grads_at_structured_points(x64):
    pt = jnp.array([[0.5, 0.5], [0.3, 0.8]])
    check_grads(jax.jit(lambda p, n: W.phong(p, n)), (pt, 2.0), order=1, modes=["fwd", "rev"], eps=1e-6)
    check_grads(jax.jit(lambda p: W.concentric_disk(p, 1.0)), (jnp.array([[0.2, 0.5], [0.9, 0.7]]),), order=1, eps=1e-6)
    check_grads(jax.jit(lambda p: W.conditional_2d(lambda x, y: x * x + y * y, p, order=4)), (pt,), order=1, modes=["fwd"], eps=1e-6)


def test_gradient_in_n_is_finite_at_the_pole_and_the_horizon():
    uv = jnp.array([[0.0, 0.3], [1.0, 0.7], [0.5, 0.0]])
    g = jax.jit(jax.jacfwd(lambda n: W.phong(uv, n)))(3.0)
    assert np.all(np.isfinite(np.asarray(g)))
    np.testing.assert_allclose(np.asarray(g[0]), 0, atol=1e-7)  # the pole stays at the pole


# ---------------------------------------------------------------------------------------------
# frames


def test_frame_orthonormal_right_handed_and_never_degenerate():
    rng = np.random.default_rng(4)
    psi = np.concatenate([np.eye(3), -np.eye(3), [[1, 1, 1], [-1, 1, -1], [1e-8, 0, 1], [0, 3, 4]], rng.normal(size=(500, 3))])
    r = np.asarray(W.frame_from_w(psi), np.float64)
    np.testing.assert_allclose(np.swapaxes(r, 1, 2) @ r, np.broadcast_to(np.eye(3), r.shape), atol=1e-6)
    np.testing.assert_allclose(np.linalg.det(r), 1, atol=1e-5)
    np.testing.assert_allclose(r[:, :, 2], psi / np.linalg.norm(psi, axis=1, keepdims=True), atol=1e-6)
    u, v, w = r[:, :, 0], r[:, :, 1], r[:, :, 2]
    np.testing.assert_allclose(np.cross(v, w), u, atol=1e-6)  # u = v × w, v = w × u, w = u × v
    np.testing.assert_allclose(np.cross(u, v), w, atol=1e-6)
    wn = psi / np.linalg.norm(psi, axis=1, keepdims=True)
    t = wn.copy()
    t[np.arange(len(t)), np.argmin(np.abs(wn), 1)] = 1.0
    # t is never parallel to w: |t × w|² = (2 − a²) − (a + 1 − a²)² with a the smallest component, whose
    # minimum over |a| ≤ 1/√3 is at w = (1, 1, 1)/√3: |t × w| ≈ 0.345
    worst = math.sqrt(5 / 3 - (1 / math.sqrt(3) + 2 / 3) ** 2)
    tw = np.linalg.norm(np.cross(t, wn), axis=1)
    assert tw.min() >= worst - 1e-9 and abs(tw[6] - worst) < 1e-9


def test_to_world_turns_the_lobe_about_psi():
    psi = jnp.array([1.0, -2.0, 0.5])
    d = np.asarray(W.to_world(W.phong(uniform(25), 20.0), psi), np.float64)
    mean = d.mean(0)
    np.testing.assert_allclose(mean / np.linalg.norm(mean), np.asarray(psi) / np.linalg.norm(psi), atol=5e-3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1, atol=1e-5)


# ---------------------------------------------------------------------------------------------
# edges, dtypes, jit/vmap, bad input


ALL_2D = [
    W.disk, W.disk_naive, W.concentric_disk, W.cosine_hemisphere, W.uniform_hemisphere, W.book_hemisphere, W.tent,
    W.triangle_st, W.sphere, lambda p: W.phong(p, 5.0), lambda p: W.annulus_sector(p, *ANNULUS),
    lambda p: W.sphere_sector(p, *SECTOR), lambda p: W.triangle(p, A0, A1, A2),
]
GRID9 = np.array([(a, b) for a in (0.0, 0.5, 1.0) for b in (0.0, 0.5, 1.0)])


_edges = jax.jit(lambda uv: [fn(uv) for fn in ALL_2D] + [W.ball(jnp.concatenate([uv, uv[:, :1]], 1))])
_edges_vmap = jax.jit(jax.vmap(lambda p: [fn(p[None])[0] for fn in ALL_2D]))


@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_edges_finite_dtype_kept_jit_and_vmap_agree(dtype):
    with jax.enable_x64(dtype == "float64"):
        uv = jnp.asarray(GRID9, dtype)
        outs = [np.asarray(o) for o in _edges(uv)]
        assert all(o.dtype == np.dtype(dtype) and np.all(np.isfinite(o)) for o in outs)
        if dtype == "float32":  # vmap of one point at a time gives the same as the batch
            for a, b in zip(outs, _edges_vmap(uv)):
                np.testing.assert_allclose(np.asarray(b), a, atol=1e-6)
        np.testing.assert_allclose(np.asarray(W.tent(uv)), outs[6], atol=1e-6)  # eager = jit
        assert np.asarray(W.concentric_disk(jnp.asarray([[0.5, 0.5]], dtype))).tolist() == [[0.0, 0.0]]


def test_degenerate_triangle_gives_points_on_the_segment():
    p = np.asarray(W.triangle(uniform(26, n=100), np.zeros(2), np.array([1.0, 1.0]), np.array([2.0, 2.0])))
    assert np.all(np.isfinite(p))
    np.testing.assert_allclose(p[:, 0], p[:, 1], atol=1e-6)


def test_jittered_uv_has_one_point_per_cell():
    uv = np.asarray(W.jittered_uv(jax.random.key(5), 8))
    assert uv.shape == (64, 2) and uv.min() >= 0 and uv.max() <= 1
    cells = np.floor(uv * 8).astype(int)
    assert len({(a, b) for a, b in cells}) == 64
    with pytest.raises(ValueError):
        W.jittered_uv(jax.random.key(5), 0)


def test_bad_inputs_raise():
    good = jnp.array([[0.2, 0.3]])
    for bad in (jnp.array([[1.5, 0.2]]), jnp.array([[-0.1, 0.2]]), jnp.array([[np.nan, 0.2]])):
        with pytest.raises(ValueError, match="unit square"):
            W.disk(bad)
    with pytest.raises(ValueError, match="shape"):
        W.disk(jnp.ones((4, 3)) / 2)
    with pytest.raises(ValueError, match="unit cube"):
        W.ball(jnp.array([[0.2, 0.3, 2.0]]))
    with pytest.raises(ValueError, match="r1 must be smaller"):
        W.annulus_sector(good, 2.0, 1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="theta1 must be smaller"):
        W.sphere_sector(good, 1.0, 0.5, 0.0, 1.0)
    with pytest.raises(ValueError, match="polar angles"):
        W.sphere_sector(good, 0.0, 4.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="greater than -1"):
        W.phong(good, -1.0)
    with pytest.raises(ValueError, match="positive"):
        W.disk(good, 0.0)
    with pytest.raises(ValueError, match="non-zero"):
        W.frame_from_w(jnp.zeros(3))
    with pytest.raises(ValueError, match="rule"):
        W.conditional_2d(lambda x, y: x, good, rule="shreider")
    with pytest.raises(ValueError, match="box"):
        W.conditional_2d(lambda x, y: x, good, box=(1, 0, 0, 1))
    with pytest.raises(ValueError, match="vertices"):
        W.triangle(good, np.zeros(2), np.ones(3), np.ones(2))
    # under jit the values cannot be checked: a point outside the square gives NaN or a point off the disk
    out = np.asarray(jax.jit(W.disk)(jnp.array([[0.2, -0.5], [0.2, 4.0]])))
    assert np.isnan(out[0]).all() and np.linalg.norm(out[1]) > 1


def test_non_finite_parameters_and_out_of_range_spans_raise():
    # review: NaN/inf parameters used to give silent NaN/inf points; spans over a full turn a wrong density
    good = jnp.array([[0.2, 0.3]])
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="radius"):
            W.disk(good, bad)
        with pytest.raises(ValueError, match="n must"):
            W.phong(good, bad)
        with pytest.raises(ValueError, match="finite"):
            W.triangle(good, np.zeros(2), np.array([bad, 1.0]), np.ones(2))
        with pytest.raises(ValueError, match="finite"):
            W.frame_from_w(jnp.array([bad, 0.0, 1.0]))
        with pytest.raises(ValueError, match="box"):
            W.conditional_2d(lambda x, y: x + y, good, box=(0.0, bad, 0.0, 1.0))
    with pytest.raises(ValueError, match="2 pi"):
        W.sphere_sector(good, 0.0, 1.0, 0.0, 10.0)
    with pytest.raises(ValueError, match="2 pi"):
        W.annulus_sector(good, 0.5, 1.0, 0.0, 10.0)
    with pytest.raises(ValueError, match="order"):
        W.conditional_2d(lambda x, y: x + y, good, order=0)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        W.grid_chi2_test(np.full((100, 2), 1.5))
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        W.grid_chi2_test(np.full((100, 2), np.nan))
    with pytest.raises(ValueError, match="empty"):
        W.ks_test(np.array([]), lambda x: x)


def test_density_helpers_reject_bad_parameters():
    # review: phong_pdf with n <= -1 gave a negative density, disk_pdf took a negative radius, triangle_pdf with
    # mismatched shapes raised TypeError
    d, xy = jnp.array([[0.0, 0.6, 0.8]]), jnp.array([[0.1, 0.2]])
    for n in (-1.0, -2.0, np.nan):
        with pytest.raises(ValueError, match="greater than -1"):
            W.phong_pdf(d, n)
    for r in (-1.0, 0.0, np.inf):
        with pytest.raises(ValueError, match="radius"):
            W.disk_pdf(xy, r)
        with pytest.raises(ValueError, match="radius"):
            W.ball_pdf(d, r)
    with pytest.raises(ValueError, match="shape"):
        W.triangle_pdf(xy, A0, A1, A2)  # 2-D points, 3-D triangle
    with pytest.raises(ValueError, match="vertices"):
        W.triangle_pdf(d, A0, A1[:2], A2)
    with pytest.raises(ValueError, match="finite"):
        W.triangle_pdf(d, A0, A1, np.array([np.nan, 0.0, 0.0]))
    # shapes are static, so jit raises too; values are not checked under jit (documented): n = -2 gives a
    # negative number, the price of tracing
    with pytest.raises(ValueError, match="shape"):
        jax.jit(lambda p: W.triangle_pdf(p, A0, A1, A2))(xy)
    assert float(jax.jit(W.phong_pdf)(d, -2.0)[0]) < 0
    np.testing.assert_allclose(float(W.phong_pdf(d, 2.0)[0]), 3 / (2 * np.pi) * 0.64, rtol=1e-6)
    np.testing.assert_allclose(float(W.disk_pdf(xy, 2.0)[0]), 1 / (4 * np.pi), rtol=1e-6)


def test_frame_of_a_huge_or_tiny_float32_vector():
    # review: |psi| overflowed in float32 for psi ~ 1e30 (NaN frame); scaling by the largest component fixes it
    for psi in ([1e30, 1e30, 0.0], [3e-37, -2e-37, 1e-37], [0.0, 0.0, 3e38]):
        r = np.asarray(W.frame_from_w(jnp.asarray(psi, jnp.float32)), np.float64)
        assert np.all(np.isfinite(r)), psi
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-6)
        np.testing.assert_allclose(r[:, 2], np.asarray(psi) / np.linalg.norm(psi), atol=1e-6)


def test_distortion_closed_form_matches_numpy_svd_and_the_polar_formula(x64):
    # the module's 2 x 2 closed form for sigma_max/sigma_min against numpy's SVD, and the polar map's max(4 pi v, 1/(4 pi v))
    pts = jnp.asarray(np.random.default_rng(7).uniform(0.05, 0.95, (8, 2)))
    jac, dist, polar = jax.jit(lambda p: (jax.vmap(jax.jacfwd(lambda q: W.concentric_disk(q[None])[0]))(p),
                                          W.distortion(W.concentric_disk, p), W.distortion(W.disk, p)))(pts)
    sv = np.linalg.svd(np.asarray(jac), compute_uv=False)
    np.testing.assert_allclose(np.asarray(dist), sv[:, 0] / sv[:, 1], rtol=1e-10)
    v = np.asarray(pts[:, 1])
    np.testing.assert_allclose(np.asarray(polar), np.maximum(4 * np.pi * v, 1 / (4 * np.pi * v)), rtol=1e-10)
