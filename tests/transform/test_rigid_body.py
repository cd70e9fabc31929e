"""Tests for gems.transform.rigid_body (GG III.8, Appendix B: rigid-body motion with quaternions)."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import jax.flatten_util
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from gems.transform import quaternion as quat
from gems.transform import rigid_body as rb

I_TRI = np.diag([1.0, 2.0, 3.0])  # three distinct principal moments (I1 < I2 < I3)

# Compiling a scan costs ~1 s on the CI machine and running it ~1 ms, so the tests share a few compiled
# runners: h, the state and the inertia are traced arguments; n_steps and the method are static.
SIM = jax.jit(rb.simulate, static_argnames=("n_steps", "method", "save_every", "torque"))
N_TRAJ = 6000  # the common trajectory length


def _step(method):
    if method == "rk4":
        return lambda s, h, I: rb.rk4_step(s, h, 1.0, I)
    return lambda s, h, I: rb.splitting_step(s, h, 1.0, I, order=2 if method == "split2" else 4)


@functools.partial(jax.jit, static_argnames="method")
def _run(s0, h, n, I, method):
    """n steps (n traced) of a torque-free unit-mass body; returns (final state, max |E(t) − E(0)|)."""
    step = _step(method)
    E0 = rb.rotational_energy(s0, I)

    def body(_, carry):
        s, m = carry
        s = step(s, h, I)
        return s, jnp.maximum(m, jnp.abs(rb.rotational_energy(s, I) - E0))

    return jax.lax.fori_loop(0, n, body, (s0, jnp.zeros_like(E0)))


def _state(omega_world, q0=(1.0, 0.0, 0.0, 0.0), inertia=I_TRI, mass=1.0, v0=(0.0, 0.0, 0.0)):
    return rb.initial_state(jnp.zeros(3), jnp.asarray(q0), jnp.asarray(v0), jnp.asarray(omega_world), mass, inertia)


def _random_body(seed):
    """A random rotation, random principal moments obeying the triangle inequality, a random ω."""
    rng = np.random.default_rng(seed)
    m = rng.uniform(0.5, 2.0, 3)
    m[2] = rng.uniform(abs(m[0] - m[1]) + 0.1, m[0] + m[1])  # a physically realisable body
    q0 = rng.normal(size=4)
    q0 /= np.linalg.norm(q0)
    return np.diag(m), q0, rng.normal(size=3)


# ----------------------------------------------------------------------------------------------------------
# The ODE itself


def test_q_derivative_is_barr_formula_and_gives_R_dot_equal_omega_cross_R(x64):
    """q' = ½(0, ω)⊗q equals Barr's ½(−ω·r, sω + ω×r), and d/dt R(q) = [ω]× R (central differences)."""
    for seed in range(5):
        I, q0, w = _random_body(seed)
        s = _state(w, q0, I)
        d = rb.state_derivative(s, 1.0, I)
        omega = rb.angular_velocity(s, I)
        np.testing.assert_allclose(omega, w, rtol=1e-12, atol=1e-12)  # L(0) = I_world ω0 inverts back
        sc, r = q0[0], q0[1:]
        barr = 0.5 * np.concatenate([[-np.dot(w, r)], sc * w + np.cross(w, r)])
        np.testing.assert_allclose(d.q, barr, rtol=1e-12, atol=1e-14)
        assert abs(float(jnp.dot(d.q, s.q))) < 1e-14  # tangent to S³: the exact flow keeps |q| = 1
        eps = 1e-6
        Rp = np.asarray(quat.to_matrix(s.q + eps * d.q))
        Rm = np.asarray(quat.to_matrix(s.q - eps * d.q))
        Rdot = (Rp - Rm) / (2 * eps)
        wx = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        np.testing.assert_allclose(Rdot, wx @ np.asarray(quat.to_matrix(s.q)), atol=1e-8)


def test_inertia_world_is_R_I_Rt_and_its_inverse(x64):
    I, q0, _ = _random_body(7)
    R = Rotation.from_quat(q0, scalar_first=True).as_matrix()
    Iw = np.asarray(rb.inertia_world(I, R))
    brute = np.einsum("ik,jl,kl->ij", R, R, I)  # (I_world)_ij = Σ_kl R_ik R_jl (I_body)_kl
    np.testing.assert_allclose(Iw, brute, rtol=1e-13)
    np.testing.assert_allclose(np.asarray(rb.inertia_world_inv(I, R)) @ Iw, np.eye(3), atol=1e-13)
    np.testing.assert_allclose(np.linalg.eigvalsh(Iw), np.sort(np.diag(I)), rtol=1e-12)  # rotation invariant
    # The book's printed contraction Σ_k Σ_j R_ik R_jj I_kj (repeated j) is a different, wrong tensor.
    printed = np.einsum("ik,jj,kj->ij", R, R, I)
    assert not np.allclose(printed, Iw, atol=1e-3)


def test_euler_rhs_matches_world_frame_equations(x64):
    """Body-frame Euler equations ⇔ L' = T with ω = I_world⁻¹ L: Ω' from both must agree."""
    for seed in range(4):
        I, q0, w = _random_body(seed)
        rng = np.random.default_rng(100 + seed)
        T = rng.normal(size=3)
        s = _state(w, q0, I)
        R = np.asarray(quat.to_matrix(s.q))

        def omega_body(y):
            return rb.angular_velocity(y, I, frame="body")

        d = rb.state_derivative(s, 1.0, I, torque=jnp.asarray(T))
        _, dOmega = jax.jvp(omega_body, (s,), (d,))  # chain rule through q and L
        np.testing.assert_allclose(dOmega, rb.euler_rhs(omega_body(s), I, R.T @ T), rtol=1e-10, atol=1e-12)
    # Principal-axis form, written out: I1 Ω1' = (I2 − I3) Ω2 Ω3.
    Om = np.array([0.3, -1.1, 0.7])
    I1, I2, I3 = np.diag(I_TRI)
    expect = [(I2 - I3) * Om[1] * Om[2] / I1, (I3 - I1) * Om[2] * Om[0] / I2, (I1 - I2) * Om[0] * Om[1] / I3]
    np.testing.assert_allclose(rb.euler_rhs(Om, I_TRI), expect, rtol=1e-13)


def test_rk4_agrees_with_scipy_dop853_on_a_torqued_body(x64):
    """Independent reference: scipy's DOP853 on the same 13-dimensional ODE, with a state-dependent torque."""
    I, q0, w = _random_body(3)
    M = 2.5
    F = np.array([0.0, 0.0, -9.81 * M])
    k_drag = 0.3

    def torque(t, y):  # a damping torque plus a time-dependent drive
        return -k_drag * rb.angular_velocity(y, I) + jnp.array([jnp.sin(t), 0.0, 0.0])

    s0 = rb.initial_state(jnp.zeros(3), q0, jnp.array([1.0, 0.0, 2.0]), w, M, I)

    @jax.jit
    def rhs(t, y):
        st = rb.RigidBodyState(y[:3], y[3:7], y[7:10], y[10:])
        return jnp.concatenate(rb.state_derivative(st, M, I, F, torque(t, st)))

    y0 = np.concatenate([np.asarray(a) for a in s0])
    sol = solve_ivp(lambda t, y: np.asarray(rhs(t, y)), (0.0, 2.0), y0, method="DOP853", rtol=1e-12, atol=1e-12)
    ref = sol.y[:, -1]
    traj = rb.simulate(s0, 2.0 / 400, 400, M, I, force=F, torque=torque)
    last = np.concatenate([np.asarray(a[-1]) for a in traj])
    ref[3:7] /= np.linalg.norm(ref[3:7])
    np.testing.assert_allclose(last, ref, atol=1e-8)


