"""Tests for gems.transform.quaternion: the shared algebra, and spin-slerp (GG III.1, pp. 96-97).

References used here, none derived from the module itself: scipy.spatial.transform (Rotation,
Slerp, geometric_slerp), NumPy float64 evaluations of closed forms (the gem's two-term formula
with an accurate θ, as the reference for float32), the golden values printed by the book's
``quatspin.c`` (design notes, §1.3), and a line-by-line NumPy port of ``quatspin.c`` to pin where
our degenerate-case behaviour differs from it.
"""

from __future__ import annotations

from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy.spatial import geometric_slerp
from scipy.spatial.transform import Rotation, Slerp

from gems.transform import quaternion as quat

# Value checks run on jitted functions (one compilation per shape instead of one per primitive:
# eager op-by-op dispatch would make this file several times slower); the eager path, with its
# ValueErrors, is tested explicitly further down.
jq = SimpleNamespace(
    **{name: jax.jit(getattr(quat, name)) for name in quat.__all__ if name not in ("identity", "angular_velocity")},
    angular_velocity=jax.jit(quat.angular_velocity, static_argnames="frame"),
)


def _unit(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _R(q):
    return Rotation.from_quat(np.asarray(q, dtype=np.float64), scalar_first=True)


def _same_rotation(p, q):
    """Distance between quaternions up to sign (the double cover), shape (...)."""
    p, q = np.asarray(p, np.float64), np.asarray(q, np.float64)
    return np.minimum(np.linalg.norm(p - q, axis=-1), np.linalg.norm(p + q, axis=-1))


def _quatspin_c(alpha, a, b, spin):
    """Line-by-line NumPy port of the book's quatspin.c (double precision), scalar alpha, one pair."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    cos_t = float(a @ b)
    bflip = cos_t < 0.0
    if bflip:
        cos_t = -cos_t
    if 1.0 - cos_t < 1e-6:
        beta = 1.0 - alpha
    else:
        theta = np.arccos(cos_t)
        phi = theta + spin * np.pi
        sin_t = np.sin(theta)
        beta = np.sin(theta - alpha * phi) / sin_t
        alpha = np.sin(alpha * phi) / sin_t
    if bflip:
        alpha = -alpha
    return beta * a + alpha * b


def _pair_at_angle(rng, n, theta):
    """n pairs (A, B) with B = A ⊗ (cos θ, sin θ u): quaternion angle exactly θ in exact arithmetic."""
    A = _unit(rng, n)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    r = np.concatenate([np.full((n, 1), np.cos(theta)), np.sin(theta) * u], axis=-1)
    B = _R(A) * _R(r)  # rotation composition in float64
    B = B.as_quat(scalar_first=True)
    B *= np.sign(np.sum(A * B, axis=-1, keepdims=True))  # as_quat canonicalises; restore A's hemisphere
    return A, B


def _ref_spin_slerp(A, B, t, k):
    """The gem's two-term formula in float64 (or long double), with θ from atan2 of |B∓A|.

    ``acos(A·B)`` would lose ``eps/θ²`` of θ's relative precision; the half-angle form is accurate,
    so this is a good reference for float32 results whenever ``eps64/θ`` is negligible.
    """
    dt = np.result_type(A, B, np.float64)
    A = np.asarray(A, dt) / np.linalg.norm(np.asarray(A, dt), axis=-1, keepdims=True)
    B = np.asarray(B, dt) / np.linalg.norm(np.asarray(B, dt), axis=-1, keepdims=True)
    B = np.where(np.sum(A * B, axis=-1, keepdims=True) < 0, -B, B)
    th = 2 * np.arctan2(np.linalg.norm(B - A, axis=-1), np.linalg.norm(B + A, axis=-1))[..., None]
    phi = th + np.asarray(k, dt)[..., None] * np.pi
    t = np.asarray(t, dt)[..., None]
    return (np.sin(th - t * phi) * A + np.sin(t * phi) * B) / np.sin(th)


def _check_second_derivatives(f, x, h=1e-5, tol=1e-6, n_dirs=3, seed=0):
    """Second directional derivatives of f at x (forward over forward) against central differences.

    Along a few random directions u: d²/de² f(x + e u) from nested jax.jvp, compared with the
    central difference of the first directional derivative. Far cheaper to compile than
    check_grads(order=2) or a full jax.hessian of a long program.
    """
    x = jnp.asarray(x)
    d1 = jax.jit(lambda y, u: jax.jvp(f, (y,), (u,))[1])
    d2 = jax.jit(lambda y, u: jax.jvp(lambda z: jax.jvp(f, (z,), (u,))[1], (y,), (u,))[1])
    for u in np.random.default_rng(seed).normal(size=(n_dirs,) + x.shape):
        u = jnp.asarray(u, x.dtype)
        fd = (np.asarray(d1(x + h * u, u)) - np.asarray(d1(x - h * u, u))) / (2 * h)
        ad = np.asarray(d2(x, u))
        np.testing.assert_allclose(ad, fd, atol=tol * max(1.0, float(np.max(np.abs(ad)))))


# ==========================================================================================================
# The algebra


def test_identity_shape_and_dtype(x64):
    e = quat.identity((2, 3))
    assert e.shape == (2, 3, 4) and e.dtype == jnp.float64
    np.testing.assert_array_equal(e[1, 2], [1, 0, 0, 0])
    assert quat.identity(dtype=jnp.float32).dtype == jnp.float32


def test_group_axioms(x64):
    rng = np.random.default_rng(0)
    p, q, r = (jnp.asarray(rng.normal(size=(50, 4))) for _ in range(3))  # not unit: a division algebra
    np.testing.assert_allclose(jq.multiply(jq.multiply(p, q), r), jq.multiply(p, jq.multiply(q, r)), atol=1e-12)
    e = quat.identity()
    np.testing.assert_allclose(jq.multiply(e, q), q, atol=0)
    np.testing.assert_allclose(jq.multiply(q, e), q, atol=0)
    np.testing.assert_allclose(jq.multiply(q, jq.inverse(q)), jnp.broadcast_to(e, q.shape), atol=1e-14)
    np.testing.assert_allclose(jq.multiply(jq.inverse(q), q), jnp.broadcast_to(e, q.shape), atol=1e-14)
    # norm is multiplicative; conjugation reverses products; Hamilton: i² = j² = k² = ijk = -1
    np.testing.assert_allclose(jq.norm(jq.multiply(p, q)), jq.norm(p) * jq.norm(q), rtol=1e-13)
    np.testing.assert_allclose(
        jq.conjugate(jq.multiply(p, q)), jq.multiply(jq.conjugate(q), jq.conjugate(p)), atol=1e-13
    )
    i, j, k = jnp.eye(4)[1], jnp.eye(4)[2], jnp.eye(4)[3]
    for u in (i, j, k):
        np.testing.assert_array_equal(jq.multiply(u, u), -e)
    np.testing.assert_array_equal(jq.multiply(jq.multiply(i, j), k), -e)
    np.testing.assert_array_equal(jq.multiply(i, j), k)


def test_multiply_is_scipy_composition_and_a_matrix_homomorphism(dtype):
    rng = np.random.default_rng(1)
    p, q = _unit(rng, 200), _unit(rng, 200)
    pq = jq.multiply(jnp.asarray(p, dtype), jnp.asarray(q, dtype))
    assert pq.dtype == dtype
    tol = 1e-12 if dtype == jnp.float64 else 2e-6
    assert np.max(_same_rotation(pq, (_R(p) * _R(q)).as_quat(scalar_first=True))) < tol
    Rp, Rq = jq.to_matrix(jnp.asarray(p, dtype)), jq.to_matrix(jnp.asarray(q, dtype))
    np.testing.assert_allclose(jq.to_matrix(pq), Rp @ Rq, atol=5 * tol)


def test_to_matrix_matches_scipy_and_is_a_rotation(dtype):
    rng = np.random.default_rng(2)
    q = _unit(rng, 300)
    M = jq.to_matrix(jnp.asarray(q, dtype))
    tol = 1e-13 if dtype == jnp.float64 else 1e-6
    np.testing.assert_allclose(M, _R(q).as_matrix(), atol=tol)
    np.testing.assert_allclose(M @ jnp.swapaxes(M, -1, -2), np.broadcast_to(np.eye(3), M.shape), atol=tol)
    np.testing.assert_allclose(np.linalg.det(np.asarray(M, np.float64)), 1.0, atol=5 * tol)
    # any nonzero q gives the rotation of q/|q|; -q gives the same matrix
    np.testing.assert_allclose(jq.to_matrix(jnp.asarray(3.5 * q, dtype)), M, atol=tol)
    np.testing.assert_allclose(jq.to_matrix(jnp.asarray(-q, dtype)), M, atol=tol)


def test_from_matrix_matches_scipy_including_near_180_degrees(x64):
    rng = np.random.default_rng(3)
    q = _unit(rng, 300)
    # hard cases: identity, exact half-turns about each axis and about a random axis, angles near π
    axes = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]]) / np.array([[1], [1], [1], [np.sqrt(3)]])
    hard = [Rotation.identity()] + [Rotation.from_rotvec(a * np.pi) for a in axes]
    hard += [Rotation.from_rotvec(a * (np.pi - 1e-7)) for a in axes]
    Ms = np.concatenate([_R(q).as_matrix(), np.stack([h.as_matrix() for h in hard])])
    got = jq.from_matrix(jnp.asarray(Ms))
    assert np.all(np.asarray(got[:, 0]) >= 0)
    want = Rotation.from_matrix(Ms).as_quat(scalar_first=True)
    assert np.max(_same_rotation(got, want)) < 1e-13
    np.testing.assert_allclose(jq.to_matrix(got), Ms, atol=1e-13)  # round trip
    np.testing.assert_allclose(np.linalg.norm(got, axis=-1), 1.0, atol=1e-15)


def test_from_matrix_float32_round_trip():
    rng = np.random.default_rng(4)
    M = _R(_unit(rng, 500)).as_matrix().astype(np.float32)
    got = jq.from_matrix(jnp.asarray(M))
    assert got.dtype == jnp.float32
    np.testing.assert_allclose(jq.to_matrix(got), M, atol=2e-6)


def test_axis_angle_and_rotation_angle_match_scipy(x64):
    rng = np.random.default_rng(5)
    axis = rng.normal(size=(200, 3))
    angle = rng.uniform(-np.pi, np.pi, 200)
    q = jq.from_axis_angle(axis, angle)  # the axis need not be unit
    n = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    want = Rotation.from_rotvec(n * angle[:, None]).as_quat(scalar_first=True)
    np.testing.assert_allclose(q, want * np.sign(want[:, :1]) * np.sign(np.cos(angle / 2))[:, None], atol=1e-14)
    np.testing.assert_allclose(jq.rotation_angle(q), np.abs(angle), atol=1e-14)
    ax2, ang2 = jq.to_axis_angle(q)
    np.testing.assert_allclose(ang2, np.abs(angle), atol=1e-14)
    np.testing.assert_allclose(ax2 * np.sign(angle)[:, None], n, atol=1e-12)
    # rotation_angle keeps full relative precision near 0 and π, where 2 acos|w| would not
    tiny = jq.from_axis_angle(jnp.array([0.0, 0.0, 1.0]), 1e-9)
    assert float(jq.rotation_angle(tiny)) == pytest.approx(1e-9, rel=1e-12)
    near_pi = jq.from_axis_angle(jnp.array([1.0, 0.0, 0.0]), np.pi - 1e-9)
    assert float(jq.rotation_angle(near_pi)) == pytest.approx(np.pi - 1e-9, abs=1e-15)
    # the identity's axis is the documented (0, 0, 1)
    np.testing.assert_array_equal(jq.to_axis_angle(quat.identity())[0], [0, 0, 1])


def test_rotate_matches_matrix_and_scipy(dtype):
    rng = np.random.default_rng(6)
    q, v = _unit(rng, 300), rng.normal(size=(300, 3))
    got = jq.rotate(jnp.asarray(q, dtype), jnp.asarray(v, dtype))
    tol = 1e-13 if dtype == jnp.float64 else 5e-6
    np.testing.assert_allclose(got, _R(q).apply(v), atol=tol)
    np.testing.assert_allclose(got, jnp.einsum("...ij,...j->...i", jq.to_matrix(jnp.asarray(q, dtype)), v), atol=tol)
    # broadcasting: one rotation, many vectors
    one = jq.rotate(jnp.asarray(q[0], dtype), jnp.asarray(v, dtype))
    np.testing.assert_allclose(one, _R(q[0]).apply(v), atol=tol)


def test_exp_log_inverse_pairs_and_axis_angle(x64):
    rng = np.random.default_rng(7)
    q = rng.normal(size=(200, 4))  # general nonzero quaternions
    np.testing.assert_allclose(jq.exp(jq.log(q)), q, atol=1e-13)
    v = rng.normal(size=(200, 3))
    v *= (rng.uniform(0, 3.0, 200) / np.linalg.norm(v, axis=-1))[:, None]  # |v| < π: principal branch
    w = np.concatenate([rng.normal(size=(200, 1)), v], axis=-1)
    np.testing.assert_allclose(jq.log(jq.exp(w)), w, atol=1e-12)
    # exp of the pure quaternion (0, θn/2) is the rotation by θ about n; |exp| = e^w
    n = v / np.linalg.norm(v, axis=-1, keepdims=True)
    theta = 2 * np.linalg.norm(v, axis=-1)
    pure = np.concatenate([np.zeros((200, 1)), v], axis=-1)
    np.testing.assert_allclose(jq.exp(pure), jq.from_axis_angle(n, theta), atol=1e-14)
    np.testing.assert_allclose(jq.norm(jq.exp(w)), np.exp(w[:, 0]), rtol=1e-13)
    # the removable singularities: exp(0) = 1, log(w, 0) = (log w, 0) for w > 0
    np.testing.assert_allclose(jq.exp(jnp.zeros(4)), [1, 0, 0, 0], atol=0)
    np.testing.assert_allclose(jq.log(jnp.array([2.0, 0, 0, 0])), [np.log(2.0), 0, 0, 0], atol=1e-16)


def test_power_is_fractional_rotation(x64):
    rng = np.random.default_rng(8)
    axis = rng.normal(size=(100, 3))
    angle = rng.uniform(0, np.pi, 100)
    t = rng.uniform(-2, 2, 100)
    q = jq.from_axis_angle(axis, angle)
    np.testing.assert_allclose(jq.power(q, t), jq.from_axis_angle(axis, t * angle), atol=1e-13)
    np.testing.assert_allclose(jq.power(q, 1.0), q, atol=1e-14)
    np.testing.assert_allclose(jq.power(q, 0.0), jnp.broadcast_to(quat.identity(), q.shape), atol=1e-15)
    h = jq.power(q, 0.5)
    np.testing.assert_allclose(jq.multiply(h, h), q, atol=1e-14)


def test_normalize_dot_canonical(x64):
    rng = np.random.default_rng(9)
    q = rng.normal(size=(100, 4))
    u = jq.normalize(q)
    np.testing.assert_allclose(jq.norm(u), 1.0, atol=1e-15)
    np.testing.assert_allclose(jq.dot(u, u), 1.0, atol=1e-15)
    np.testing.assert_allclose(jq.dot(q, u), np.linalg.norm(q, axis=-1), rtol=1e-14)
    c = jq.canonical(u)
    assert np.all(np.asarray(c[:, 0]) >= 0)
    np.testing.assert_allclose(jq.to_matrix(c), jq.to_matrix(u), atol=1e-14)
    assert np.all(np.isnan(np.asarray(jq.normalize(jnp.zeros(4)))))  # documented: no direction
    assert np.all(np.isfinite(jax.grad(lambda x: jq.norm(x))(jnp.zeros(4))))


def test_algebra_gradients(x64):
    """check_grads (analytic vs finite differences) of every differentiable function, in one jitted batch."""
    rng = np.random.default_rng(10)
    p, q = jnp.asarray(rng.normal(size=(3, 4))), jnp.asarray(rng.normal(size=(3, 4)))
    v = jnp.asarray(rng.normal(size=(3, 3)))
    R = jnp.asarray(_R(_unit(rng, 3)).as_matrix())
    t = jnp.array([0.37, -0.4, 1.3])
    # exp and log also at their removable singularities: v = 0 (and w > 0 for log)
    q0 = jnp.concatenate([q, jnp.zeros((1, 4)), jnp.array([[0.7, 0.0, 0.0, 0.0]])])
    qlog = q0[jnp.array([0, 1, 2, 4])]

    def everything(p, q, v, R, t, q0, qlog):
        u = quat.normalize(q)
        return (
            quat.multiply(p, q), quat.to_matrix(q), quat.rotate(u, v), quat.from_matrix(R),
            quat.rotation_angle(q), quat.power(u, t), quat.exp(q0), quat.log(qlog),
        )

    check_grads(jax.jit(everything), (p, q, v, R, t, q0, qlog), order=1, modes=["rev"])
    # second order for exp and log: cos|v|, sin|v|/|v| and atan2(|v|, w)/|v| are evaluated as
    # functions of |v|², so even the Hessian is right at v = 0 (with sinc(safe_norm(v)) it is 0 there)
    wts = jnp.array([0.3, -1.1, 0.7, 2.0])
    pts = jnp.stack([q0[0], q0[3], q0[4]])  # generic, v = 0 with w = 0 (exp), v = 0 with w > 0
    _check_second_derivatives(lambda y: jnp.sum(quat.exp(y) * wts) + jnp.sum(quat.log(y[jnp.array([0, 2])]) * wts), pts)
    H = np.asarray(jax.jit(jax.hessian(lambda y: quat.exp(y)[0]))(jnp.zeros(4)))  # e^w cos|v| at 0
    np.testing.assert_allclose(H, np.diag([1.0, -1.0, -1.0, -1.0]), atol=1e-12)


def test_algebra_jit_vmap(x64):
    """Under vmap (per-example) every function gives the batched result; eager equals jit."""
    rng = np.random.default_rng(11)
    p, q = jnp.asarray(_unit(rng, 8)), jnp.asarray(_unit(rng, 8))
    np.testing.assert_allclose(quat.multiply(p, q), jq.multiply(p, q), atol=1e-15)  # eager once
    np.testing.assert_allclose(jax.vmap(jq.multiply)(p, q), jq.multiply(p, q), atol=1e-15)
    np.testing.assert_allclose(jax.vmap(jq.rotate)(p, q[:, 1:]), jq.rotate(p, q[:, 1:]), atol=1e-15)
    for f in (jq.to_matrix, jq.log, jq.exp, jq.canonical, jq.rotation_angle, jq.from_matrix):
        x = jq.to_matrix(q) if f is jq.from_matrix else q
        np.testing.assert_allclose(jax.vmap(f)(x), f(x), atol=1e-15)



@pytest.mark.parametrize(
    "call",
    [
        lambda: quat.multiply(jnp.ones(3), jnp.ones(4)),
        lambda: quat.conjugate(jnp.ones((2, 5))),
        lambda: quat.to_matrix(jnp.ones(3)),
        lambda: quat.from_matrix(jnp.ones((3, 4))),
        lambda: quat.from_axis_angle(jnp.ones(4), 1.0),
        lambda: quat.rotate(jnp.ones(4), jnp.ones(4)),
        lambda: quat.log(jnp.ones(())),
        lambda: quat.normalize("abcd"),
        lambda: quat.dot(jnp.ones(4), jnp.ones(4) * 1j),
    ],
)
def test_algebra_rejects_bad_shapes_and_types(call):
    with pytest.raises(ValueError):
        call()


# ==========================================================================================================
# Spin-slerp (GG III.1)

A_GOLD = np.array([1.0, 0.0, 0.0, 0.0])
B_GOLD = np.array([np.cos(np.pi / 8), 0.0, 0.0, np.sin(np.pi / 8)])  # a 45° turn about z
# quatspin.c output, (w, z) with x = y = 0, for t = 0.25, 0.5, 0.75, 1 (design notes §1.3)
GOLDEN = {
    -1: [(0.773010, -0.634393), (0.195090, -0.980785), (-0.471397, -0.881921), (-0.923880, -0.382683)],
    0: [(0.995185, 0.098017), (0.980785, 0.195090), (0.956940, 0.290285), (0.923880, 0.382683)],
    1: [(0.634393, 0.773010), (-0.195090, 0.980785), (-0.881921, 0.471397), (-0.923880, -0.382683)],
    2: [(-0.098017, 0.995185), (-0.980785, -0.195090), (0.290285, -0.956940), (0.923880, 0.382683)],
}


@pytest.mark.parametrize("k", sorted(GOLDEN))
def test_golden_values_of_quatspin_c(k, dtype):
    t = jnp.array([0.25, 0.5, 0.75, 1.0], dtype)
    q = np.asarray(jq.slerp(jnp.asarray(A_GOLD, dtype), jnp.asarray(B_GOLD, dtype), t, k))
    want = np.array(GOLDEN[k])
    np.testing.assert_allclose(q[:, [0, 3]], want, atol=1e-6 if dtype == jnp.float64 else 1.5e-6)
    np.testing.assert_array_equal(q[:, 1:3], 0.0)
    # and our port of the C code reproduces the same table (so the port is right for the next tests)
    port = np.stack([_quatspin_c(float(s), A_GOLD, B_GOLD, k) for s in t])
    np.testing.assert_allclose(port[:, [0, 3]], want, atol=1e-6)


def test_unit_norm_and_agreement_with_the_gems_formula(x64):
    rng = np.random.default_rng(20)
    n = 4000
    A, B = _unit(rng, n), _unit(rng, n)
    t = rng.uniform(-0.5, 1.5, n)  # extrapolation included
    k = rng.integers(-3, 4, n)
    q = jq.slerp(A, B, t, k)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-14)
    np.testing.assert_allclose(q, _ref_spin_slerp(A, B, t, k), atol=1e-12)


def test_endpoints_are_exact(dtype):
    """q(0) = q0/|q0| and q(1) = (-1)^k B'/|B'| up to the rounding of the normalisation, for every k."""
    rng = np.random.default_rng(21)
    A = jnp.asarray(_unit(rng, 500), dtype)
    B = jnp.asarray(_unit(rng, 500), dtype)
    Bp = jnp.where((jnp.sum(A * B, -1) < 0)[:, None], -B, B)
    tol = float(jnp.finfo(dtype).eps)  # one ulp of 1
    for k in (-3, -1, 0, 1, 2, 1000):
        np.testing.assert_allclose(jq.slerp(A, B, 0.0, k), jq.normalize(A), rtol=0, atol=tol)
        np.testing.assert_allclose(jq.slerp(A, B, 1.0, k), (-1.0) ** k * jq.normalize(Bp), rtol=0, atol=tol)
        # the far key's weight vanishes exactly: the end key comes out of the same code as the start key
        np.testing.assert_array_equal(jq.slerp(A, B, 1.0, k), (-1.0) ** k * jq.slerp(Bp, A, 0.0, k))


def test_endpoint_drift_of_the_naive_formula_with_many_spins():
    """Negative control for the exact endpoints: sin/cos of θ + kπ in float32 miss B for large k."""
    A, B = jnp.asarray(A_GOLD, jnp.float32), jnp.asarray(B_GOLD, jnp.float32)
    k = 1000
    th = jnp.float32(np.pi / 8)
    phi = th + k * jnp.float32(np.pi)
    naive = (jnp.sin(th - phi) * A + jnp.sin(phi) * B) / jnp.sin(th)
    assert float(jnp.max(jnp.abs(naive - B))) > 1e-5  # the naive evaluation misses the key by ~100 ulps
    assert float(jnp.max(jnp.abs(jq.slerp(A, B, 1.0, k) - B))) <= 2 * np.finfo(np.float32).eps


def test_constant_angular_speed_and_angular_velocity(x64):
    """|dq/dt| = |θ + kπ| at every t (jax.jvp), and ω = 2 q' q* is one fixed vector: the closed form."""
    rng = np.random.default_rng(22)
    A, B = _unit(rng, 6), _unit(rng, 6)
    theta = np.arccos(np.abs(np.sum(A * B, -1)))
    ts = np.array([0.0, 0.1, 0.25, 0.4, 0.5 - 1e-9, 0.5, 0.5 + 1e-9, 0.6, 0.75, 0.9, 1.0])
    T = np.broadcast_to(ts[:, None], (len(ts), len(A)))  # (11 samples, 6 pairs)
    for k in (-2, -1, 0, 1, 3):
        w_world = jq.angular_velocity(A, B, k)
        w_body = jq.angular_velocity(A, B, k, frame="body")
        np.testing.assert_allclose(np.linalg.norm(w_world, axis=-1), 2 * np.abs(theta + k * np.pi), rtol=1e-12)
        np.testing.assert_allclose(w_world, jq.rotate(A, w_body), atol=1e-12)
        q, qdot = jax.jvp(lambda s: jq.slerp(A, B, s, k), (T,), (np.ones_like(T),))
        speed = np.broadcast_to(np.abs(theta + k * np.pi), T.shape)
        np.testing.assert_allclose(np.linalg.norm(qdot, axis=-1), speed, rtol=1e-11)
        omega = 2 * jq.multiply(qdot, jq.conjugate(q))  # world frame
        np.testing.assert_allclose(omega[..., 0], 0.0, atol=1e-11)
        np.testing.assert_allclose(omega[..., 1:], np.broadcast_to(w_world, omega[..., 1:].shape), atol=1e-11)
        omega_b = 2 * jq.multiply(jq.conjugate(q), qdot)  # body frame
        np.testing.assert_allclose(omega_b[..., 1:], np.broadcast_to(w_body, omega_b[..., 1:].shape), atol=1e-11)
    # jacfwd agrees with jvp (one pair)
    d = jax.jacfwd(lambda s: jq.slerp(A[0], B[0], s, 2))(0.7)
    np.testing.assert_allclose(np.linalg.norm(d), theta[0] + 2 * np.pi, rtol=1e-12)


def _net_turns(A, B, k, samples=2001):
    """Signed turns of a body-fixed vector about the k = 0 spin axis, from its unwrapped azimuth."""
    ref = np.asarray(jq.angular_velocity(A, B, 0))  # ω for k = 0: 2θ times the axis, turning positively
    ref = ref / np.linalg.norm(ref)
    omega = np.asarray(jq.angular_velocity(A, B, k))
    assert abs(abs(omega @ ref) - np.linalg.norm(omega)) < 1e-9  # every k spins about the same line
    e1 = np.cross(ref, [1.0, 0.0, 0.0])
    e1 = e1 if np.linalg.norm(e1) > 0.3 else np.cross(ref, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(ref, e1)
    v_body = np.asarray(jq.rotate(jq.conjugate(A), e1))  # the body vector that starts at e1 (⊥ axis)
    t = np.linspace(0.0, 1.0, samples)
    v = np.asarray(jq.rotate(jq.slerp(A, B, t, k), jnp.asarray(v_body)))
    assert np.allclose(v @ ref, 0.0, atol=1e-12)  # it stays in the plane ⊥ axis
    az = np.unwrap(np.arctan2(v @ e2, v @ e1))
    return (az[-1] - az[0]) / (2 * np.pi)


def test_net_turns_are_two_theta_over_two_pi_plus_k(x64):
    """L1803: k = +1 adds one full revolution; k = -1 goes the long way; k = 0 is the short way."""
    rng = np.random.default_rng(23)
    for _ in range(4):
        A, B = _unit(rng, 1)[0], _unit(rng, 1)[0]
        theta = np.arccos(abs(A @ B))
        for k in (-2, -1, 0, 1, 2):
            assert _net_turns(A, B, k) == pytest.approx(theta / np.pi + k, abs=1e-9)


def test_k0_agrees_with_scipy_slerp_as_rotations(x64):
    rng = np.random.default_rng(24)
    A, B = _unit(rng, 1000), _unit(rng, 1000)
    # near-antipodal quaternions (nearly the same rotation) and near-180° pairs (A·B ≈ 0)
    A2, B2 = _unit(rng, 200), None
    B2 = -A2 + 1e-4 * rng.normal(size=A2.shape)
    B2 /= np.linalg.norm(B2, axis=-1, keepdims=True)
    A3 = _unit(rng, 200)
    B3 = rng.normal(size=(200, 4))
    B3 -= np.sum(B3 * A3, -1, keepdims=True) * A3  # orthogonal to A3: a half-turn apart ...
    B3 = B3 / np.linalg.norm(B3, axis=-1, keepdims=True) + 1e-3 * A3 * rng.choice([-1, 1], (200, 1))  # ... nearly
    B3 /= np.linalg.norm(B3, axis=-1, keepdims=True)
    A, B = np.concatenate([A, A2, A3]), np.concatenate([B, B2, B3])
    t = rng.uniform(0, 1, len(A))
    ours = jq.to_matrix(jq.slerp(A, B, t))
    r0, r1 = _R(A), _R(B)
    peer = (r0 * Rotation.from_rotvec((r0.inv() * r1).as_rotvec() * t[:, None])).as_matrix()
    np.testing.assert_allclose(ours, peer, atol=1e-11)
    # and the Slerp class itself, key by key, on a subset (it interpolates one key sequence at a time)
    for i in range(0, len(A), 140):
        s = Slerp([0.0, 1.0], Rotation.concatenate([r0[i], r1[i]]))
        np.testing.assert_allclose(ours[i], s([t[i]]).as_matrix()[0], atol=1e-11)


def test_k0_agrees_with_scipy_geometric_slerp_on_the_sphere(x64):
    rng = np.random.default_rng(25)
    for _ in range(20):
        A, B = _unit(rng, 1)[0], _unit(rng, 1)[0]
        B = B if A @ B >= 0 else -B  # geometric_slerp has no hemisphere rule: give it B on A's side
        t = np.linspace(0, 1, 9)
        np.testing.assert_allclose(jq.slerp(A, B, t), geometric_slerp(A, B, t), atol=1e-13)
    # exact antipodes: no great circle is preferred; ours flips -A to A and stays there
    np.testing.assert_allclose(jq.slerp(A, -A, t), np.broadcast_to(A, (len(t), 4)), atol=1e-15)


def test_slerp_equals_exponential_and_power_forms(x64):
    """Slerp(A, B, k; t) = A exp(t(θ + kπ)û) (the chapter's exercise) and, for k = 0, A (A* B)^t."""
    rng = np.random.default_rng(26)
    A, B = _unit(rng, 2000), _unit(rng, 2000)
    t = rng.uniform(-0.5, 1.5, 2000)
    k = rng.integers(-3, 4, 2000)
    np.testing.assert_allclose(jq.slerp(A, B, t, k), jq.slerp_exp(A, B, t, k), atol=1e-12)
    Bp = np.where(np.sum(A * B, -1, keepdims=True) < 0, -B, B)
    np.testing.assert_allclose(
        jq.slerp(A, B, t), jq.multiply(A, jq.power(jq.multiply(jq.conjugate(A), Bp), t)), atol=1e-13
    )


def test_hemisphere_flip(dtype):
    """L1805: B and -B are the same orientation, so they give the same path (bit for bit)."""
    rng = np.random.default_rng(27)
    A, B = jnp.asarray(_unit(rng, 300), dtype), jnp.asarray(_unit(rng, 300), dtype)
    t = jnp.asarray(rng.uniform(0, 1, 300), dtype)
    for k in (-1, 0, 2):
        np.testing.assert_array_equal(jq.slerp(A, B, t, k), jq.slerp(A, -B, t, k))
    # the 3-D angle turned for k = 0 is the shorter one, at most π
    ang = jq.rotation_angle(jq.multiply(jq.conjugate(A), jq.slerp(A, B, 1.0)))
    assert float(jnp.max(ang)) <= np.pi + 1e-6


def test_half_turn_apart_still_spins(x64):
    """L1805: 180° apart (A·B = 0) all paths are equally long, yet the keys define a spin axis."""
    A = np.array([1.0, 0.0, 0.0, 0.0])
    B = np.array([0.0, 0.0, 0.6, 0.8])  # a half-turn about (0, 0.6, 0.8)
    t = np.linspace(0, 1, 5)
    for k in (-1, 0, 1, 2):
        q = jq.slerp(A, B, t, k)
        np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15)
        np.testing.assert_array_equal(q[-1], (-1.0) ** k * B)
        np.testing.assert_allclose(jq.angular_velocity(A, B, k), 2 * (np.pi / 2 + k * np.pi) * B[1:], atol=1e-14)
        assert _net_turns(A, B, k) == pytest.approx(0.5 + k, abs=1e-9)
    # -B is the same orientation but, at exactly A·B = 0, the opposite axis (no hemisphere to prefer)
    np.testing.assert_allclose(jq.angular_velocity(A, -B), -jq.angular_velocity(A, B), atol=1e-15)


def test_degenerate_keys_give_a_constant_path_with_finite_gradients(dtype):
    """q1 = ±q0 (also rescaled): the constant path q0/|q0| for every k, ω = 0, finite gradients."""
    rng = np.random.default_rng(28)
    A = jnp.asarray(_unit(rng, 1)[0], dtype)
    t = jnp.linspace(-0.5, 1.5, 9, dtype=dtype)
    eps = float(jnp.finfo(dtype).eps)
    loss = lambda a, b, s, k: jnp.sum(quat.slerp(a, b, s, k) * jnp.arange(1.0, 5.0, dtype=dtype))
    grads = jax.jit(jax.grad(loss, argnums=(0, 1, 2)))
    for B in (A, -A, 2.5 * A, -0.1 * A):
        for k in (-2, 0, 1, 3):
            q = jq.slerp(A, B, t, k)
            np.testing.assert_allclose(q, jnp.broadcast_to(jq.normalize(A), q.shape), atol=4 * eps)
            np.testing.assert_allclose(jq.angular_velocity(A, B, k), jnp.zeros(3, dtype), atol=4 * eps)
            for g in grads(A, B, jnp.asarray(0.3, dtype), k):
                assert np.all(np.isfinite(np.asarray(g)))



def test_degenerate_k0_gradients_are_the_true_ones(x64):
    """For k = 0 the path is smooth through A = B: derivatives there match finite differences."""
    rng = np.random.default_rng(29)
    A = jnp.asarray(_unit(rng, 1)[0])
    check_grads(jax.jit(lambda a, b: quat.slerp(a, b, 0.3)), (A, A), order=1, modes=["rev"], eps=1e-6)
    # second order too (the even functions of θ are evaluated from θ²)
    wts = jnp.array([0.3, -1.1, 0.7, 2.0])
    _check_second_derivatives(lambda b: jnp.sum(quat.slerp(A, b, 0.3) * wts), A, h=1e-4)
    # d/dB at B = A is t times the projection orthogonal to A (a first-order rotation of B)
    J = jax.jacobian(lambda b: jq.slerp(A, b, 0.3))(A)
    np.testing.assert_allclose(J, 0.3 * (np.eye(4) - np.outer(A, A)), atol=1e-12)


def test_spins_are_kept_down_to_rounding_level_unlike_quatspin_c(x64):
    """Pin the degenerate rule: spins vanish only for sin θ <= 8 eps; quatspin.c drops them below θ ≈ 1.4e-3."""
    A = np.array([1.0, 0.0, 0.0, 0.0])
    eps = np.finfo(np.float64).eps
    for theta in (1e-4, 1e-8, 12 * eps):
        B = np.array([np.cos(theta), 0.0, np.sin(theta), 0.0])
        q = np.asarray(jq.slerp(A, B, 0.5, 1))  # halfway through one extra spin: half a turn away on S³
        np.testing.assert_allclose(q, [np.cos(0.5 * (theta + np.pi)), 0, np.sin(0.5 * (theta + np.pi)), 0], atol=1e-15)
        c = _quatspin_c(0.5, A, B, 1)
        if theta < 1.4e-3:  # the C code interpolates linearly without spins (and does not renormalise)
            np.testing.assert_allclose(c, 0.5 * (A + B), atol=1e-15)
    for theta in (4 * eps, 0.0):  # sin θ <= 8 eps: no axis in the data, no spins
        B = np.array([np.cos(theta), 0.0, np.sin(theta), 0.0])
        np.testing.assert_allclose(jq.slerp(A, B, 0.5, 1), A, atol=1e-15)
    # the C code's drop is a jump of the path; ours stays continuous until rounding level
    lo, hi = 1.414e-3, 1.4143e-3  # 1 - cos θ = 1e-6 at θ = 1.41421e-3
    B_hi, B_lo = np.array([np.cos(hi), 0, np.sin(hi), 0]), np.array([np.cos(lo), 0, np.sin(lo), 0])
    jump_c = np.linalg.norm(_quatspin_c(0.5, A, B_hi, 1) - _quatspin_c(0.5, A, B_lo, 1))
    jump_ours = np.linalg.norm(jq.slerp(A, B_hi, 0.5, 1) - jq.slerp(A, B_lo, 0.5, 1))
    assert jump_c > 1.0 and jump_ours < 1e-6


def test_float32_error_envelope_for_small_angles_with_spins():
    """Our float32 error stays at a few ulps for every θ; the gem's formula in float32 grows like eps/θ.

    Reference: the two-term formula in float64 on the same float32 inputs (its own error, about
    eps64/θ <= 2e-11 here, is negligible). The negative control runs the same measurement on the
    gem's formula evaluated in float32 (with an accurate θ) and must see the 1/θ growth.
    """
    rng = np.random.default_rng(30)
    ulp = np.finfo(np.float32).eps
    for theta in (1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0):
        A, B = _pair_at_angle(rng, 2000, theta)
        A32, B32 = A.astype(np.float32), B.astype(np.float32)
        t = rng.uniform(0, 1, 2000).astype(np.float32)
        for k in (1, 3):
            ref = _ref_spin_slerp(A32, B32, t.astype(np.float64), np.full(2000, k))
            ours = np.asarray(jq.slerp(A32, B32, t, k), np.float64)
            err = np.max(np.linalg.norm(ours - ref, axis=-1)) / ulp
            assert err < 4 + 2 * k, (theta, k, err)
            assert np.max(np.abs(np.linalg.norm(ours, axis=-1) - 1)) < 4 * ulp
            # negative control: the gem's formula in float32, θ from the same accurate half-angle form
            a, b = jnp.asarray(A32), jnp.asarray(B32)
            th = 2 * jnp.arctan2(jnp.linalg.norm(b - a, axis=-1), jnp.linalg.norm(b + a, axis=-1))[:, None]
            phi = th + k * np.float32(np.pi)
            tt = jnp.asarray(t)[:, None]
            book = np.asarray((jnp.sin(th - tt * phi) * a + jnp.sin(tt * phi) * b) / jnp.sin(th), np.float64)
            err_book = np.max(np.linalg.norm(book - ref, axis=-1)) / ulp
            if theta <= 1e-3:
                assert err_book > 0.05 / theta, (theta, k, err_book)  # ∝ 1/θ: ~100 ulps at θ = 1e-3


def test_non_unit_inputs_are_normalised_and_zero_raises(x64):
    rng = np.random.default_rng(31)
    A, B = _unit(rng, 50), _unit(rng, 50)
    t = rng.uniform(0, 1, 50)
    for k in (0, 2):
        np.testing.assert_allclose(quat.slerp(3 * A, 0.2 * B, t, k), quat.slerp(A, B, t, k), atol=1e-13)
    with pytest.raises(ValueError, match="nonzero"):
        quat.slerp(jnp.zeros(4), B[0], 0.5)
    with pytest.raises(ValueError, match="nonzero"):
        quat.slerp(A[0], np.zeros((2, 4)), 0.5)
    # under jit values are not checked: the zero quaternion gives NaN, as documented
    assert np.all(np.isnan(np.asarray(jax.jit(quat.slerp)(jnp.zeros(4), B[0], 0.5))))
    # NaN propagates
    assert np.all(np.isnan(np.asarray(quat.slerp(A[0], B[0], np.nan))))


def test_float32_keys_far_from_unit_norm_stay_accurate():
    """Keys of norms 0.1-10 (normalised inside): still a few ulps from the exact path of the data."""
    rng = np.random.default_rng(36)
    n = 4000
    q0 = (_unit(rng, n) * rng.uniform(0.1, 10, (n, 1))).astype(np.float32)
    q1 = (_unit(rng, n) * rng.uniform(0.1, 10, (n, 1))).astype(np.float32)
    t = rng.uniform(0, 1, n).astype(np.float32)
    for k in (0, 1, 3):
        ref = _ref_spin_slerp(q0, q1, t.astype(np.float64), np.full(n, k))
        err = np.max(np.linalg.norm(np.asarray(jq.slerp(q0, q1, t, k), np.float64) - ref, axis=-1))
        assert err < 12 * np.finfo(np.float32).eps, (k, err)


def test_spins_must_be_integers():
    a, b = jnp.asarray(A_GOLD, jnp.float32), jnp.asarray(B_GOLD, jnp.float32)
    with pytest.raises(ValueError, match="spins"):
        quat.slerp(a, b, 0.5, 1.5)
    with pytest.raises(ValueError, match="spins"):
        quat.slerp(a, b, 0.5, np.array([0, 0.5]))
    with pytest.raises(ValueError, match="spins"):
        jax.jit(quat.slerp)(a, b, 0.5, 2.0)  # a float dtype under jit
    np.testing.assert_array_equal(quat.slerp(a, b, 0.5, 2.0), quat.slerp(a, b, 0.5, 2))  # integral float: fine
    np.testing.assert_array_equal(jax.jit(quat.slerp)(a, b, 0.5, 2), quat.slerp(a, b, 0.5, 2))
    with pytest.raises(ValueError, match="frame"):
        quat.angular_velocity(a, b, 1, frame="inertial")


def test_broadcasting_rules(x64):
    rng = np.random.default_rng(32)
    A, B = _unit(rng, 3), _unit(rng, 3)
    ts = np.linspace(0, 1, 7)
    shape = lambda *args: jax.eval_shape(quat.slerp, *args).shape  # traced abstractly: no compilation
    assert shape(A[0], B[0], ts) == (7, 4)
    assert shape(A, B, 0.5) == (3, 4)
    assert shape(A[:, None], B[None, :], 0.5) == (3, 3, 4)  # all pairs
    assert jax.eval_shape(quat.angular_velocity, A, B[0], np.array([-1, 0, 1])).shape == (3, 3)
    path = jq.slerp(A, B, ts[:, None], 2)  # T samples along each of N pairs
    assert path.shape == (7, 3, 4)
    for i in range(3):
        np.testing.assert_allclose(path[:, i], jq.slerp(A[i], B[i], ts, 2), atol=1e-15)
    ks = np.array([-1, 0, 1])
    both = jq.slerp(A[0], B[0], 0.3, ks)  # one array of spins
    assert both.shape == (3, 4)
    for j, k in enumerate(ks):
        np.testing.assert_allclose(both[j], jq.slerp(A[0], B[0], 0.3, int(k)), atol=1e-15)
    with pytest.raises(ValueError, match="broadcast"):
        quat.slerp(A, B[:2], 0.5)
    with pytest.raises(ValueError, match="broadcast"):
        quat.slerp(A, B, ts)  # (3,) pairs against (7,) samples: needs ts[:, None]
    with pytest.raises(ValueError, match="broadcast"):
        jq.slerp(A, B, ts)  # shapes are checked under jit too
    with pytest.raises(ValueError, match=r"\(\.\.\., 4\)"):
        quat.slerp(A[:, :3], B, 0.5)


def test_slerp_dtypes_jit_vmap(dtype):
    rng = np.random.default_rng(33)
    A, B = jnp.asarray(_unit(rng, 16), dtype), jnp.asarray(_unit(rng, 16), dtype)
    t = jnp.asarray(rng.uniform(0, 1, 16), dtype)
    k = jnp.asarray(rng.integers(-2, 3, 16))
    q = quat.slerp(A, B, t, k) if dtype == jnp.float32 else jq.slerp(A, B, t, k)  # eager once (float32)
    assert q.dtype == dtype
    assert jq.slerp(A, B, 0.5, 1).dtype == dtype  # a Python float t does not promote
    tol = 8 * float(jnp.finfo(dtype).eps)
    family = lambda a, b, s, kk: (quat.slerp(a, b, s, kk), quat.slerp_exp(a, b, s, kk), quat.angular_velocity(a, b, kk))
    batched = jax.jit(family)(A, B, t, k)
    per_example = jax.jit(jax.vmap(family))(A, B, t, k)
    np.testing.assert_allclose(batched[0], q, atol=tol)
    for x, y in zip(per_example, batched):
        assert x.dtype == dtype
        np.testing.assert_allclose(x, y, atol=tol)
    # vmap over t only, one pair: the path
    path = jax.jit(jax.vmap(quat.slerp, in_axes=(None, None, 0, None)))(A[0], B[0], t, 1)
    np.testing.assert_allclose(path, jq.slerp(A[0], B[0], t, 1), atol=tol)


def test_slerp_gradients(x64):
    """check_grads in q0, q1 and t for k = -1, 0, 2 at once (a batch of pairs), both sides of t = 1/2."""
    rng = np.random.default_rng(34)
    A, B = jnp.asarray(_unit(rng, 3)), jnp.asarray(_unit(rng, 3))
    ks = jnp.array([-1, 0, 2])
    def family(a, b, s):
        return quat.slerp(a, b, s, ks), quat.slerp_exp(a, b, 1.0 - s, ks), quat.angular_velocity(a, b, ks)

    # reverse mode here; forward mode (jax.jvp) is checked against the closed-form speed and ω above
    check_grads(jax.jit(family), (A, B, jnp.array([0.3, 0.7, 1.2])), order=1, modes=["rev"])
    wts = jnp.array([0.3, -1.1, 0.7, 2.0])
    x = jnp.concatenate([A[2], B[2], jnp.array([0.7])])
    _check_second_derivatives(lambda y: jnp.sum(quat.slerp(y[:4], y[4:8], y[8], 2) * wts), x, h=1e-4)


def test_extrapolation_follows_the_same_great_circle(x64):
    rng = np.random.default_rng(35)
    A, B = _unit(rng, 20), _unit(rng, 20)
    Bp = np.where(np.sum(A * B, -1, keepdims=True) < 0, -B, B)
    r = jq.multiply(jq.conjugate(A), Bp)  # A* B'
    np.testing.assert_allclose(jq.slerp(A, B, 2.0), jq.multiply(A, jq.multiply(r, r)), atol=1e-14)
    np.testing.assert_allclose(jq.slerp(A, B, -1.0), jq.multiply(A, jq.conjugate(r)), atol=1e-14)


# ==========================================================================================================
# Families of cases from peer libraries' test suites (scipy.spatial.transform, transforms3d, pyquaternion,
# numpy-quaternion), translated to our conventions


def test_log_of_negative_real_quaternions_is_a_logarithm(dtype):
    """log(w, 0) for w < 0 has a vector part of length π (any axis; the module takes x), so exp∘log = id,
    q¹ = q and q⁻¹ is the inverse; previously it was (log|w|, 0), the logarithm of |w|."""
    tol = 1e-12 if dtype == jnp.float64 else 2e-6
    for w in (-4.0, -1.0, -1e-3, -2.5e5):
        q = jnp.array([w, 0.0, 0.0, 0.0], dtype)
        L = np.asarray(jq.log(q), np.float64)
        assert np.linalg.norm(L[1:]) == pytest.approx(np.pi, rel=tol), f"log({w}) has no vector part of length π"
        assert L[0] == pytest.approx(np.log(-w), rel=tol, abs=tol)
        np.testing.assert_allclose(jq.exp(jq.log(q)), q, rtol=tol, atol=tol * abs(w))
        np.testing.assert_allclose(jq.power(q, 1.0), q, rtol=tol, atol=tol * abs(w))
        np.testing.assert_allclose(jq.power(q, -1.0), jq.inverse(q), rtol=tol, atol=tol / abs(w))
        np.testing.assert_allclose(jq.power(q, 2.0), jq.multiply(q, q), rtol=tol, atol=tol * w * w)
        h = jq.power(q, 0.5)  # a square root of a negative real: a pure quaternion
        np.testing.assert_allclose(jq.multiply(h, h), q, rtol=tol, atol=tol * abs(w))
    # log(-1) is a pure quaternion of length π: -1 is the rotation by 2π, exp(π n) = -1 for every unit n
    np.testing.assert_allclose(np.linalg.norm(np.asarray(jq.log(jnp.array([-1.0, 0, 0, 0], dtype)))), np.pi, rtol=tol)
    # approaching the negative real axis, the vector part's length tends to π (the branch cut is in the axis only)
    for eps in (1e-3, 1e-6):
        near = jnp.array([-1.0, eps, 0.0, 0.0], dtype)
        assert np.linalg.norm(np.asarray(jq.log(near))[1:]) == pytest.approx(np.pi, abs=2 * eps)
    g = jax.grad(lambda x: jnp.sum(quat.log(x) * jnp.arange(1.0, 5.0, dtype=dtype)))(jnp.array([-4.0, 0, 0, 0], dtype))
    assert np.all(np.isfinite(np.asarray(g)))


# scales at which |q|² over- or underflows: near-max and subnormal doubles, 1e±154 and beyond, 2^±600
_SCALES64 = [2.0**600, 1e154, 1e160, 1e300, 1.5e308, 2.0**-600, 1e-154, 1e-160, 1e-300, 2.0**-1060]
_SCALES32 = [1e19, 1e20, 3e37, 1e-19, 1e-20, 1e-30, 2.0**-140]


def _scaled_back(x, c):
    """The stored array ``x`` (a scaled quaternion) times an exact power of two near 1/c: its direction, exactly."""
    e = -int(np.round(np.log2(c)))
    return np.ldexp(np.asarray(x, np.float64), e)


@pytest.mark.parametrize("dtype_name", ["float32", "float64"])
def test_extreme_magnitudes_scale_before_squaring(dtype_name):
    """normalize, norm, to_matrix, log, rotation_angle, to_axis_angle, from_axis_angle, inverse, power, slerp,
    slerp_exp and angular_velocity at |q| where |q|² is not representable: they must act on the direction
    (scale-invariant functions) or give the true value (norm, log); previously inf, 0, identity or NaN."""
    dt = jnp.float64 if dtype_name == "float64" else jnp.float32
    scales = _SCALES64 if dt == jnp.float64 else _SCALES32
    tol = 1e-13 if dt == jnp.float64 else 3e-6
    rng = np.random.default_rng(40)
    u0, u1 = _unit(rng, 2)
    with jax.enable_x64(dt == jnp.float64):
        t = jnp.array([0.0, 0.3, 0.75, 1.0], dt)
        base = np.asarray(jq.slerp(jnp.asarray(u0, dt), jnp.asarray(u1, dt), t, 1), np.float64)
        for c in scales:
            q = jnp.asarray(u0 * c, dt)  # the stored key; for subnormals it has fewer digits
            d = _scaled_back(q, c)
            d /= np.linalg.norm(d)  # its exact direction, computed in float64 at a harmless scale
            sub = c < float(jnp.finfo(dt).tiny)
            tq = 1e-3 if sub else tol  # a subnormal key keeps only a few digits: compare with its own direction
            msg = f"{dtype_name}, |q| = {c:.3g}"
            np.testing.assert_allclose(jq.normalize(q), d, atol=tq, err_msg=msg)
            log_norm = np.log(np.linalg.norm(_scaled_back(q, c))) + np.log(2.0) * np.round(np.log2(c))  # log|q|
            if not sub:  # a subnormal norm is not representable once XLA flushes subnormal results to zero
                assert np.log(float(jq.norm(q))) == pytest.approx(log_norm, abs=tq), msg
            np.testing.assert_allclose(jq.to_matrix(q), _R(d).as_matrix(), atol=tq, err_msg=msg)
            L = np.asarray(jq.log(q), np.float64)
            np.testing.assert_allclose(L[1:], np.asarray(jq.log(jnp.asarray(d, dt)), np.float64)[1:], atol=tq, err_msg=msg)
            assert L[0] == pytest.approx(log_norm, rel=tq), msg
            assert float(jq.rotation_angle(q)) == pytest.approx(2 * np.arctan2(np.linalg.norm(d[1:]), abs(d[0])), abs=tq), msg
            ax, ang = jq.to_axis_angle(q)
            np.testing.assert_allclose(np.asarray(ax) * float(ang), np.asarray(jq.to_axis_angle(jnp.asarray(d, dt))[0]) * float(jq.to_axis_angle(jnp.asarray(d, dt))[1]), atol=tq, err_msg=msg)
            axis = jnp.asarray(np.array([0.3, -0.5, 0.8]) * c, dt)
            np.testing.assert_allclose(jq.from_axis_angle(axis, 1.2), jq.from_axis_angle(jnp.asarray([0.3, -0.5, 0.8], dt), 1.2), atol=tq, err_msg=msg)
            # inverse where the true value is representable; q ⊗ q⁻¹ = 1 in any case where both are finite
            inv = np.asarray(jq.inverse(q), np.float64)
            if 1e3 * float(jnp.finfo(dt).tiny) < 1 / c < 1e-3 * float(jnp.finfo(dt).max):
                np.testing.assert_allclose(inv * c, d * np.array([1, -1, -1, -1]), rtol=tol, atol=tol, err_msg=msg)
            # powers of a huge or tiny rotation quaternion: the same rotation's powers, scaled by |q|^t
            p = np.asarray(jq.power(q, 1.0), np.float64)
            if not sub:  # |q|¹ itself would be subnormal, flushed to zero by XLA
                np.testing.assert_allclose(_scaled_back(p, c) / np.linalg.norm(_scaled_back(p, c)), d, atol=tq, err_msg=msg)
            # the slerp family normalises its keys: a key of any magnitude is accepted and gives the same path
            if not sub:
                for a_, b_ in ((q, jnp.asarray(u1, dt)), (jnp.asarray(u0, dt), jnp.asarray(u1 * c, dt)), (q, jnp.asarray(u1 * c, dt))):
                    np.testing.assert_allclose(jq.slerp(a_, b_, t, 1), base, atol=8 * tol, err_msg=msg)
                    np.testing.assert_allclose(jq.slerp_exp(a_, b_, t, 1), base, atol=1e3 * tol, err_msg=msg)
                    np.testing.assert_allclose(jq.angular_velocity(a_, b_, 1), jq.angular_velocity(jnp.asarray(u0, dt), jnp.asarray(u1, dt), 1), atol=1e2 * tol, err_msg=msg)
            # eagerly, a subnormal key is a valid (nonzero) key, not refused
            quat.slerp(q, jnp.asarray(u1, dt), 0.5)


def _nearest_rotation(M):
    """The rotation nearest M in the Frobenius norm (det M > 0): U Vᵀ from the SVD, in float64."""
    U, _, Vt = np.linalg.svd(np.asarray(M, np.float64))
    D = np.ones(U.shape[:-1])
    D[..., -1] = np.sign(np.linalg.det(U @ Vt))
    return (U * D[..., None, :]) @ Vt


def test_from_matrix_projects_onto_the_nearest_rotation(x64):
    """Scaled, slightly non-orthogonal, noisy and sheared matrices give the quaternion of the nearest rotation,
    as scipy's from_matrix does (its SVD projection); before, 0.5 R(90°) came back as a 67.4° rotation."""
    rng = np.random.default_rng(41)
    R = _R(_unit(rng, 60)).as_matrix()
    cases = {
        "scaled": R * rng.choice([0.5, 3.0, 1e-6, 1e6, 1e-200, 1e200], 60)[:, None, None],
        "slightly non-orthogonal": R + 1e-7 * rng.normal(size=R.shape),
        "noisy": R + 0.15 * rng.normal(size=R.shape),
        "sheared": R @ (np.eye(3) + np.triu(rng.uniform(-0.8, 0.8, (60, 3, 3)), 1)),
        "anisotropic": R * rng.uniform(0.2, 5.0, (60, 1, 3)),
    }
    for name, M in cases.items():
        q = np.asarray(jq.from_matrix(jnp.asarray(M)))
        assert np.all(q[:, 0] >= 0) and np.allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15), name
        scaled = M / np.max(np.abs(M), axis=(-2, -1), keepdims=True)  # scipy squares entries: feed it a safe scale
        want = Rotation.from_matrix(scaled).as_matrix()
        np.testing.assert_allclose(jq.to_matrix(q), want, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(jq.to_matrix(q), _nearest_rotation(M), atol=1e-12, err_msg=name)
    # the reviewer's case: half a rotation by 90° about z is the rotation by 90°
    M = 0.5 * Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix()
    assert float(jq.rotation_angle(jq.from_matrix(M))) == pytest.approx(np.pi / 2, abs=1e-15)
    # float32: the same projections to float32 accuracy
    for name, M in cases.items():
        if name == "scaled":
            M = M[np.abs(np.log10(np.max(np.abs(M), axis=(1, 2)))) < 30]
        q32 = jq.from_matrix(jnp.asarray(M, jnp.float32))
        assert q32.dtype == jnp.float32
        np.testing.assert_allclose(np.asarray(jq.to_matrix(q32), np.float64), _nearest_rotation(M), atol=2e-5, err_msg=name)
    # gradients of the projection are finite and right (check_grads) at a non-orthogonal matrix and at a rotation
    check_grads(jax.jit(quat.from_matrix), (jnp.asarray(cases["noisy"][:3]),), order=1, modes=["rev"])
    check_grads(jax.jit(quat.from_matrix), (jnp.asarray(R[:3]),), order=1, modes=["rev"])


def test_from_matrix_refuses_reflections_and_singular_matrices(x64):
    """det <= 0 has no rotation to project onto sensibly (scipy raises too): ValueError eagerly; under jit the
    documented result is the quaternion of the nearest rotation."""
    R = Rotation.from_rotvec([0.3, -0.2, 0.9]).as_matrix()
    for bad in (-R, R @ np.diag([1.0, 1.0, -1.0]), np.zeros((3, 3)), 1e-200 * R @ np.diag([-1.0, 1.0, 1.0])):
        with pytest.raises(ValueError, match="determinant"):
            quat.from_matrix(jnp.asarray(bad))
    F = R @ np.diag([3.0, 2.0, -1.0])  # distinct singular values: the nearest rotation (R) is unique
    np.testing.assert_allclose(jq.to_matrix(jq.from_matrix(jnp.asarray(F))), _nearest_rotation(F), atol=1e-12)


def test_from_axis_angle_with_a_zero_axis_raises(dtype):
    """A zero axis defines no rotation: ValueError eagerly (it used to return [0.8776, nan, nan, nan]); under
    jit the result is NaN in all four components, as documented, so it cannot pass for a rotation."""
    with pytest.raises(ValueError, match="axis"):
        quat.from_axis_angle(jnp.zeros(3, dtype), 1.0)
    with pytest.raises(ValueError, match="axis"):
        quat.from_axis_angle(jnp.array([[1.0, 0, 0], [0, 0, 0]], dtype), jnp.array([0.5, 0.5], dtype))
    out = np.asarray(jq.from_axis_angle(jnp.zeros(3, dtype), 1.0))
    assert np.all(np.isnan(out))
    # a tiny but nonzero axis is fine (it is normalised without squaring underflow)
    tiny = jnp.asarray([0.0, 0.0, 1e-30 if dtype == jnp.float32 else 1e-300], dtype)
    np.testing.assert_allclose(jq.from_axis_angle(tiny, 1.0), [np.cos(0.5), 0, 0, np.sin(0.5)], atol=1e-6)
