"""Tests for gems.transform.random_rotation (GG III.4 Arvo, GG III.6 Shoemake).

Statistical tests use fixed keys and α = 1e-3 per test; every statistical claim about a correct
sampler has a negative control (a wrong sampler or a wrong recipe that the same test rejects).
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy import stats as st
from scipy.spatial.transform import Rotation

from gems import stats
from gems.transform import quaternion as quat
from gems.transform import random_rotation as rr

ALPHA = 1e-3
Z_CRIT = st.norm.isf(ALPHA / 2)  # two-sided z critical value at α = 1e-3 (3.29)
ARVO_VOLUME = 16 * math.sqrt(2) * math.pi**2  # Frobenius-metric volume of SO(3)
S3_AREA = 2 * math.pi**2


to_matrix = jax.jit(quat.to_matrix)
_angle = jax.jit(lambda m: quat.rotation_angle(quat.from_matrix(m)))


def grid(n):
    """Cell centres of an n³ grid in the open unit cube."""
    g = (np.arange(n) + 0.5) / n
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)


def circ_diff(a, b):
    """Distance between numbers modulo 1."""
    d = np.mod(np.asarray(a) - np.asarray(b), 1.0)
    return np.minimum(d, 1.0 - d)


# ---------------------------------------------------------------------------------------------
# the deterministic maps


def test_golden_value_of_rand_rotation_c():
    # rand_rotation.c, rand_rotation({0.1, 0.2, 0.3}) printed to 6 decimals (notes §4.2). The C code
    # swaps sin and cos in V, i.e. it evaluates the book's map at x2 -> 1/4 - x2 = 0.05.
    golden = np.array(
        [[-0.473607, -0.126133, 0.871658], [0.696767, -0.659017, 0.283219], [0.538714, 0.741476, 0.400000]]
    )
    m = np.asarray(rr.arvo_matrix(jnp.array([0.1, 0.05, 0.3])))
    np.testing.assert_allclose(m, golden, atol=2e-6)
    assert abs(np.linalg.det(m) - 1.0) < 1e-6
    assert abs(m[2, 2] - (1 - 2 * 0.3)) < 1e-7


def test_golden_values_of_urot_c():
    # urot.c: Qt_Random({0.1,0.2,0.3}) = (x,y,z,w) = (0.902251, 0.293159, 0.300750, -0.097720), and
    # M3_RandomRot's row-vector matrix, whose transpose is our column-vector matrix (notes §6.2).
    q = np.asarray(rr.subgroup_quaternion(jnp.array([0.1, 0.2, 0.3])))
    np.testing.assert_allclose(q, [-0.097720, 0.902251, 0.293159, 0.300750], atol=1e-6)
    rows_c = np.array([[0.647214, 0.470228, 0.6], [0.587785, -0.809017, 0.0], [0.485410, 0.352671, -0.8]])
    np.testing.assert_allclose(np.asarray(to_matrix(q)), rows_c.T, atol=2e-6)


def test_arvo_matrix_is_the_product_of_eqs_1_to_4(x64):
    # An independent transcription: dense -H R with H = I - 2 v v^T, R as printed in Eq. (1).
    x = grid(6)
    for x1, x2, x3 in x[::7]:
        t, p = 2 * np.pi * x1, 2 * np.pi * x2
        R = np.array([[np.cos(t), np.sin(t), 0], [-np.sin(t), np.cos(t), 0], [0, 0, 1]])
        v = np.array([np.cos(p) * np.sqrt(x3), np.sin(p) * np.sqrt(x3), np.sqrt(1 - x3)])
        H = np.eye(3) - 2 * np.outer(v, v)
        np.testing.assert_allclose(np.asarray(rr.arvo_matrix(jnp.array([x1, x2, x3]))), -H @ R, atol=1e-14)
        # Eq. (5): p = H z, and its third component 2 x3 - 1.
        pz = np.array([-2 * np.cos(p) * np.sqrt(x3 * (1 - x3)), -2 * np.sin(p) * np.sqrt(x3 * (1 - x3)), 2 * x3 - 1])
        np.testing.assert_allclose(H @ [0, 0, 1], pz, atol=1e-14)


def test_orthogonal_with_det_one(dtype):
    tol = 2e-6 if dtype == jnp.float32 else 1e-13
    for m in (rr.arvo_random(jax.random.key(0), (100_000,), dtype), rr.arvo_matrix(jnp.asarray(grid(12), dtype))):
        assert m.dtype == dtype
        m = np.asarray(m, np.float64)
        err = np.abs(np.swapaxes(m, -1, -2) @ m - np.eye(3)).max()
        assert err < tol
        assert np.abs(np.linalg.det(m) - 1).max() < tol
    for q in (rr.subgroup_random(jax.random.key(1), (100_000,), dtype), rr.gaussian_quaternion(jax.random.key(2), (100_000,), dtype)):
        assert q.dtype == dtype
        assert np.abs(np.linalg.norm(np.asarray(q, np.float64), axis=-1) - 1).max() < tol


def test_arvo_jacobian_volume_is_constant(x64):
    # sqrt det(J^T J) of x -> vec M is the volume element; constant = 16 sqrt(2) pi^2 = vol SO(3).
    x = jnp.asarray(grid(20))
    jac = jax.vmap(jax.jacfwd(lambda p: rr.arvo_matrix(p).reshape(9)))(x)
    vol = np.sqrt(np.linalg.det(np.swapaxes(np.asarray(jac), 1, 2) @ np.asarray(jac)))
    np.testing.assert_allclose(vol, ARVO_VOLUME, rtol=1e-11)
    assert abs(ARVO_VOLUME - 223.3237) < 1e-4


def test_subgroup_jacobian_volume_is_constant(x64):
    x = jnp.asarray(grid(20))
    jac = np.asarray(jax.vmap(jax.jacfwd(rr.subgroup_quaternion))(x))
    vol = np.sqrt(np.linalg.det(np.swapaxes(jac, 1, 2) @ jac))
    np.testing.assert_allclose(vol, S3_AREA, rtol=1e-11)


def test_negative_control_jacobian_of_the_map_without_sqrt(x64):
    # The same volume check exposes the square-root-free map: its volume factor varies.
    def bad(x):
        q = rr._subgroup(x[0], x[1], x[2], root=False)
        return q / jnp.linalg.norm(q)

    x = jnp.asarray(grid(8))
    jac = np.asarray(jax.vmap(jax.jacfwd(bad))(x))
    vol = np.sqrt(np.linalg.det(np.swapaxes(jac, 1, 2) @ jac))
    assert vol.max() / vol.min() > 2


def test_arvo_inverse_round_trips(x64):
    x = np.array(jax.random.uniform(jax.random.key(3), (20_000, 3), jnp.float64))
    x[:, 2] = 0.001 + 0.998 * x[:, 2]
    xi = np.asarray(rr.arvo_inverse(rr.arvo_matrix(jnp.asarray(x))))
    assert circ_diff(xi[:, :2], x[:, :2]).max() < 1e-10
    assert np.abs(xi[:, 2] - x[:, 2]).max() < 1e-12
    # the other way round, on Haar rotations from an unrelated sampler, and at x3 = 0
    m = np.asarray(to_matrix(rr.gaussian_quaternion(jax.random.key(4), (20_000,))))
    np.testing.assert_allclose(np.asarray(rr.arvo_matrix(rr.arvo_inverse(m))), m, atol=1e-9)
    m0 = rr.arvo_matrix(jnp.array([0.3, 0.7, 0.0]))
    np.testing.assert_allclose(np.asarray(rr.arvo_matrix(rr.arvo_inverse(m0))), np.asarray(m0), atol=1e-14)
    inv = np.asarray(rr.arvo_inverse(m))
    assert inv.min() >= 0 and inv.max() < 1


def test_subgroup_inverse_round_trips(x64):
    x = np.asarray(jax.random.uniform(jax.random.key(5), (20_000, 3), jnp.float64))
    q = rr.subgroup_quaternion(jnp.asarray(x))
    xi = np.asarray(rr.subgroup_inverse(q))
    assert circ_diff(xi[:, 1:], x[:, 1:]).max() < 1e-9
    assert np.abs(xi[:, 0] - x[:, 0]).max() < 1e-12
    # -q, the same rotation, comes from X + (0, 1/2, 1/2)
    xm = np.asarray(rr.subgroup_inverse(-q))
    assert circ_diff(xm[:, 1:], x[:, 1:] + 0.5).max() < 1e-9
    g = rr.gaussian_quaternion(jax.random.key(6), (1000,))
    np.testing.assert_allclose(np.asarray(rr.subgroup_quaternion(rr.subgroup_inverse(g))), np.asarray(g), atol=1e-12)


def test_pole_image_of_arvo_matrix(x64):
    # GG III.4, p. 118: the pole goes to z = 1 - 2 x3 with azimuth 2 pi x2 (for M e_z = -H e_z;
    # the book's p = H e_z is its antipode, azimuth 2 pi x2 + pi).
    x = jnp.asarray(grid(10))
    pole = np.asarray(rr.arvo_matrix(x))[:, :, 2]
    np.testing.assert_allclose(pole[:, 2], 1 - 2 * np.asarray(x[:, 2]), atol=1e-14)
    az = np.mod(np.arctan2(pole[:, 1], pole[:, 0]) / (2 * np.pi), 1)
    assert circ_diff(az, np.asarray(x[:, 1])).max() < 1e-12


def test_sincos_2pi_accuracy(dtype):
    u = jnp.asarray(np.linspace(-3, 3, 200_001), dtype)
    c, s = rr._sincos_2pi(u)
    # float64 reference on the exactly reduced argument r = u - round(u) (the rounded u is what
    # the function sees), so that the reference itself is good to ~4e-16
    r = np.asarray(u, np.float64)
    r = r - np.round(r)
    tol = 1.5e-7 if dtype == jnp.float32 else 1e-15
    assert np.abs(np.asarray(c, np.float64) - np.cos(2 * np.pi * r)).max() < tol
    assert np.abs(np.asarray(s, np.float64) - np.sin(2 * np.pi * r)).max() < tol
    # exact at the quarter turns
    cq, sq = rr._sincos_2pi(jnp.asarray([0.0, 0.25, 0.5, 0.75], dtype))
    np.testing.assert_array_equal(np.asarray(cq), [1, 0, -1, 0])
    np.testing.assert_array_equal(np.asarray(sq), [0, 1, 0, -1])


def test_jit_vmap_and_batches():
    x = jnp.asarray(grid(5), jnp.float32).reshape(5, 25, 3)
    eager = rr.arvo_matrix(x)
    assert eager.shape == (5, 25, 3, 3)
    np.testing.assert_allclose(np.asarray(jax.jit(rr.arvo_matrix)(x)), np.asarray(eager), atol=1e-6)
    np.testing.assert_allclose(np.asarray(jax.vmap(rr.arvo_matrix)(x)), np.asarray(eager), atol=1e-6)
    q = rr.subgroup_quaternion(x)
    assert q.shape == (5, 25, 4)
    np.testing.assert_allclose(np.asarray(jax.vmap(jax.vmap(rr.subgroup_quaternion))(x)), np.asarray(q), atol=1e-6)
    np.testing.assert_allclose(np.asarray(jax.jit(rr.arvo_inverse)(eager)), np.asarray(rr.arvo_inverse(eager)), atol=1e-6)
    assert rr.arvo_random(jax.random.key(0), (2, 3)).shape == (2, 3, 3, 3)
    assert rr.arvo_random(jax.random.key(0)).shape == (3, 3)
    assert rr.subgroup_random(jax.random.key(0), 7).shape == (7, 4)
    assert jax.jit(rr.arvo_random, static_argnums=1)(jax.random.key(0), (4,)).shape == (4, 3, 3)


def test_gradients(x64):
    x = jnp.array([[0.13, 0.71, 0.37], [0.52, 0.05, 0.81]])
    check_grads(rr.arvo_matrix, (x,), order=1, modes=("fwd", "rev"))
    check_grads(rr.subgroup_quaternion, (x,), order=1, modes=("fwd", "rev"))
    m = rr.arvo_matrix(x)
    check_grads(rr.arvo_inverse, (m,), order=1, modes=("rev",))
    check_grads(rr.subgroup_inverse, (rr.subgroup_quaternion(x),), order=1, modes=("rev",))


# ---------------------------------------------------------------------------------------------
# samplers


def test_samplers_are_the_maps_of_uniform_cube():
    key = jax.random.key(7)
    x = rr.uniform_cube(key, (1000,))
    np.testing.assert_allclose(np.asarray(rr.arvo_random(key, (1000,))), np.asarray(rr.arvo_matrix(x)), atol=1e-6)
    np.testing.assert_allclose(np.asarray(rr.subgroup_random(key, (1000,))), np.asarray(rr.subgroup_quaternion(x)), atol=1e-6)
    # same key, same samples; different keys, different samples
    np.testing.assert_array_equal(np.asarray(rr.arvo_random(key, (10,))), np.asarray(rr.arvo_random(key, (10,))))
    assert not np.allclose(np.asarray(rr.arvo_random(key, (10,))), np.asarray(rr.arvo_random(jax.random.key(8), (10,))))


def test_threefry_hash_matches_the_reference():
    # Known-answer vectors of Threefry-2x32-20 (Random123, Salmon et al. 2011), as used by JAX's tests
    kat = [
        ((0x00000000, 0x00000000), (0x00000000, 0x00000000), (0x6B200159, 0x99BA4EFE)),
        ((0xFFFFFFFF, 0xFFFFFFFF), (0xFFFFFFFF, 0xFFFFFFFF), (0x1CB996FC, 0xBB002BE7)),
        ((0x13198A2E, 0x03707344), (0x243F6A88, 0x85A308D3), (0xC4923A9C, 0x483DF7A0)),
    ]
    for key, ctr, want in kat:
        k = [jnp.uint32(v) for v in key]
        got = rr._threefry2x32(*k, jnp.uint32(ctr[0]), jnp.uint32(ctr[1]))
        assert (int(got[0]), int(got[1])) == want
    # and JAX's own implementation, on random keys and counters
    from jax.extend.random import threefry_2x32

    ks = jax.random.bits(jax.random.key(30), (2,))
    cs = jax.random.bits(jax.random.key(31), (2, 4096))
    ref = np.asarray(threefry_2x32(ks, cs.reshape(-1))).reshape(2, -1)
    got = np.stack([np.asarray(a) for a in rr._threefry2x32(ks[0], ks[1], cs[0], cs[1])])
    np.testing.assert_array_equal(got, ref)


def test_uniform_cube_key_types():
    typed, raw = jax.random.key(5), jax.random.PRNGKey(5)
    np.testing.assert_array_equal(np.asarray(rr.uniform_cube(typed, (8,))), np.asarray(rr.uniform_cube(raw, (8,))))
    x = np.asarray(rr.uniform_cube(jax.random.key(5, impl="rbg"), (1000,)))  # another generator: jax.random.bits
    assert x.shape == (1000, 3) and x.min() >= 0 and x.max() < 1
    np.testing.assert_array_equal(np.asarray(jax.jit(rr.uniform_cube, static_argnums=1)(typed, (8,))), np.asarray(rr.uniform_cube(typed, (8,))))
    with pytest.raises(ValueError, match="single key"):
        rr.uniform_cube(jax.random.split(typed, 2), (3,))


def independence_pvalue(x):
    """Smallest p-value of two checks that the coordinates are independent: correlations (z-tests)
    and a chi-square test of the 4 x 4 cell counts of (frac(64 x1), x2), which is what bits shared
    between x1 and x2 would distort. Bonferroni over the 4 tests."""
    n = len(x)
    c = np.corrcoef(x.T)[np.triu_indices(3, 1)]
    p_corr = 2 * st.norm.sf(np.abs(c) * math.sqrt(n))
    h, _, _ = np.histogram2d(x[:, 0] * 64 % 1, x[:, 1], bins=4)
    p_chi = st.chisquare(h.ravel()).pvalue
    return min(1.0, 4 * min(p_corr.min(), p_chi))


def test_uniform_cube_is_uniform_and_independent(dtype):
    x = np.asarray(rr.uniform_cube(jax.random.key(9), (100_000,), dtype), np.float64)
    assert x.min() >= 0 and x.max() < 1
    for i in range(3):
        assert st.kstest(x[:, i], "uniform").pvalue > ALPHA
    assert independence_pvalue(x) > ALPHA
    if dtype == jnp.float32:  # 21/21/22-bit grid
        assert np.all((x[:, :2] * 2**21) % 1 == 0) and np.all((x[:, 2] * 2**22) % 1 == 0)


def test_negative_control_independence_check_sees_shared_bits():
    # if x2 re-used bits 7-27 of x1 (a plausible slip in the bit slicing), the same check rejects
    x = np.array(rr.uniform_cube(jax.random.key(9), (100_000,)), np.float64)
    x[:, 1] = (x[:, 0] * 64) % 1
    assert independence_pvalue(x) < ALPHA


@pytest.mark.parametrize("name", ["arvo", "subgroup", "gaussian"])
def test_good_samplers_pass_the_haar_battery(name):
    fn = {"arvo": rr.arvo_random, "subgroup": rr.subgroup_random, "gaussian": rr.gaussian_quaternion}[name]
    sample = fn(jax.random.key(2024), (100_000,))
    res = stats.haar_battery(sample, alpha=ALPHA)
    assert res.passed, res.table()
    assert len(res.results) == 9


def test_good_samplers_agree_with_scipy_rotation_random():
    ref = Rotation.random(100_000, rng=np.random.default_rng(11)).as_matrix()
    for fn in (rr.arvo_random, rr.subgroup_random):
        r = stats.two_sample_test(fn(jax.random.key(12), (100_000,)), reference=ref)
        assert r.passed, str(r)
    # negative control: the same test against scipy rejects the uniform-angle sampler
    assert not stats.two_sample_test(rr.wrong_axis_angle(jax.random.key(12), (100_000,)), reference=ref).passed


def test_mean_abs_w_is_4_over_3pi_and_uniform_angle_gives_2_over_pi():
    # GG III.6, p. 128: E|w| = 4/(3 pi) for uniform rotations; a uniform angle gives 2/pi, 3/2 times more.
    n = 100_000
    sd = math.sqrt(0.25 - (4 / (3 * math.pi)) ** 2)  # E w^2 = 1/4 on S^3: the sd of |w| under Haar
    assert abs(sd - 0.2644) < 1e-4
    for fn in (rr.subgroup_random, rr.gaussian_quaternion):
        w = np.abs(np.asarray(fn(jax.random.key(13), (n,)))[:, 0])
        assert abs(w.mean() - 4 / (3 * math.pi)) / (sd / math.sqrt(n)) < Z_CRIT
    w = np.abs(np.asarray(rr.wrong_axis_angle(jax.random.key(13), (n,)))[:, 0])
    sd_bad = math.sqrt(0.5 - (2 / math.pi) ** 2)
    assert abs(w.mean() - 2 / math.pi) / (sd_bad / math.sqrt(n)) < Z_CRIT
    assert abs(w.mean() - 4 / (3 * math.pi)) / (sd / math.sqrt(n)) > 100  # the negative control


def test_arvo_pole_z_and_azimuth_are_uniform():
    # GG III.4: z of the pole's image uniform on [-1, 1], azimuth uniform on [0, 2 pi).
    m = np.asarray(rr.arvo_random(jax.random.key(14), (100_000,)), np.float64)
    pole = m[:, :, 2]
    assert st.kstest(pole[:, 2], st.uniform(-1, 2).cdf).pvalue > ALPHA
    assert st.kstest(np.mod(np.arctan2(pole[:, 1], pole[:, 0]), 2 * np.pi), st.uniform(0, 2 * np.pi).cdf).pvalue > ALPHA
    # negative control: without the square root on x3 (v = (.., x3, sqrt(1 - x3^2))) z is not uniform
    x = np.asarray(rr.uniform_cube(jax.random.key(14), (100_000,)), np.float64)
    z_bad = 1 - 2 * x[:, 2] ** 2
    assert st.kstest(z_bad, st.uniform(-1, 2).cdf).pvalue < ALPHA


def test_wrong_samplers_return_unit_quaternions():
    for fn in rr.WRONG_SAMPLERS.values():
        q = np.asarray(fn(jax.random.key(15), (100_000,)))
        assert q.shape == (100_000, 4)
        np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1, atol=1e-6)


# ---------------------------------------------------------------------------------------------
# wobble and jittering (GG III.4, p. 119-120)


def angles_deg(m):
    return np.degrees(np.asarray(_angle(jnp.asarray(m))))


def test_book_wobble_is_a_perturbation_of_a_half_turn():
    # Fig. 2b's recipe, x1, x3 in [0, 0.1], is centred on diag(-1, -1, 1), a half turn about z.
    np.testing.assert_allclose(np.asarray(rr.arvo_matrix(jnp.array([0.0, 0.37, 0.0]))), np.diag([-1.0, -1, 1]), atol=1e-7)
    m = rr.wobble(jax.random.key(16), (20_000,), 0.1, centred=False)
    a = angles_deg(m)
    assert a.min() >= 140
    # ...though the pole moves little, which is why the arrows of Fig. 2b look like a wobble
    assert np.asarray(m)[:, 2, 2].min() >= 0.8 - 1e-6


def test_centred_wobble_is_small():
    np.testing.assert_allclose(np.asarray(rr.arvo_matrix(jnp.array([0.5, 0.37, 0.0]))), np.eye(3), atol=1e-7)
    for d in (0.02, 0.1, 0.3):
        a = angles_deg(rr.wobble(jax.random.key(17), (20_000,), d))
        pole = math.degrees(math.acos(1 - 2 * d))
        assert a.max() <= pole + 180 * d + 1e-3  # deflection plus twist bound
    a = angles_deg(rr.wobble(jax.random.key(17), (20_000,), 0.1))
    assert a.max() <= 45


def test_wobble_is_haar_restricted_to_the_box():
    # Measure preservation: a Haar sample (from the unrelated Gaussian sampler) lands in the centred
    # box [0.45, 0.55] x [0, 1) x [0, 0.1] with probability d^2 = 0.01 (binomial test), and those
    # that do have the angle distribution of the wobble (two-sample KS).
    n, d = 100_000, 0.1
    m = to_matrix(rr.gaussian_quaternion(jax.random.key(18), (n,)))
    x = np.asarray(rr.arvo_inverse(m))
    inside = (np.abs(x[:, 0] - 0.5) <= d / 2) & (x[:, 2] <= d)
    assert st.binomtest(int(inside.sum()), n, d * d).pvalue > ALPHA
    a_haar = angles_deg(np.asarray(m)[inside])
    a_wob = angles_deg(rr.wobble(jax.random.key(19), (20_000,), d))
    assert st.ks_2samp(a_haar, a_wob).pvalue > ALPHA
    # negative control: the book's box holds as much Haar mass but a different set of rotations
    a_book = angles_deg(rr.wobble(jax.random.key(19), (20_000,), d, centred=False))
    assert st.ks_2samp(a_haar, a_book).pvalue < ALPHA


def test_jittered_cube_is_stratified():
    x = np.asarray(rr.jittered_cube(jax.random.key(20), 4, (3,)))
    assert x.shape == (3, 64, 3)
    cells = np.floor(x * 4).astype(int)
    for b in range(3):
        assert len({tuple(c) for c in cells[b]}) == 64  # one point per cell
    y = np.asarray(rr.jittered_cube(jax.random.key(20), (1, 8, 5)))
    assert y.shape == (40, 3)
    assert len({(int(a * 8), int(b * 5)) for a, b in y[:, 1:]}) == 40
    # each point is uniform on the cube: pooled over many sets, KS against U(0, 1)
    z = np.asarray(rr.jittered_cube(jax.random.key(24), (2, 3, 4), (2000,))).reshape(-1, 3)
    assert min(st.kstest(z[:, i], "uniform").pvalue for i in range(3)) > ALPHA


def test_jittering_reduces_variance():
    # GG III.4, p. 119: jittered inputs give "less clumping". Estimate E[(tr M)^2] = 1 (the
    # character of the 3-dimensional representation has norm 1) with N = 1000 rotations, 200
    # times, from jittered and from independent cube points. Measured ratio: about 18.
    reps, n = 200, 10

    def est(x):
        m = rr.arvo_matrix(x)
        return np.asarray(jnp.mean(jnp.trace(m, axis1=-2, axis2=-1) ** 2, axis=-1), np.float64)

    e_jit = est(rr.jittered_cube(jax.random.key(21), n, (reps,)))
    e_iid = est(rr.uniform_cube(jax.random.key(22), (reps, n**3)))
    for e in (e_jit, e_iid):  # both unbiased
        assert abs(e.mean() - 1) / (e.std(ddof=1) / math.sqrt(reps)) < Z_CRIT
    ratio = e_iid.var(ddof=1) / e_jit.var(ddof=1)
    assert ratio > 5, ratio
    # negative control: the same ratio test, fed a second independent (not jittered) set, does not
    # pass (the ratio of two i.i.d. variance estimates is near 1)
    e_iid2 = est(rr.uniform_cube(jax.random.key(23), (reps, n**3)))
    assert e_iid.var(ddof=1) / e_iid2.var(ddof=1) < 5


# ---------------------------------------------------------------------------------------------
# bad inputs


def test_bad_inputs():
    with pytest.raises(ValueError, match="unit cube"):
        rr.arvo_matrix(jnp.array([0.1, 0.2, 1.5]))
    with pytest.raises(ValueError, match="unit cube"):
        rr.subgroup_quaternion(jnp.array([-0.1, 0.2, 0.5]))
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        rr.arvo_matrix(jnp.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        rr.subgroup_quaternion(jnp.zeros(4))
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 3\)"):
        rr.arvo_inverse(jnp.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"\(\.\.\., 4\)"):
        rr.subgroup_inverse(jnp.zeros(3))
    with pytest.raises(ValueError, match="d must lie"):
        rr.wobble(jax.random.key(0), (3,), 1.5)
    with pytest.raises(ValueError, match="n_per_axis"):
        rr.jittered_cube(jax.random.key(0), 0)
    with pytest.raises(ValueError, match="n_per_axis"):
        rr.jittered_cube(jax.random.key(0), 2.5)
    with pytest.raises(ValueError, match="n_per_axis"):
        rr.jittered_cube(jax.random.key(0), (2, 2))
    with pytest.raises(ValueError, match="floating"):
        rr.arvo_random(jax.random.key(0), (3,), jnp.int32)
    with pytest.raises(ValueError, match="non-negative"):
        rr.subgroup_random(jax.random.key(0), (-1,))
    with pytest.raises(ValueError, match="real"):
        rr.arvo_matrix(jnp.array([0.1, 0.2, 0.3]) * 1j)
    # the boundary of the cube is allowed
    assert np.isfinite(np.asarray(rr.arvo_matrix(jnp.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])))).all()


def test_bad_values_under_jit_are_documented():
    f = jax.jit(rr.arvo_matrix)
    # x1, x2 wrap around...
    np.testing.assert_allclose(np.asarray(f(jnp.array([1.25, -0.7, 0.3]))), np.asarray(rr.arvo_matrix(jnp.array([0.25, 0.3, 0.3]))), atol=1e-6)
    # ... and x3 outside [0, 1] gives NaN
    assert np.isnan(np.asarray(f(jnp.array([0.2, 0.3, -0.1])))).any()
    assert np.isnan(np.asarray(jax.jit(rr.subgroup_quaternion)(jnp.array([1.2, 0.3, 0.1])))).any()


def test_nan_and_non_rotations_are_refused_eagerly():
    # issue 8: a NaN used to pass the cube check (and gave a matrix that was NaN except M33), and
    # arvo_inverse(2 I) returned [0.5, 0, 0]. Eagerly, both must raise a clear ValueError.
    for bad in ([0.1, 0.2, np.nan], [np.nan, 0.2, 0.3]):
        with pytest.raises(ValueError, match="NaN"):
            rr.arvo_matrix(jnp.array(bad))
        with pytest.raises(ValueError, match="NaN"):
            rr.subgroup_quaternion(jnp.array(bad))
    m = np.asarray(rr.arvo_matrix(jnp.array([0.1, 0.2, 0.3])))
    for bad, what in [(2 * np.eye(3), "rotation"), (np.diag([1.0, 1.0, -1.0]), "determinant"), (m + 0.01, "rotation"), (m * np.nan, "finite")]:
        with pytest.raises(ValueError, match=what):
            rr.arvo_inverse(jnp.asarray(bad, jnp.float32))
    # a batch is refused when one of its matrices is bad, and the message names the worst error
    batch = np.stack([m, m, 2 * np.eye(3)])
    with pytest.raises(ValueError, match=r"M\^T M - I"):
        rr.arvo_inverse(jnp.asarray(batch))
    # rounding-level deviations (float32 products of rotations) are accepted
    noisy = m + 1e-6 * np.asarray(jax.random.normal(jax.random.key(40), (3, 3)))
    assert np.isfinite(np.asarray(rr.arvo_inverse(jnp.asarray(noisy, jnp.float32)))).all()
    for bad in (np.zeros(4), [np.nan, 0, 0, 1.0]):
        with pytest.raises(ValueError, match="nonzero|finite"):
            rr.subgroup_inverse(jnp.asarray(bad, jnp.float32))


def test_bad_values_under_jit_give_what_the_docstrings_say():
    # Under jit nothing can be checked; the docstrings say what comes out.
    m = jax.jit(rr.arvo_matrix)(jnp.array([np.nan, 0.2, 0.3]))
    m = np.asarray(m)
    assert np.isnan(m[:, :2]).all() and np.isfinite(m[:, 2]).all()  # a NaN x1 spoils the columns it turns
    assert np.isnan(np.asarray(jax.jit(rr.arvo_matrix)(jnp.array([0.1, 0.2, np.nan])))).all()
    # arvo_inverse of a non-rotation is the preimage computed as if it were one: a point of the cube, meaningless
    x = np.asarray(jax.jit(rr.arvo_inverse)(2 * jnp.eye(3)))
    assert x.shape == (3,) and (0 <= x).all() and (x <= 1).all()
    assert np.isnan(np.asarray(jax.jit(rr.subgroup_inverse)(jnp.zeros(4)))).all()


def test_arvo_map_is_the_subgroup_map_of_a_quaternion(x64):
    # GG III.4 and III.6 unified: M(x) is the rotation of the unit quaternion
    # q = (-s sqrt(1 - x3), sqrt(x3) cos(2 pi x2 - psi), sqrt(x3) sin(2 pi x2 - psi), c sqrt(1 - x3)),
    # psi = -pi x1, (c, s) = (cos psi, sin psi): Shoemake's subgroup map at
    # X = (1 - x3, 1/4 - x2 - x1/2, 1/4 - x1/2) mod 1, an affine, volume-preserving change of variables.
    x = grid(12)
    x1, x2, x3 = x.T
    psi = -np.pi * x1
    c, s = np.cos(psi), np.sin(psi)
    q = np.stack([-s * np.sqrt(1 - x3), np.sqrt(x3) * np.cos(2 * np.pi * x2 - psi), np.sqrt(x3) * np.sin(2 * np.pi * x2 - psi), c * np.sqrt(1 - x3)], -1)
    m = np.asarray(rr.arvo_matrix(jnp.asarray(x)))
    assert np.abs(np.asarray(to_matrix(jnp.asarray(q))) - m).max() < 1e-14
    X = np.stack([1 - x3, np.mod(0.25 - x2 - x1 / 2, 1), np.mod(0.25 - x1 / 2, 1)], -1)
    np.testing.assert_allclose(np.asarray(rr.subgroup_quaternion(jnp.asarray(X))), q, atol=1e-14)
    # negative control: without the half angle (psi = -2 pi x1) the identity fails
    q_bad = q.copy()
    q_bad[:, 0], q_bad[:, 3] = np.sin(2 * np.pi * x1) * np.sqrt(1 - x3), np.cos(2 * np.pi * x1) * np.sqrt(1 - x3)
    assert np.abs(np.asarray(to_matrix(jnp.asarray(q_bad))) - m).max() > 0.1


# ---------------------------------------------------------------------------------------------
# GG III.6's smaller claims (pp. 125-131)


def test_planar_warm_up_means():
    # p. 125: a uniform angle gives E|x| = 2/pi; x uniform on [-1, 1] with y = ±sqrt(1 - x^2) gives 1/2
    from scipy import integrate

    assert abs(integrate.quad(lambda t: 2 * np.cos(t), 0, np.pi / 2)[0] / np.pi - 2 / np.pi) < 1e-12
    k1, k2 = jax.random.split(jax.random.key(41))
    n = 200_000
    x_good = np.abs(np.cos(2 * np.pi * np.asarray(jax.random.uniform(k1, (n,)), np.float64)))
    x_bad = np.abs(np.asarray(jax.random.uniform(k2, (n,), minval=-1.0, maxval=1.0), np.float64))
    sd_good, sd_bad = math.sqrt(0.5 - (2 / math.pi) ** 2), math.sqrt(1 / 12)
    assert abs(x_good.mean() - 2 / math.pi) / (sd_good / math.sqrt(n)) < Z_CRIT
    assert abs(x_bad.mean() - 0.5) / (sd_bad / math.sqrt(n)) < Z_CRIT
    assert abs(x_bad.mean() - 2 / math.pi) / (sd_bad / math.sqrt(n)) > 100  # the two laws differ


def test_printed_integrals_of_pp_126_to_131():
    # The integrals of pp. 126-127 and 131 give the stated values only without their printed minus signs,
    # and "sin pi/2 X2" must be sin((pi/2) X2), whose CDF is (2/pi) arcsin x.
    from scipy import integrate

    half = integrate.quad(lambda h: np.cos(h) * np.sin(h), 0, np.pi / 2)[0]
    assert abs(half - 0.5) < 1e-12 and abs(integrate.quad(lambda h: -np.cos(h) * np.sin(h), 0, np.pi / 2)[0] + 0.5) < 1e-12
    for x in (0.2, 0.5, 0.9):
        assert abs(integrate.quad(np.cos, 0, np.arcsin(x))[0] - x) < 1e-12
        sphere3 = integrate.quad(lambda h: 4 * np.pi * np.cos(h) ** 2, 0, np.arcsin(x))[0] / np.pi**2
        assert abs(sphere3 - stats.abs_component_cdf(x)) < 1e-12
    mean_w = integrate.quad(lambda h: 4 * np.pi * np.cos(h) ** 2 * np.sin(h), 0, np.pi / 2)[0] / np.pi**2
    assert abs(mean_w - 4 / (3 * np.pi)) < 1e-12
    u = np.asarray(jax.random.uniform(jax.random.key(42), (100_000,)), np.float64)
    arcsin_cdf = lambda x: 2 / np.pi * np.arcsin(np.clip(x, 0, 1))
    assert st.kstest(np.sin(np.pi / 2 * u), arcsin_cdf).pvalue > ALPHA
    assert st.kstest(np.sin(np.pi / (2 * u.clip(1e-9))) % 1, arcsin_cdf).pvalue < ALPHA  # the other reading, (sin pi)/(2 X2), is not it


def test_printed_quaternion_matrix_of_p127():
    # p. 127 prints the rotation matrix of w + ix + jy + kz (the text's "w + iv + jx + kz" is a misprint):
    # it is quat.to_matrix of (w, x, y, z), for column vectors, and urot.c's Qt_ToMatrix is its transpose.
    q = np.asarray(rr.gaussian_quaternion(jax.random.key(43), (50,)), np.float64)
    w, x, y, z = q.T
    printed = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * x * y - 2 * w * z, 2 * x * z + 2 * w * y],
            [2 * x * y + 2 * w * z, 1 - 2 * (x * x + z * z), 2 * y * z - 2 * w * x],
            [2 * x * z - 2 * w * y, 2 * y * z + 2 * w * x, 1 - 2 * (x * x + y * y)],
        ]
    ).transpose(2, 0, 1)
    np.testing.assert_allclose(np.asarray(to_matrix(jnp.asarray(q, jnp.float32))), printed, atol=1e-6)
    assert np.abs(np.swapaxes(printed, 1, 2) - printed).max() > 0.1  # not symmetric: the transpose is another matrix


def test_subgroup_derivation_of_p130():
    # The coset representative (w, x, y, 0) sends the pole to height 2 w^2 - 1, and its product with the z turn
    # (c, 0, 0, s) is (c w, c x + s y, -s x + c y, s w) (the gem's [cx + sy, -sx + cy, sw, cw], scalar last).
    x0, a, b = np.asarray(jax.random.uniform(jax.random.key(44), (3, 1000)), np.float64)
    w = np.sqrt(x0)
    x, y = np.sqrt(1 - x0) * np.cos(2 * np.pi * a), np.sqrt(1 - x0) * np.sin(2 * np.pi * a)
    place = np.stack([w, x, y, 0 * w], -1)
    c, s = np.cos(np.pi * b), np.sin(np.pi * b)
    with jax.enable_x64(True):
        pole = np.asarray(quat.rotate(jnp.asarray(place), jnp.array([0.0, 0.0, 1.0])))
        prod = np.asarray(quat.multiply(jnp.asarray(place), jnp.asarray(np.stack([c, 0 * c, 0 * c, s], -1))))
    np.testing.assert_allclose(pole[:, 2], 2 * w**2 - 1, atol=1e-12)
    np.testing.assert_allclose(prod, np.stack([c * w, c * x + s * y, -s * x + c * y, s * w], -1), atol=1e-12)
    # negative control: the other order of the product is a different quaternion
    with jax.enable_x64(True):
        other = np.asarray(quat.multiply(jnp.asarray(np.stack([c, 0 * c, 0 * c, s], -1)), jnp.asarray(place)))
    assert np.abs(other - prod).max() > 0.1


def test_s3_cosets_of_p130():
    # The triangle example: H = {(1,2,3), (3,2,1)} and the gem's three cosets are the left cosets gH.
    def compose(p, r):
        return tuple(p[j - 1] for j in r)

    import itertools

    s3 = list(itertools.permutations((1, 2, 3)))
    h = [(1, 2, 3), (3, 2, 1)]
    cosets = {frozenset(compose(g, k) for k in h) for g in s3}
    book = {frozenset({(1, 2, 3), (3, 2, 1)}), frozenset({(2, 3, 1), (1, 3, 2)}), frozenset({(3, 1, 2), (2, 1, 3)})}
    assert cosets == book
    right = {frozenset(compose(k, g) for k in h) for g in s3}
    assert right != book  # negative control: the right cosets Hg are other sets