# ----------------------------------------------------------------------------------------------------------
# Conservation laws and orders of accuracy


@pytest.mark.parametrize("method, order", [("rk4", 4), ("split2", 2), ("split4", 4)])
def test_energy_error_has_the_right_order(x64, method, order):
    """Halving h divides the maximal energy error over [0, 10] by 2^order (observed order ≥ order − 0.3).

    The splittings must show their order exactly (±0.3); RK4's energy error may converge faster than its
    global error (it does for some bodies), so only the lower bound is asserted for it, and its global
    order is pinned at 4 by the next test.
    """
    I, q0, w = _random_body(11)
    s0 = _state(w, q0, I)
    errs = []
    for n in (200, 400, 800):
        last, err = _run(s0, 10.0 / n, n, I, method)
        errs.append(float(err))
        # Torque-free: world L is constant (RK4: L' = 0 exactly; splitting: L is never written).
        np.testing.assert_array_equal(np.asarray(last.L), np.asarray(s0.L))
    observed = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(observed > order - 0.3), (method, errs, observed)
    if method != "rk4":
        assert np.all(observed < order + 0.3), (method, errs, observed)
    assert errs[-1] < {"rk4": 1e-8, "split2": 1e-4, "split4": 1e-8}[method]


def test_global_attitude_error_is_fourth_order_for_rk4(x64):
    I, q0, w = _random_body(5)
    s0 = _state(w, q0, I)
    ref = _run(s0, 5.0 / 6400, 6400, I, "split4")[0].q
    errs = []
    for n in (100, 200, 400):
        q = _run(s0, 5.0 / n, n, I, "rk4")[0].q
        errs.append(float(quat.rotation_angle(quat.multiply(quat.conjugate(ref), q))))
    observed = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(observed - 4) < 0.3), (errs, observed)


