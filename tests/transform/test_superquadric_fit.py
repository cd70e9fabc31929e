"""Tests for gems.transform.superquadric_fit: the exact radial likelihood, MAP/Laplace, emcee, grid reference.

Statistical checks use fixed keys and seeds and a stated significance level; each has a negative control
that the same check, at the same size, rejects.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy import stats

from gems.transform import superquadric as sq
from gems.transform import superquadric_fit as sf

TRUTH = np.array([1.0, 0.8, 0.6, 0.7, 1.2])  # (a1, a2, a3, e, n), the notes' near-Gaussian example
N_RAYS, SIGMA = 200, 0.01


def _naive_radius(theta, d):
    """ρ = F_E(p̂)^{−n/2} written out directly from Barr's inside–outside function (float64 NumPy)."""
    a, e, n = theta[:3], theta[3], theta[4]
    x, y, z = (np.abs(d / np.linalg.norm(d, axis=-1, keepdims=True)) / a).T
    F = (x ** (2 / e) + y ** (2 / e)) ** (e / n) + z ** (2 / n)
    return F ** (-n / 2)


def _batch_means(res, stat, n_batches):
    """``stat`` of the pooled post-burn-in samples and its Monte Carlo standard error by batch means.

    The kept chain ``(T, W, k)`` is cut into ``n_batches`` consecutive time blocks (each ≫ τ steps), ``stat``
    is evaluated on each block with all walkers pooled, and SE = sd(block values) / √B. Unlike ``S / τ``,
    this also accounts for the correlation *between* walkers that ensemble moves create. The standardised
    error then follows Student's t with B − 1 degrees of freedom.
    """
    kept = res.chain[res.n_burn :]
    T = (kept.shape[0] // n_batches) * n_batches
    blocks = kept[:T].reshape(n_batches, T // n_batches, -1, kept.shape[-1])
    vals = np.array([stat(b.reshape(-1, kept.shape[-1])) for b in blocks])
    return stat(kept.reshape(-1, kept.shape[-1])), vals.std(axis=0, ddof=1) / np.sqrt(n_batches)


def _t_crit(n_comparisons, n_batches, alpha=1e-3):
    """Two-sided Student-t threshold with a Bonferroni split of α over the comparisons of one test."""
    return stats.t.ppf(1 - alpha / (2 * n_comparisons), n_batches - 1)


# ----------------------------------------------------------------------------------------------------------
# The model


def test_radial_model_lands_on_the_surface(x64):
    rng = np.random.default_rng(0)
    d = rng.normal(size=(500, 3))
    for _ in range(6):
        theta = np.concatenate([rng.uniform(0.4, 2.0, 3), rng.uniform(0.2, 2.4, 2)])
        rho = np.asarray(sf.radial_model(theta, d))
        np.testing.assert_allclose(rho, _naive_radius(theta, d), rtol=1e-12)
        pts = rho[:, None] * d / np.linalg.norm(d, axis=-1, keepdims=True)
        f = np.asarray(sq.ellipsoid_inside_outside(pts, theta[:3], theta[3], theta[4]))
        np.testing.assert_allclose(f, 0.0, atol=1e-12)  # F_E(ρ p̂) = 1
        # Homogeneity of F_E: inside at 0.99 ρ, outside at 1.01 ρ along every ray.
        assert np.all(np.asarray(sq.ellipsoid_inside_outside(0.99 * pts, theta[:3], theta[3], theta[4])) < 0)
        assert np.all(np.asarray(sq.ellipsoid_inside_outside(1.01 * pts, theta[:3], theta[3], theta[4])) > 0)
    # Closed forms: a sphere of radius 2 gives 2; along the axes the range is the radius a_i.
    np.testing.assert_allclose(sf.radial_model([2.0, 2.0, 2.0, 1.0, 1.0], d), 2.0, rtol=1e-12)
    np.testing.assert_allclose(sf.radial_model(TRUTH, np.eye(3)), TRUTH[:3], rtol=1e-12)
    # Batched θ (..., 5) → (..., N), and float32 works.
    th = np.stack([TRUTH, TRUTH * [1.1, 1, 1, 1, 1]])
    assert sf.radial_model(th, d).shape == (2, 500)
    r32 = sf.radial_model(jnp.asarray(TRUTH, jnp.float32), jnp.asarray(d, jnp.float32))
    assert r32.dtype == jnp.float32
    np.testing.assert_allclose(r32, _naive_radius(TRUTH, d), rtol=2e-6)


def test_simulated_scan_is_reproducible_and_has_the_stated_noise(x64):
    d, r = sf.simulate_scan(jax.random.key(3), 4000, TRUTH, 0.05)
    d2, r2 = sf.simulate_scan(jax.random.key(3), 4000, TRUTH, 0.05)
    np.testing.assert_array_equal(r, r2)
    np.testing.assert_allclose(jnp.linalg.norm(d, axis=-1), 1.0, rtol=1e-14)
    resid = np.asarray(r - sf.radial_model(TRUTH, d)) / 0.05
    # Standard normal residuals (KS at α = 1e-3) and uniform directions (mean ≈ 0: |mean| < 4/√N per axis).
    assert stats.kstest(resid, "norm").pvalue > 1e-3
    assert np.all(np.abs(np.asarray(d).mean(0)) < 4 / np.sqrt(3 * 4000))
    # Negative control: the same KS test rejects residuals standardised with a 20 % wrong σ.
    assert stats.kstest(resid / 1.2, "norm").pvalue < 1e-3


def test_log_posterior_values_prior_box_and_gradients(x64):
    d, r = sf.simulate_scan(jax.random.key(1), 50, TRUTH, 0.02)
    lp = sf.log_posterior(TRUTH, d, r, 0.02)
    z = (np.asarray(r) - _naive_radius(TRUTH, np.asarray(d))) / 0.02
    expect = -0.5 * np.sum(z**2) - 50 * np.log(0.02 * np.sqrt(2 * np.pi)) - np.sum(np.log([10, 10, 10, 2.5, 2.5]))
    np.testing.assert_allclose(lp, expect, rtol=1e-12)
    outside = np.array([TRUTH * [1, 1, 1, 0, 1], TRUTH * [1, 1, 1, 1, 3], TRUTH * [-1, 1, 1, 1, 1]])
    assert np.all(np.asarray(sf.log_posterior(outside, d, r, 0.02)) == -np.inf)
    lp_fn = jax.jit(lambda t: sf.log_posterior(t, d, r, 0.02))
    grad_fn = jax.jit(jax.grad(lp_fn))
    assert np.all(np.isfinite(np.asarray(grad_fn(jnp.asarray(TRUTH)))))
    for th in outside:  # no NaN leaks out of the clipped branch
        assert np.all(np.isfinite(np.asarray(grad_fn(jnp.asarray(th)))))
    check_grads(lp_fn, (jnp.asarray(TRUTH),), order=1, modes=("rev",))
    # The emcee wrapper is the same function, vmapped.
    f = sf.make_log_posterior(d, r, 0.02)
    np.testing.assert_allclose(f(np.vstack([TRUTH, outside])), np.concatenate([[lp], [-np.inf] * 3]))


# ----------------------------------------------------------------------------------------------------------
# The 5-D near-Gaussian regime: MAP, Laplace and emcee (shared run)


@pytest.fixture(scope="module")
def gaussian_regime():
    with jax.enable_x64(True):
        d, r = sf.simulate_scan(jax.random.key(0), N_RAYS, jnp.asarray(TRUTH), SIGMA)
        theta_map = sf.fit_map(d, r, SIGMA, TRUTH * 1.05)
        _, cov = sf.laplace(theta_map, d, r, SIGMA)
        res = sf.sample_posterior(d, r, SIGMA, theta_map, seed=1, n_walkers=32, n_steps=1500, n_burn=300,
                                  init_cov=cov)
        return dict(d=d, r=r, theta_map=np.asarray(theta_map), cov=np.asarray(cov), res=res)


def test_map_is_a_stationary_point_and_laplace_is_a_covariance(gaussian_regime, x64):
    g = gaussian_regime
    grad = jax.grad(lambda t: sf.log_posterior(t, g["d"], g["r"], SIGMA))(jnp.asarray(g["theta_map"]))
    # Gradient small compared with the posterior scale: |∇ log p · sd| ≪ 1.
    assert np.max(np.abs(np.asarray(grad) * np.sqrt(np.diag(g["cov"])))) < 1e-3
    assert np.all(np.linalg.eigvalsh(g["cov"]) > 0)
    sd = np.sqrt(np.diag(g["cov"]))
    # The notes' Fisher-information numbers for this design: sd(e) ≈ 0.012, sd(n) ≈ 0.010.
    assert 0.007 < sd[3] < 0.017 and 0.006 < sd[4] < 0.015


def test_emcee_agrees_with_laplace_in_the_near_gaussian_regime(gaussian_regime, x64):
    """Posterior means and sds from emcee match the Laplace Gaussian within Monte Carlo error.

    MC standard errors by batch means (24 blocks of 50 steps, τ ≈ 20); 10 comparisons at a Bonferroni-split
    α = 1e-3. The Laplace approximation's own error here is O(sd) relative to sd (N = 200 precise rays,
    sd(e) ≈ 0.01), below the MC resolution, so no extra slack is added.
    """
    g = gaussian_regime
    res, mu, sd = g["res"], g["theta_map"], np.sqrt(np.diag(g["cov"]))
    B = 24
    m, se_m = _batch_means(res, lambda x: x.mean(0), B)
    s, se_s = _batch_means(res, lambda x: x.std(0), B)
    t = _t_crit(10, B)

    def agree(mu_ref, sd_ref):
        return np.concatenate([np.abs(m - mu_ref) < t * se_m, np.abs(s - sd_ref) < t * se_s])

    assert np.all(agree(mu, sd)), ((m - mu) / se_m, (s - sd) / se_s)
    # Correlations too (the e–n correlation is the interesting one).
    corr_l = g["cov"] / np.outer(sd, sd)
    c, se_c = _batch_means(res, lambda x: np.corrcoef(x.T)[np.triu_indices(5, 1)], B)
    assert np.all(np.abs(c - corr_l[np.triu_indices(5, 1)]) < _t_crit(10, B) * se_c)
    # Negative control: the same check rejects a Laplace approximation built with σ 25 % too large.
    _, cov_wrong = sf.laplace(jnp.asarray(mu), g["d"], g["r"], 1.25 * SIGMA)
    assert not np.all(agree(mu, np.sqrt(np.diag(np.asarray(cov_wrong)))))


def test_autocorrelation_time_and_acceptance(gaussian_regime, x64):
    res = gaussian_regime["res"]
    kept = res.chain.shape[0] - res.n_burn
    assert kept > 50 * np.max(res.tau), (kept, res.tau)  # emcee's own reliability criterion
    assert 0.2 < res.acceptance.mean() < 0.7
    assert np.all(res.n_eff > 1000)
    # Reproducible: the same seed gives the same chain, bit for bit (checked on a short rerun).
    g = gaussian_regime
    a = sf.sample_posterior(g["d"], g["r"], SIGMA, g["theta_map"], seed=1, n_steps=30, n_burn=10, init_cov=g["cov"])
    b = sf.sample_posterior(g["d"], g["r"], SIGMA, g["theta_map"], seed=1, n_steps=30, n_burn=10, init_cov=g["cov"])
    c = sf.sample_posterior(g["d"], g["r"], SIGMA, g["theta_map"], seed=2, n_steps=30, n_burn=10, init_cov=g["cov"])
    np.testing.assert_array_equal(a.chain, b.chain)
    assert not np.array_equal(a.chain, c.chain)
    np.testing.assert_array_equal(a.chain, res.chain[:30])  # and it is the start of the long run


def test_truth_inside_95_percent_intervals_and_posterior_mass_inertia(gaussian_regime, x64):
    res = gaussian_regime["res"]
    lo, hi = np.quantile(res.samples, [0.025, 0.975], axis=0)
    assert np.all((lo < TRUTH) & (TRUTH < hi)), (lo, hi)
    mass, moments = sf.posterior_mass_inertia(res.samples)
    m_true = float(sq.ellipsoid_volume(TRUTH[:3], TRUTH[3], TRUTH[4]))
    I_true = np.diag(np.asarray(sq.ellipsoid_inertia(TRUTH[:3], TRUTH[3], TRUTH[4])))
    m_lo, m_hi = np.quantile(mass, [0.025, 0.975])
    assert m_lo < m_true < m_hi
    I_lo, I_hi = np.quantile(moments, [0.025, 0.975], axis=0)
    assert np.all((I_lo < I_true) & (I_true < I_hi))
    # Delta-method sizes from the notes: rel. sd(V) ≈ 0.30 %, rel. sd(I33) ≈ 0.62 %.
    rel_m = float(np.std(mass) / np.mean(mass))
    rel_I33 = float(np.std(moments[:, 2]) / np.mean(moments[:, 2]))
    assert 0.0015 < rel_m < 0.006 and 0.003 < rel_I33 < 0.012
    # Each sample is pushed through the closed form (spot check one).
    k = 1234
    np.testing.assert_allclose(mass[k], sq.ellipsoid_volume(res.samples[k, :3], res.samples[k, 3], res.samples[k, 4]))


# ----------------------------------------------------------------------------------------------------------
# Known radii: the exact 2-D grid reference


def test_emcee_marginal_quantiles_match_the_grid_posterior(x64):
    """With a known, the (e, n) posterior is 2-D: a 400² grid is exact; emcee's 5/50/95 % quantiles of each
    marginal must agree with it within Monte Carlo error (batch means, 34 blocks of 50 steps, τ ≈ 8; 6
    comparisons at α = 1e-3). A harder, non-Gaussian case: 40 rays, σ = 0.03, a box-like truth (e = 0.25)."""
    a = TRUTH[:3]
    truth_en = np.array([0.25, 1.0])
    bounds = (np.zeros(2), np.array([2.5, 2.5]))
    d, r = sf.simulate_scan(jax.random.key(7), 40, jnp.asarray(np.concatenate([a, truth_en])), 0.03)
    theta_map = sf.fit_map(d, r, 0.03, [0.5, 1.0], bounds, a=a)
    res = sf.sample_posterior(d, r, 0.03, theta_map, seed=3, n_walkers=16, n_steps=2000, n_burn=300,
                              bounds=bounds, a=a, init_cov=np.diag([0.05, 0.05]) ** 2)
    assert res.chain.shape[0] - res.n_burn > 50 * res.tau.max()
    e_grid = np.linspace(0.0025, 1.0, 400)  # midpoints of 400 cells covering (0, 1]
    n_grid = np.linspace(0.5, 1.6, 400)
    assert res.samples[:, 1].min() > 0.5 and res.samples[:, 1].max() < 1.6  # the grid covers the posterior
    probs = [0.05, 0.5, 0.95]
    B = 34
    q_mc, se = _batch_means(res, lambda x: np.quantile(x, probs, axis=0), B)  # (3, 2) each
    t = _t_crit(6, B)

    def check(sigma_grid):
        dens = sf.grid_posterior_en(a, d, r, sigma_grid, e_grid, n_grid, bounds)
        me, mn = sf.grid_marginals(dens, e_grid, n_grid)
        q_grid = np.stack([sf.marginal_quantiles(e_grid, me, probs), sf.marginal_quantiles(n_grid, mn, probs)], 1)
        return np.abs(q_mc - q_grid) < t * se, dens

    ok, dens = check(0.03)
    assert np.all(ok)
    # The posterior really is non-Gaussian here (so the check is not a Laplace check in disguise): the
    # exact e-marginal is skewed to the right, away from the e = 0 boundary (skewness > 0.15), and emcee
    # reproduces the skewness.
    me = np.asarray(sf.grid_marginals(dens, e_grid, n_grid)[0]) * (e_grid[1] - e_grid[0])
    mean = np.sum(me * e_grid)
    sd = np.sqrt(np.sum(me * (e_grid - mean) ** 2))
    skew_grid = np.sum(me * (e_grid - mean) ** 3) / sd**3
    assert skew_grid > 0.15
    assert abs(stats.skew(res.samples[:, 0]) - skew_grid) < 0.1
    # Negative control: the grid posterior of a mis-specified model (σ 30 % too large) is rejected.
    ok_wrong, _ = check(1.3 * 0.03)
    assert not np.all(ok_wrong)


def test_laplace_intervals_are_calibrated_and_a_wrong_sigma_is_not(x64):
    """Coverage over 24 independent datasets (near-Gaussian regime): the 95 % Laplace intervals of all five
    parameters must cover the truth at a rate consistent with 95 % (binomial, α = 1e-3); with σ assumed half
    its true value the same test rejects (nominal 95 % intervals cover ~67 %)."""
    k_data = 24
    hits, hits_wrong = 0, 0
    for i in range(k_data):
        d, r = sf.simulate_scan(jax.random.key(100 + i), N_RAYS, jnp.asarray(TRUTH), SIGMA)
        th = sf.fit_map(d, r, SIGMA, TRUTH * 1.05)
        _, cov = sf.laplace(th, d, r, SIGMA)
        z = np.abs(np.asarray(th) - TRUTH) / np.sqrt(np.diag(np.asarray(cov)))
        hits += int(np.sum(z < 1.96))
        hits_wrong += int(np.sum(2 * z < 1.96))  # σ/2 halves every Laplace sd (the MAP does not depend on σ)
    n = 5 * k_data
    assert stats.binomtest(hits, n, 0.95).pvalue > 1e-3, hits
    assert stats.binomtest(hits_wrong, n, 0.95).pvalue < 1e-3, hits_wrong


# ----------------------------------------------------------------------------------------------------------
# Bad inputs


def test_bad_inputs(x64):
    d, r = sf.simulate_scan(jax.random.key(0), 10, jnp.asarray(TRUTH), 0.01)
    with pytest.raises(ValueError, match="theta"):
        sf.radial_model(TRUTH[:4], d)
    with pytest.raises(ValueError, match="directions"):
        sf.radial_model(TRUTH, d[:, :2])
    with pytest.raises(ValueError, match="nonzero"):
        sf.log_posterior(TRUTH, d.at[0].set(0.0), r, 0.01)
    with pytest.raises(ValueError, match="ranges"):
        sf.log_posterior(TRUTH, d, r[:5], 0.01)
    with pytest.raises(ValueError, match="sigma"):
        sf.log_posterior(TRUTH, d, r, -0.01)
    with pytest.raises(ValueError, match="bounds"):
        sf.log_posterior(TRUTH, d, r, 0.01, bounds=(np.zeros(5), np.zeros(5)))
    with pytest.raises(ValueError, match="n_rays"):
        sf.simulate_scan(jax.random.key(0), 0, TRUTH, 0.01)
    with pytest.raises(ValueError, match="walkers"):
        sf.run_emcee(sf.make_log_posterior(d, r, 0.01), np.tile(TRUTH, (4, 1)), 0, 10, 2)
    with pytest.raises(ValueError, match="finite"):
        sf.run_emcee(sf.make_log_posterior(d, r, 0.01), np.tile(TRUTH * [1, 1, 1, -1, 1], (12, 1)), 0, 10, 2)
    with pytest.raises(ValueError, match="n_burn"):
        sf.run_emcee(sf.make_log_posterior(d, r, 0.01), np.tile(TRUTH, (12, 1)), 0, 10, 10)
    with pytest.raises(ValueError, match="evenly"):
        sf.grid_posterior_en(TRUTH[:3], d, r, 0.01, np.array([0.1, 0.2, 0.4]), np.linspace(0.5, 1, 3))
    # Under jit values are not checked: a negative σ gives NaN, as documented for the log-likelihood.
    v = jax.jit(lambda s: sf.log_likelihood(TRUTH, d, r, s))(-0.01)
    assert np.isnan(float(v))
