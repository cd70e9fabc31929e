"""Tests for gems.stats, the Haar-uniformity battery shared by GG III.4 and III.6.

Each test of the battery is checked three ways: its null distribution is the right one (closed
forms by quadrature; p-values uniform under the null), it passes Haar samples, and it rejects the
known-wrong samplers it should see (negative controls) while its documented blind spots are real.
α = 1e-3 per test, fixed keys.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import integrate
from scipy import stats as st

from gems import stats
from gems.transform import quaternion as quat
from gems.transform import random_rotation as rr

ALPHA = 1e-3
N = 100_000


# ---------------------------------------------------------------------------------------------
# the densities the tests rely on


def test_haar_angle_density_and_cdf():
    total, _ = integrate.quad(stats.haar_angle_pdf, 0, np.pi)
    assert abs(total - 1) < 1e-12
    for t in (0.3, 1.0, 2.0, 3.0):
        part, _ = integrate.quad(stats.haar_angle_pdf, 0, t)
        assert abs(part - stats.haar_angle_cdf(t)) < 1e-12
    # E[cos θ] = -1/2, i.e. E[tr M] = 1 + 2 E[cos θ] = 0 (notes §6.1)
    m, _ = integrate.quad(lambda t: np.cos(t) * stats.haar_angle_pdf(t), 0, np.pi)
    assert abs(m + 0.5) < 1e-12
    assert stats.haar_angle_cdf(-1.0) == 0 and stats.haar_angle_cdf(4.0) == 1


def test_abs_component_density_cdf_and_mean():
    total, _ = integrate.quad(stats.abs_component_pdf, 0, 1)
    assert abs(total - 1) < 1e-10
    for x in (0.1, 0.5, 0.9):
        part, _ = integrate.quad(stats.abs_component_pdf, 0, x)
        assert abs(part - stats.abs_component_cdf(x)) < 1e-10
    mean, _ = integrate.quad(lambda x: x * stats.abs_component_pdf(x), 0, 1)
    assert abs(mean - 4 / (3 * np.pi)) < 1e-10  # GG III.6, p. 128


def test_shoemake_product_integral_for_the_component_cdf():
    # GG III.6, p. 131: ∫₀¹ (2/π) min(x/s, 1)² / √(1 − s²) ds = (2/π)(x√(1 − x²) + arcsin x)
    for x in (0.2, 0.6, 0.95):
        a, _ = integrate.quad(lambda s: 2 / np.pi * (x / s) ** 2 / np.sqrt(1 - s * s), x, 1)
        b, _ = integrate.quad(lambda s: 2 / np.pi / np.sqrt(1 - s * s), 0, x)
        assert abs(a + b - stats.abs_component_cdf(x)) < 1e-8


def test_characters_are_orthonormal_under_haar():
    def chi(lv, t):
        return 1 + 2 * sum(np.cos(m * t) for m in range(1, lv + 1))

    for a in range(0, 6):
        for b in range(a, 6):
            v, _ = integrate.quad(lambda t: chi(a, t) * chi(b, t) * stats.haar_angle_pdf(t), 0, np.pi, limit=200)
            assert abs(v - (a == b)) < 1e-9


def test_degree_two_representation_is_an_orthogonal_homomorphism():
    m = stats.as_matrices(rr.gaussian_quaternion(jax.random.key(0), (2,)))

    def d2(x):
        return np.einsum("ail,bjk,ij,lk->ab", stats._S2, stats._S2, x, x)

    a, b = d2(m[0]), d2(m[1])
    np.testing.assert_allclose(a @ a.T, np.eye(5), atol=1e-6)
    np.testing.assert_allclose(a @ b, d2(m[0] @ m[1]), atol=1e-6)
    # the basis is orthonormal, symmetric and traceless
    g = np.einsum("aij,bij->ab", stats._S2, stats._S2)
    np.testing.assert_allclose(g, np.eye(5), atol=1e-15)
    assert np.allclose(np.trace(stats._S2, axis1=1, axis2=2), 0)


def test_bingham_is_the_degree_one_moment_test(x64):
    q = rr.gaussian_quaternion(jax.random.key(1), (5000,))
    b = stats.bingham_test(q)
    m = stats.moment_test(q, degree=1)
    assert abs(b.statistic - m.statistic) < 1e-9 * b.statistic
    assert abs(b.pvalue - m.pvalue) < 1e-9


# ---------------------------------------------------------------------------------------------
# calibration: under the null the p-values of the χ² tests are uniform


def test_chi2_tests_are_calibrated_under_the_null():
    reps, n = 300, 2000
    q = np.asarray(rr.gaussian_quaternion(jax.random.key(2), (reps, n)))
    for fn in (stats.weyl_test, stats.bingham_test, stats.moment_test):
        p = np.array([fn(q[r]).pvalue for r in range(reps)])
        assert st.kstest(p, "uniform").pvalue > ALPHA, fn.__name__


def test_negative_control_calibration_check_rejects_a_miscalibrated_test():
    # the same check catches a χ² test given the wrong number of degrees of freedom
    reps, n = 300, 2000
    q = np.asarray(rr.gaussian_quaternion(jax.random.key(2), (reps, n)))
    p = np.array([st.chi2.sf(stats.bingham_test(q[r]).statistic, 6) for r in range(reps)])
    assert st.kstest(p, "uniform").pvalue < ALPHA


def test_vectorised_ks_tests_match_scipy():
    # the battery computes its KS tests column by column in NumPy; statistics and p-values must be scipy's
    rng = np.random.default_rng(0)
    for n in (7, 500, 12_000):
        x = rng.uniform(-1, 1, (n, 3)) ** np.array([1.0, 1.0, 3.0])  # two null columns, one far from it
        for (d, p), col in zip(stats._ks_columns(x, stats._uniform_pm1_cdf), x.T):
            r = st.kstest(col, stats._uniform_pm1_cdf)
            assert abs(d - r.statistic) < 1e-14 and abs(p - r.pvalue) <= 1e-10 * r.pvalue + 1e-300
        for m in (n, n // 2 + 1):  # equal sizes (exact law, ported) and unequal ones
            y = rng.uniform(-1, 1, (m, 3))
            for (d, p), a, b in zip(stats._ks2_columns(x, y), x.T, y.T):
                r = st.ks_2samp(a, b)
                assert abs(d - r.statistic) < 1e-14 and abs(p - r.pvalue) <= 1e-9 * r.pvalue + 1e-300, (n, m)


# ---------------------------------------------------------------------------------------------
# second level: over many independent keys, the p-values of every test of the battery are calibrated

SINGLE = ("angle", "weyl", "bingham", "moments")  # one statistic with its own null law: p ~ U(0, 1)
COMBINED = ("components", "axis", "entries", "invariance", "two-sample")  # Bonferroni: P(p <= t) <= t
REPS, N2 = 100, 500


def battery_pvalues(sampler, seed, reps=REPS, n=N2, tests=None):
    """p-values of the battery on `reps` samples of size n, each from its own key (split from `seed`)."""
    out = {}
    for r, key in enumerate(jax.random.split(jax.random.key(seed), reps)):
        res = stats.haar_battery(sampler(key, (n,)), tests=tests, seed=10_000 * seed + r)
        for t in res.results:
            out.setdefault(t.name, []).append((t.statistic, t.pvalue))
    return {k: np.array(v) for k, v in out.items()}


def calibration_pvalue(name, p):
    """Second-level p-value: KS of the p-values against U(0, 1), one-sided (too many small ones) for
    the Bonferroni-combined tests, whose p-values are conservative by construction."""
    return st.kstest(p, "uniform", alternative="two-sided" if name in SINGLE else "greater").pvalue


@pytest.mark.parametrize("name", ["subgroup", "gaussian", "arvo"])
def test_second_level_every_test_is_calibrated_for_every_correct_sampler(name):
    # III.6's table shows single p-values of 0.003-0.04 for correct samplers: that is what uniform
    # p-values do. The evidence is this: over 100 independent keys (the custom Threefry stream of
    # arvo_random and subgroup_random, and jax.random.normal's), each test's p-values are uniform.
    sampler = {"subgroup": rr.subgroup_random, "gaussian": rr.gaussian_quaternion, "arvo": rr.arvo_random}[name]
    pv = battery_pvalues(sampler, seed=50 + ["subgroup", "gaussian", "arvo"].index(name))
    assert set(pv) == set(stats._TESTS)
    for test, sp in pv.items():
        assert calibration_pvalue(test, sp[:, 1]) > ALPHA, (name, test, np.sort(sp[:, 1])[:5])


def test_negative_controls_of_the_second_level_check():
    # 1. each test's check rejects the p-values of a wrong sampler that the test sees
    cube = battery_pvalues(rr.wrong_normalized_cube, seed=60, reps=30)
    for test in stats._TESTS:
        if test != "bingham":  # blind to the cube (E[qq^T] = I/4 exactly)
            assert calibration_pvalue(test, cube[test][:, 1]) < ALPHA, test
    aa = battery_pvalues(rr.wrong_axis_angle, seed=61, reps=30, tests=["bingham"])
    assert calibration_pvalue("bingham", aa["bingham"][:, 1]) < ALPHA
    # 2. the one-sided check rejects a combination that forgot Bonferroni: the smallest of the nine
    #    entry p-values, kstwo.sf(max D), from correct samples, is anti-conservative
    good = battery_pvalues(rr.subgroup_random, seed=62, reps=60, tests=["entries", "axis"])
    for test in ("entries", "axis"):
        uncorrected = st.kstwo.sf(good[test][:, 0], N2)
        assert calibration_pvalue(test, uncorrected) < ALPHA, test
        assert calibration_pvalue(test, good[test][:, 1]) > ALPHA, test


# ---------------------------------------------------------------------------------------------
# negative controls: which test sees which mistake


def biased_axis(key, shape):
    """Haar angle (from the subgroup sampler) but an axis whose z is 2U^0.8 - 1, not uniform."""
    k1, k2 = jax.random.split(key)
    ang = quat.rotation_angle(rr.subgroup_random(k1, shape))
    u = jax.random.uniform(k2, shape + (2,))
    z = 2 * u[..., 0] ** 0.8 - 1
    rho = jnp.sqrt(1 - z * z)
    phi = 2 * jnp.pi * u[..., 1]
    return quat.from_axis_angle(jnp.stack([rho * jnp.cos(phi), rho * jnp.sin(phi), z], -1), ang)


biased_axis = jax.jit(biased_axis, static_argnums=1)

WRONG = {
    "axis-angle": rr.wrong_axis_angle,
    "cube": rr.wrong_normalized_cube,
    "euler": rr.wrong_euler_angles,
    "no-sqrt": rr.wrong_subgroup_no_sqrt,
    "biased-axis": biased_axis,
}
# True: must reject at N = 1e5. False: provably blind (the statistic's null expectation holds
# exactly for this sampler), so it must pass. Notes §6.5.
SEES = {
    "axis-angle": dict(angle=True, weyl=True, components=True, axis=False, entries=True, bingham=True, moments=True, invariance=True),
    "cube": dict(angle=True, weyl=True, components=True, axis=True, entries=True, bingham=False, moments=True, invariance=True),
    "euler": dict(angle=True, weyl=True, components=True, axis=True, entries=True, bingham=False, moments=True, invariance=True),
    "no-sqrt": dict(angle=True, weyl=True, components=True, axis=True, entries=True, bingham=False, moments=True, invariance=True),
    "biased-axis": dict(angle=False, weyl=False, components=True, axis=True, entries=True, bingham=True, moments=True, invariance=True),
}


@pytest.mark.parametrize("name", list(WRONG))
def test_battery_rejects_each_wrong_sampler_and_its_blind_spots_are_real(name):
    res = stats.haar_battery(WRONG[name](jax.random.key(3), (N,)), alpha=ALPHA, tests=list(SEES[name]))
    for test, sees in SEES[name].items():
        assert res[test].passed != sees, f"{name}: {res[test]}"
    assert not res.passed


def test_two_sample_test_against_special_ortho_group():
    good = stats.two_sample_test(rr.subgroup_random(jax.random.key(4), (N,)))
    assert good.passed, str(good)
    for name, fn in WRONG.items():
        assert not stats.two_sample_test(fn(jax.random.key(4), (N,))).passed, name


def test_invariance_test_is_blind_to_a_symmetry_of_the_bias():
    # Naive Euler angles are invariant under turns about z: R0 = Rz is blind, the default is not.
    q = rr.wrong_euler_angles(jax.random.key(5), (N,))
    rz = quat.from_axis_angle(jnp.array([0.0, 0.0, 1.0]), 1.0)
    assert stats.invariance_test(q, r0=np.asarray(rz)).passed
    assert not stats.invariance_test(q).passed


def test_subtle_bias_is_caught_by_the_battery():
    # X0 -> X0^1.05 in the subgroup map: a 5 % exponent error (notes §6.5: D ≈ 0.011).
    x = rr.uniform_cube(jax.random.key(6), (N,))
    q = rr.subgroup_quaternion(x.at[:, 0].set(x[:, 0] ** 1.05))
    res = stats.haar_battery(q, tests=["angle", "weyl", "bingham", "moments"])
    assert res.rejected == ["angle", "weyl", "bingham", "moments"], res.table()


# ---------------------------------------------------------------------------------------------
# the interface


def test_quaternions_and_matrices_give_the_same_results():
    q = rr.subgroup_random(jax.random.key(7), (20_000,))
    m = quat.to_matrix(q)
    flip = jnp.where(jnp.arange(20_000)[:, None] % 2 == 0, q, -q)  # q and -q are one rotation
    a = stats.haar_battery(q, tests=["angle", "axis", "bingham", "moments", "entries"])
    for other in (m, flip, q.reshape(100, 200, 4)):
        b = stats.haar_battery(other, tests=["angle", "axis", "bingham", "moments", "entries"])
        for r, s in zip(a.results, b.results):
            assert abs(r.statistic - s.statistic) <= 1e-4 * max(1.0, abs(r.statistic)), (r, s)
    assert b.n == 20_000


def test_battery_result_structure():
    res = stats.haar_battery(rr.arvo_random(jax.random.key(8), (N,)))
    assert [r.name for r in res.results] == list(stats._TESTS)
    assert res.passed and res.rejected == [] and set(res.pvalues) == set(stats._TESTS)
    for r in res.results:
        assert 0 <= r.pvalue <= 1 and r.passed == (r.pvalue >= r.alpha) and r.n == N
    text = res.table()
    assert text.splitlines()[0].startswith("test") and len(text.splitlines()) == 10
    assert "REJECT" not in text and "pass" in str(res["angle"])
    bad = stats.haar_battery(rr.wrong_axis_angle(jax.random.key(8), (N,)), tests=["angle", "axis"])
    assert bad.rejected == ["angle"] and "REJECT" in bad.table()
    with pytest.raises(KeyError):
        res["nope"]


def test_bad_inputs():
    q = rr.subgroup_random(jax.random.key(9), (100,))
    with pytest.raises(ValueError, match=r"\(\.\.\., 4\).*\(\.\.\., 3, 3\)"):
        stats.angle_test(jnp.zeros((10, 3)))
    with pytest.raises(ValueError, match="at least 2"):
        stats.angle_test(q[:1])
    with pytest.raises(ValueError, match="NaN"):
        stats.bingham_test(q.at[3, 0].set(jnp.nan))
    with pytest.raises(ValueError, match="unknown tests"):
        stats.haar_battery(q, tests=["angle", "vibes"])
    with pytest.raises(ValueError, match="alpha"):
        stats.haar_battery(q, alpha=1.5)
    with pytest.raises(ValueError, match="degree"):
        stats.moment_test(q, degree=3)
    with pytest.raises(ValueError, match="degree"):
        stats.weyl_test(q, degree=0)
    with pytest.raises(ValueError, match="r0"):
        stats.invariance_test(q, r0=np.eye(4))
    with pytest.raises(ValueError):
        stats.as_quaternions("abc")