def test_splitting_energy_error_is_bounded_while_rk4_drifts(x64):
    """Long runs at a coarse step: the splitting's energy error stops growing; RK4's grows linearly."""
    I, q0, w = _random_body(2)
    s0 = _state(w, q0, I)
    h = 0.2
    for method in ("split2", "split4"):
        e1 = float(_run(s0, h, 2_000, I, method)[1])
        e2 = float(_run(s0, h, 20_000, I, method)[1])
        assert e2 < 1.5 * e1, (method, e1, e2)  # bounded: ten times longer, no larger error
    r1 = float(_run(s0, h, 2_000, I, "rk4")[1])
    r2 = float(_run(s0, h, 20_000, I, "rk4")[1])
    assert r2 > 5 * r1, (r1, r2)  # negative control: the same check rejects RK4 (secular drift)


def test_splitting_is_time_reversible_and_keeps_body_momentum_norm(x64):
    I, q0, w = _random_body(4)
    s0 = _state(w, q0, I)
    for method in ("split2", "split4"):
        fwd = _run(s0, 0.1, 50, I, method)[0]
        back = _run(fwd, -0.1, 50, I, method)[0]
        np.testing.assert_allclose(back.q, s0.q, atol=1e-12)
        assert float(jnp.max(jnp.abs(fwd.q - s0.q))) > 0.1  # it did move
    # RK4 is not symmetric: the same round trip misses by far more than rounding (negative control).
    back = _run(_run(s0, 0.1, 50, I, "rk4")[0], -0.1, 50, I, "rk4")[0]
    assert float(jnp.max(jnp.abs(back.q - s0.q))) > 1e-9
    tr = SIM(s0, 0.05, N_TRAJ, 1.0, I, method="split2")
    Pi = rb.body_angular_momentum(tr)
    np.testing.assert_allclose(jnp.linalg.norm(Pi, axis=-1), jnp.linalg.norm(s0.L), rtol=1e-13)


def test_splitting_with_torque_kicks_converges_at_second_order(x64):
    """With a torque the splitting is kick–free flow–kick: L(t) = L0 + T t exactly for a constant T, and the
    attitude converges at order 2 (reference: RK4 with a 16× smaller step)."""
    I, q0, w = _random_body(6)
    s0 = _state(w, q0, I)
    T = jnp.array([0.3, -0.2, 0.5])

    @functools.partial(jax.jit, static_argnames="rk4")
    def run(s, h, n, rk4=False):
        if rk4:
            step = lambda _, y: rb.rk4_step(y, h, 1.0, I, torque=T)  # noqa: E731
        else:
            step = lambda _, y: rb.splitting_step(y, h, 1.0, I, torque=T)  # noqa: E731
        return jax.lax.fori_loop(0, n, step, s)

    ref = run(s0, 2.0 / 1600, 1600, rk4=True)
    errs = []
    for n in (50, 100, 200):
        out = run(s0, 2.0 / n, n)
        np.testing.assert_allclose(out.L, s0.L + 2.0 * T, rtol=1e-13, atol=1e-13)
        errs.append(float(quat.rotation_angle(quat.multiply(quat.conjugate(ref.q), out.q))))
    observed = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(observed - 2) < 0.3), (errs, observed)
    with pytest.raises(ValueError, match="constant force"):
        rb.splitting_step(s0, 0.1, 1.0, I, force=lambda t, y: T)


# ----------------------------------------------------------------------------------------------------------
# Closed-form motions


@pytest.mark.parametrize("method", ["rk4", "split4"])
def test_axisymmetric_body_precesses_at_closed_form_rate(x64, method):
    """I1 = I2: Ω3 is constant and Ω1 + iΩ2 = (Ω1 + iΩ2)(0) exp(iνt), ν = (I3 − I1) Ω3 / I1."""
    for I1, I3 in ((1.0, 1.8), (2.0, 0.7)):  # oblate and prolate
        I = np.diag([I1, I1, I3])
        q0 = np.array([0.9, 0.1, -0.3, 0.2])
        q0 /= np.linalg.norm(q0)
        Om0 = np.array([0.4, -0.2, 1.5])  # body frame
        R0 = Rotation.from_quat(q0, scalar_first=True).as_matrix()
        s0 = _state(R0 @ Om0, q0, I)
        h, n = 10.0 / N_TRAJ, N_TRAJ
        tr = SIM(s0, h, n, 1.0, I, method=method)
        Om = np.asarray(rb.angular_velocity(tr, I, frame="body"))
        t = h * np.arange(n + 1)
        nu = (I3 - I1) * Om0[2] / I1
        z = (Om0[0] + 1j * Om0[1]) * np.exp(1j * nu * t)
        np.testing.assert_allclose(Om[:, 2], Om0[2], atol=1e-10)
        np.testing.assert_allclose(Om[:, 0], z.real, atol=1e-7)
        np.testing.assert_allclose(Om[:, 1], z.imag, atol=1e-7)
        # Negative control: the rate with I3 and I1 swapped in the denominator does not fit.
        z_wrong = (Om0[0] + 1j * Om0[1]) * np.exp(1j * (I3 - I1) * Om0[2] / I3 * t)
        assert np.max(np.abs(Om[:, 0] - z_wrong.real)) > 1e-2


def test_world_angular_velocity_precesses_about_L_for_axisymmetric_body(x64):
    """Space-cone precession: ω (world) circles L at the rate |L| / I1 (Goldstein §5.7)."""
    I1, I3 = 1.0, 2.0
    I = np.diag([I1, I1, I3])
    s0 = _state([0.3, 0.0, 1.0], inertia=I)
    h, n = 10.0 / N_TRAJ, N_TRAJ
    tr = SIM(s0, h, n, 1.0, I, method="split4")
    w = np.asarray(rb.angular_velocity(tr, I))
    L = np.asarray(s0.L)
    Lhat = L / np.linalg.norm(L)
    perp = w - (w @ Lhat)[:, None] * Lhat
    ref = perp[0] / np.linalg.norm(perp[0])
    other = np.cross(Lhat, ref)
    phase = np.unwrap(np.arctan2(perp @ other, perp @ ref))
    rate = np.polyfit(h * np.arange(n + 1), phase, 1)[0]
    assert abs(rate - np.linalg.norm(L) / I1) < 1e-8


def _flip_run(axis, method="rk4", dtype=jnp.float64):
    Om0 = np.full(3, 1e-3)
    Om0[axis] = 2.0
    s0 = jax.tree.map(lambda a: a.astype(dtype), _state(Om0))
    tr = SIM(s0, 0.01, N_TRAJ, jnp.asarray(1.0, dtype), jnp.asarray(I_TRI, dtype), method=method)
    return np.asarray(rb.angular_velocity(tr, jnp.asarray(I_TRI, dtype), frame="body"))


@pytest.mark.parametrize("method", ["rk4", "split2"])
def test_intermediate_axis_flips_and_the_others_are_stable(x64, method):
    """Dzhanibekov effect: spin about the middle axis reverses; spins about the extreme axes stay put."""
    Om = _flip_run(1, method)
    assert Om[:, 1].min() < -1.9 and Om[:, 1].max() > 1.99  # full reversals of Ω2, more than once
    flips = np.sum(np.diff(np.sign(Om[:, 1])) != 0)
    assert flips >= 2
    for axis in (0, 2):
        Om = _flip_run(axis, method)
        assert np.all(np.sign(Om[:, axis]) == 1)
        assert np.max(np.abs(Om[:, axis] - 2.0)) < 1e-5
        assert np.max(np.abs(np.delete(Om, axis, axis=1))) < 5e-3  # the perturbation stays small


def test_intermediate_axis_flip_period_matches_elliptic_integral_formula(x64):
    """Period of the polhode near the separatrix, from the Jacobi elliptic solution of Euler's equations."""
    from scipy.special import ellipk

    I1, I2, I3 = np.diag(I_TRI)
    Om0 = np.array([0.3, 1.0, 0.05])
    s0 = _state(Om0)
    L2 = float(np.sum((np.diag(I_TRI) * Om0) ** 2))
    E2 = float(np.sum(np.diag(I_TRI) * Om0**2))  # 2E
    # Landau & Lifshitz, Mechanics, §37: Ω are Jacobi elliptic functions of λt with modulus k; the period
    # is 4K(k)/λ. The formulas for L² < 2E I2 follow from those for L² > 2E I2 by swapping axes 1 and 3.
    if L2 > E2 * I2:
        lam = np.sqrt((I3 - I2) * (L2 - E2 * I1) / (I1 * I2 * I3))
        k2 = (I2 - I1) * (E2 * I3 - L2) / ((I3 - I2) * (L2 - E2 * I1))
    else:
        lam = np.sqrt((I2 - I1) * (E2 * I3 - L2) / (I1 * I2 * I3))
        k2 = (I3 - I2) * (L2 - E2 * I1) / ((I2 - I1) * (E2 * I3 - L2))
    period = 4 * ellipk(k2) / lam
    assert 0 < k2 < 1
    n = N_TRAJ
    h = 3.5 * period / n
    tr = SIM(s0, h, n, 1.0, I_TRI, method="rk4")
    Om = np.asarray(rb.angular_velocity(tr, I_TRI, frame="body"))
    t = h * np.arange(n + 1)
    # Ω2 is an sn function in both cases: one upward zero crossing per period (linear interpolation).
    sgn = np.sign(Om[:, 1])
    up = np.where((sgn[:-1] < 0) & (sgn[1:] > 0))[0]
    tc = t[up] - Om[up, 1] * h / (Om[up + 1, 1] - Om[up, 1])
    assert len(tc) >= 3
    np.testing.assert_allclose(np.diff(tc), period, rtol=1e-6)
    # Negative control: the small-oscillation (linearised) period about the middle axis does not exist
    # (imaginary frequency), and the one about the nearer stable axis is far off.
    lin = 2 * np.pi / abs(Om0[0] * np.sqrt((I1 - I2) * (I1 - I3) / (I2 * I3)))
    assert abs(lin / period - 1) > 0.1


def test_constant_force_gives_a_parabola(dtype):
    M = 3.0
    g = jnp.array([0.0, 0.0, -9.81], dtype)
    x0, v0 = jnp.array([1.0, 2.0, 3.0], dtype), jnp.array([0.5, -1.0, 4.0], dtype)
    I = jnp.asarray(I_TRI, dtype)
    s0 = rb.initial_state(x0, jnp.array([1.0, 0, 0, 0], dtype), v0, jnp.array([0.2, 0.1, -0.3], dtype), M, I)
    h, n = 0.05, 40
    t = h * np.arange(n + 1)
    expect = np.asarray(x0) + np.outer(t, v0) + 0.5 * np.outer(t**2, g)
    tol = 1e-4 if dtype == jnp.float32 else 1e-11
    # split2 and split4 share the (exact) translational update, so float32 checks rk4 and split4 only.
    for method in ("rk4", "split4") if dtype == jnp.float32 else ("rk4", "split2", "split4"):
        tr = rb.simulate(s0, h, n, M, I, force=M * g, method=method)
        assert tr.x.dtype == dtype
        np.testing.assert_allclose(tr.x, expect, rtol=tol, atol=tol)
        np.testing.assert_allclose(tr.P, M * (np.asarray(v0) + np.outer(t, g)), rtol=tol, atol=tol)


# ----------------------------------------------------------------------------------------------------------
# jit, vmap, dtypes, gradients


@functools.partial(jax.jit, static_argnames=("method", "semantics"))
def _batched_runs(s0, M, I, method, semantics):
    """The batched run and, with ``semantics``, the vmapped and the single-body runs: one compilation per
    (dtype, method) instead of three jitted runs plus the eager energy and norm kernels."""
    run = functools.partial(rb.simulate, h=0.01, n_steps=100, method=method, save_every=10)
    batched = run(s0, mass=M, inertia_body=I)
    out = dict(batched=batched, E=rb.kinetic_energy(batched, M[:, None], I[:, None]),
               qnorm=jnp.linalg.norm(batched.q, axis=-1))
    if semantics:  # the batch semantics: batched run == vmap of single runs == one body alone
        out["mapped"] = jax.vmap(lambda s, m, i: run(s, mass=m, inertia_body=i))(s0, M, I)
        out["one"] = run(jax.tree.map(lambda a: a[7], s0), mass=M[7], inertia_body=I[7])
    return out


def test_batched_simulation_equals_per_body_and_vmap(dtype):
    B = 64
    rng = np.random.default_rng(0)
    q0 = rng.normal(size=(B, 4))
    q0 /= np.linalg.norm(q0, axis=1, keepdims=True)
    w = rng.normal(size=(B, 3))
    m = rng.uniform(0.5, 2.0, size=(B, 3))
    I = jnp.asarray(np.einsum("bi,ij->bij", m, np.eye(3)), dtype)
    M = jnp.asarray(rng.uniform(1, 2, B), dtype)
    s0 = rb.initial_state(jnp.zeros((B, 3), dtype), jnp.asarray(q0, dtype), jnp.zeros((B, 3), dtype), jnp.asarray(w, dtype), M, I)
    tol = 2e-5 if dtype == jnp.float32 else 1e-12
    # (split4 in float32 is covered by the parabola test; one compile fewer here.)
    for method in ("rk4",) if dtype == jnp.float32 else ("rk4", "split4"):
        out = _batched_runs(s0, M, I, method=method, semantics=method == "rk4")
        batched, E = out["batched"], out["E"]
        assert batched.q.shape == (B, 11, 4) and batched.q.dtype == dtype
        assert E.shape == (B, 11)
        np.testing.assert_allclose(E, np.broadcast_to(E[:, :1], E.shape), rtol=5e-4 if dtype == jnp.float32 else 1e-6)
        np.testing.assert_allclose(out["qnorm"], 1.0, atol=5e-7 if dtype == jnp.float32 else 1e-14)
        np.testing.assert_array_equal(batched.L, jnp.broadcast_to(s0.L[:, None], batched.L.shape))
        if method == "rk4":  # the batch semantics: batched run == vmap of single runs == one body alone
            for a, b in zip(batched, out["mapped"]):
                np.testing.assert_allclose(a, b, atol=tol)
            for a, b in zip(out["one"], batched):
                np.testing.assert_allclose(a, b[7], atol=tol)


def _central_jacobian(values, h):
    """Central differences from values at x + h e_k (rows 0..K-1) and x − h e_k (rows K..2K-1): (out, K)."""
    K = values.shape[0] // 2
    return np.moveaxis((values[:K] - values[K:]) / (2 * h), 0, -1)


def test_gradients(x64):
    """Full Jacobians against central differences in every input direction (``check_grads`` samples one
    random direction): reverse mode for one RK4 step and one fourth-order splitting step as functions of
    (L_x, I_1, h); forward and reverse mode (which must agree to rounding) for the kinetic energy of the whole
    state and for the Euler right-hand side, to second order. One compilation, all difference points batched.
    """
    I, q0, w = _random_body(9)
    s0 = _state(w, q0, I, mass=1.5, v0=(0.1, 0.2, 0.3))

    def steps(z):  # z = (L_x, I_1, h): the attitude after one RK4 step and after one split4 step
        Lx, m1, h = z
        s = s0._replace(L=s0.L.at[0].set(Lx))
        Ib = jnp.diag(jnp.array([m1, I[1, 1], I[2, 2]]))
        return jnp.concatenate([rb.rk4_step(s, h, 1.5, Ib, force=jnp.array([0.0, 0.0, -1.0])).q,
                                rb.splitting_step(s, h, 1.5, Ib, order=4).q])

    y0, unravel = jax.flatten_util.ravel_pytree(s0)

    def energy(y):  # the kinetic energy as a function of the flattened state (x, q, P, L)
        return rb.kinetic_energy(unravel(y), 1.5, I)

    def rhs(om):
        return rb.euler_rhs(om, I)

    h = 1e-5

    def stencil(x):
        e = h * np.eye(x.size)
        return jnp.asarray(np.concatenate([x + e, x - e]))

    z0 = np.array([float(s0.L[0]), I[0, 0], 0.1])
    om0 = np.asarray(w)

    @jax.jit
    def derivatives(z0, zs, y0, ys, om0, oms):
        return dict(
            steps=(jax.jacrev(steps)(z0), jax.vmap(steps)(zs)),
            energy=(jax.jacfwd(energy)(y0), jax.grad(energy)(y0), jax.vmap(energy)(ys)),
            rhs=(jax.jacfwd(rhs)(om0), jax.jacrev(rhs)(om0), jax.vmap(rhs)(oms)),
            rhs2=(jax.jacfwd(jax.jacfwd(rhs))(om0), jax.jacrev(jax.jacrev(rhs))(om0), jax.vmap(jax.jacfwd(rhs))(oms)),
        )

    out = jax.tree.map(np.asarray, derivatives(jnp.asarray(z0), stencil(z0), y0, stencil(np.asarray(y0)),
                                               jnp.asarray(om0), stencil(om0)))
    for name, (*jacobians, at_stencil) in out.items():  # (fwd,) rev, the values at the stencil
        for J in jacobians[:-1]:
            np.testing.assert_allclose(J, jacobians[-1], rtol=1e-12, atol=1e-14, err_msg=name)
        np.testing.assert_allclose(jacobians[-1], _central_jacobian(at_stencil, h), rtol=1e-6, atol=1e-8, err_msg=name)
    assert np.abs(out["rhs2"][0]).max() > 0.1  # the second derivatives are not trivially zero
    # d E_rot / d L = ω (world): the defining relation of the angular velocity.
    g = jax.grad(lambda L: rb.rotational_energy(s0._replace(L=L), I))(s0.L)
    np.testing.assert_allclose(g, rb.angular_velocity(s0, I), rtol=1e-12)


def test_principal_frame_diagonalises_and_gives_the_same_motion(x64):
    I_diag, q_p, w = _random_body(12)
    Rp = Rotation.from_quat(q_p, scalar_first=True).as_matrix()
    I_full = Rp @ I_diag @ Rp.T  # a body frame that is not principal
    m, qp = rb.principal_frame(I_full)
    R = np.asarray(quat.to_matrix(qp))
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_allclose(R @ np.diag(m) @ R.T, I_full, atol=1e-12)
    np.testing.assert_allclose(m, np.sort(np.diag(I_diag)), rtol=1e-12)
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    s_full = _state(w, q0, I_full)
    s_princ = s_full._replace(q=quat.multiply(s_full.q, qp))
    a = SIM(s_full, 3.0 / N_TRAJ, N_TRAJ, 1.0, I_full, method="rk4")  # RK4 accepts any inertia tensor
    b = SIM(s_princ, 3.0 / N_TRAJ, N_TRAJ, 1.0, jnp.diag(m), method="split4")
    np.testing.assert_allclose(rb.angular_velocity(a, I_full), rb.angular_velocity(b, jnp.diag(m)), atol=1e-8)
    with pytest.raises(ValueError, match="principal"):
        rb.splitting_step(s_full, 0.01, 1.0, I_full)


# ----------------------------------------------------------------------------------------------------------
# Bad inputs


def test_bad_inputs():
    I = jnp.asarray(I_TRI)
    s = _state([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="state.q"):
        rb.state_derivative(s._replace(q=jnp.zeros(3)), 1.0, I)
    with pytest.raises(ValueError, match="state.x"):
        rb.state_derivative(s._replace(x=jnp.zeros(2)), 1.0, I)
    with pytest.raises(ValueError, match="RigidBodyState"):
        rb.state_derivative((s.x, s.q), 1.0, I)
    with pytest.raises(ValueError, match="inertia_body"):
        rb.state_derivative(s, 1.0, jnp.ones(3))
    with pytest.raises(ValueError, match="positive definite"):
        rb.state_derivative(s, 1.0, jnp.diag(jnp.array([1.0, -1.0, 2.0])))
    with pytest.raises(ValueError, match="symmetric"):
        rb.state_derivative(s, 1.0, I.at[0, 1].set(0.5))
    with pytest.raises(ValueError, match="mass"):
        rb.state_derivative(s, 0.0, I)
    with pytest.raises(ValueError, match="force"):
        rb.state_derivative(s, 1.0, I, force=jnp.zeros(4))
    with pytest.raises(ValueError, match="n_steps"):
        rb.simulate(s, 0.1, 10.5, 1.0, I)
    with pytest.raises(ValueError, match="n_steps"):
        rb.simulate(s, 0.1, -1, 1.0, I)
    with pytest.raises(ValueError, match="save_every"):
        rb.simulate(s, 0.1, 10, 1.0, I, save_every=3)
    with pytest.raises(ValueError, match="method"):
        rb.simulate(s, 0.1, 10, 1.0, I, method="euler")
    with pytest.raises(ValueError, match="order"):
        rb.splitting_step(s, 0.1, 1.0, I, order=3)
    with pytest.raises(ValueError, match="frame"):
        rb.angular_velocity(s, I, frame="space")
    # Under jit values are not checked: a zero mass gives non-finite velocities, as documented.
    d = jax.jit(lambda m: rb.state_derivative(s, m, I))(0.0)
    assert not np.all(np.isfinite(np.asarray(d.x)))
    # n_steps = 0 returns just the initial state.
    tr = rb.simulate(s, 0.1, 0, 1.0, I)
    assert tr.q.shape == (1, 4)


@pytest.mark.parametrize(
    "R, what",
    [
        (2.0 * np.eye(3), "a scaled identity"),
        (np.diag([1.0, 1.0, -1.0]), "a reflection (det = -1)"),
        (np.array([[1.0, 0.3, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), "a shear"),
        (np.full((3, 3), np.nan), "NaN"),
    ],
)
def test_inertia_world_refuses_a_matrix_that_is_not_a_rotation(x64, R, what):
    """inertia_world(I, 2 I) used to return 4 I silently: R I Rᵀ is an inertia tensor only for a rotation R."""
    for f in (rb.inertia_world, rb.inertia_world_inv):
        with pytest.raises(ValueError, match="R must be a rotation"):
            f(I_TRI, R)
    # batched: one bad matrix among good ones is enough
    Rs = np.stack([np.eye(3), R])
    with pytest.raises(ValueError, match="R must be a rotation"):
        rb.inertia_world(I_TRI, Rs)


def test_inertia_world_accepts_float32_rotations_and_is_unchecked_under_jit():
    """A float32 rotation (error ~1e-7) passes the eager check; under jit R is used as given (documented)."""
    q = quat.normalize(jnp.array([0.3, -0.2, 0.9, 0.4], jnp.float32))
    R32 = quat.to_matrix(q)
    assert R32.dtype == jnp.float32
    Iw = rb.inertia_world(jnp.asarray(I_TRI, jnp.float32), R32)
    np.testing.assert_allclose(np.linalg.eigvalsh(np.asarray(Iw, np.float64)), [1.0, 2.0, 3.0], rtol=1e-5)
    out = jax.jit(rb.inertia_world)(jnp.asarray(I_TRI, jnp.float32), 2.0 * jnp.eye(3))
    np.testing.assert_allclose(np.asarray(out), 4.0 * I_TRI, rtol=1e-6)  # R I Rᵀ of whatever R is passed
