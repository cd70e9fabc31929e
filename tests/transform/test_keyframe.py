"""Tests for gems.transform.keyframe (GG III.5, Dana)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy.integrate import quad
from scipy.interpolate import CubicHermiteSpline, CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from gems.transform import keyframe as kf
from gems.transform import quaternion as quat
from gems.transform.affine_decomposition import compose_affine

DEG = np.pi / 180
STATIC = ("translation", "constant_speed", "scale", "rotation", "relative")
N = 21  # one length for every batch of times, so the compiled interpolator is reused across tests


def _rz(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _affine(L, t=(0.0, 0.0, 0.0)):
    M = np.eye(4)
    M[:3, :3], M[:3, 3] = L, t
    return M


def _track(*keys):
    """Keys at times 0, 1, 2, 3, the last one repeated: every interpolator test uses K = 4 keys and
    N evaluation times, so the compiled programs are shared between tests (compiling dominates)."""
    keys = list(keys) + [keys[-1]] * (4 - len(keys))
    return jnp.array([0.0, 1.0, 2.0, 3.0]), jnp.asarray(np.stack(keys))


def _keys(dtype=jnp.float64):
    times = jnp.array([0.0, 1.0, 2.5, 3.0], dtype)
    axes = jnp.array([[0, 0, 1.0], [0, 1, 1], [1, 0, 0], [1, 1, 1]], dtype)
    q = quat.from_axis_angle(axes, jnp.array([0.1, 2.0, 2.5, 1.0], dtype))
    scale = jnp.array([[1, 1, 1], [0.5, 2, 1], [2, 2, 2], [1, 0.7, 1.3]], dtype)
    shear = jnp.array([[0, 0, 0], [0.1, 0, 0.2], [0, 0, 0], [0.3, 0.1, 0]], dtype)
    pos = jnp.array([[0, 0, 0], [1, 2, 0], [3, 1, 1], [4, 0, 0.5]], dtype)
    return times, compose_affine(scale, shear, q, pos), pos, q


# ------------------------------------------------------------------ scalar rules, the gem's numbers


def test_log_scale_midpoint_claim(x64):
    # GG III.5, p. 121: halfway between 0.5 and 2.0, linear gives 1.25, the log rule gives 1.0.
    assert float(kf.lerp(0.5, 2.0, 0.5)) == 1.25
    np.testing.assert_allclose(float(kf.lerp_log(0.5, 2.0, 0.5)), 1.0, rtol=1e-15)
    t = jnp.linspace(0, 1, 11)
    np.testing.assert_allclose(kf.lerp_log(0.5, 2.0, t), 0.5 * 4.0**t, rtol=1e-14)
    # equal ratios in equal times
    s = kf.lerp_log(0.3, 7.0, t)
    np.testing.assert_allclose(s[1:] / s[:-1], (7.0 / 0.3) ** 0.1, rtol=1e-13)
    with pytest.raises(ValueError, match="positive"):
        kf.lerp_log(-0.5, 2.0, 0.5)
    assert np.isnan(float(jax.jit(kf.lerp_log)(-0.5, 2.0, 0.5)))


def test_shortest_angle_claim(x64):
    # GG III.5, p. 122: the shortest path from 10° to 350° is -20°, not +340°.
    np.testing.assert_allclose(float(kf.shortest_angle_delta(10 * DEG, 350 * DEG)), -20 * DEG, atol=1e-14)
    np.testing.assert_allclose(float(kf.shortest_angle_delta(350 * DEG, 10 * DEG)), 20 * DEG, atol=1e-14)
    np.testing.assert_allclose(float(kf.wrap_angle(730 * DEG)), 10 * DEG, atol=1e-13)
    np.testing.assert_allclose(float(kf.wrap_angle(-370 * DEG)), -10 * DEG, atol=1e-13)
    # the interval is half-open, [-π, π)
    assert float(kf.wrap_angle(np.pi)) == pytest.approx(-np.pi)
    assert float(kf.wrap_angle(-np.pi)) == pytest.approx(-np.pi)
    a = jnp.linspace(-20, 20, 401)
    w = kf.wrap_angle(a)
    assert bool(jnp.all((w >= -np.pi) & (w < np.pi)))
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)


def test_euler_angles_against_scipy(x64):
    rng = np.random.default_rng(0)
    R = Rotation.random(50, random_state=rng)
    ours = np.asarray(kf.euler_from_matrix(R.as_matrix()))
    # scipy's extrinsic "xyz": rotate about fixed x, then y, then z, i.e. Rz Ry Rx
    np.testing.assert_allclose(Rotation.from_euler("xyz", ours).as_matrix(), R.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(kf.matrix_from_euler(ours), R.as_matrix(), atol=1e-12)
    angles = np.array([0.3, -0.7, 2.9])
    np.testing.assert_allclose(kf.euler_from_matrix(Rotation.from_euler("xyz", angles).as_matrix()), angles, atol=1e-12)
    # gimbal lock: ry = ±90°, only rx ∓ rz is defined; the reconstruction must still be exact
    for ry in (np.pi / 2, -np.pi / 2):
        M = Rotation.from_euler("xyz", [0.8, ry, 0.3]).as_matrix()
        e = np.asarray(kf.euler_from_matrix(M))
        assert e[2] == 0.0
        np.testing.assert_allclose(kf.matrix_from_euler(e), M, atol=1e-12)


# ------------------------------------------------------------------ translation splines


def test_splines_against_scipy(x64):
    times, _, pos, _ = _keys()
    t = jnp.concatenate([times, jnp.linspace(-0.5, 3.5, N - 4)])
    tc = np.clip(np.asarray(t), 0, 3)
    T, P = np.asarray(times), np.asarray(pos)
    nat = CubicSpline(T, P, bc_type="natural")
    np.testing.assert_allclose(kf.spline(times, pos, t, kind="natural"), nat(tc), atol=1e-12)
    lin = np.stack([np.interp(tc, T, P[:, c]) for c in range(3)], -1)
    np.testing.assert_allclose(kf.spline(times, pos, t, kind="linear"), lin, atol=1e-12)
    # Catmull–Rom (cardinal, tension 0.25): tangents written out independently
    m = np.empty_like(P)
    m[1:-1] = (P[2:] - P[:-2]) / (T[2:] - T[:-2])[:, None]
    m[0], m[-1] = (P[1] - P[0]) / (T[1] - T[0]), (P[-1] - P[-2]) / (T[-1] - T[-2])
    cr = CubicHermiteSpline(T, P, 0.75 * m)
    np.testing.assert_allclose(kf.spline(times, pos, t, kind="catmull_rom", tension=0.25), cr(tc), atol=1e-12)
    # every spline passes through the keys
    for kind in kf.TRANSLATIONS:
        np.testing.assert_allclose(kf.spline(times, pos, t, kind=kind)[:4], P, atol=1e-13)


def test_catmull_rom_is_c1_and_natural_is_c2(x64):
    times, _, pos, _ = _keys()
    eps = 1e-6
    for kind, order in (("catmull_rom", 1), ("natural", 2)):
        f = lambda s: kf.spline(times, pos, s, kind=kind)  # noqa: B023, E731
        for tk in (1.0, 2.5):
            left = jax.jacfwd(f)(jnp.asarray(tk - eps))
            right = jax.jacfwd(f)(jnp.asarray(tk + eps))
            np.testing.assert_allclose(left, right, atol=1e-4)
            if order == 2:
                l2 = jax.jacfwd(jax.jacfwd(f))(jnp.asarray(tk - eps))
                r2 = jax.jacfwd(jax.jacfwd(f))(jnp.asarray(tk + eps))
                np.testing.assert_allclose(l2, r2, atol=1e-3)


def test_segment_lengths_against_quadrature(x64):
    times, _, pos, _ = _keys()
    T, P = np.asarray(times), np.asarray(pos)
    tan = np.asarray(kf.spline_tangents(times, pos))
    curve = CubicHermiteSpline(T, P, np.concatenate([tan[:, 0], tan[-1:, 1]]))
    d = curve.derivative()
    ref = [quad(lambda s: np.linalg.norm(d(s)), T[i], T[i + 1], epsabs=1e-13, epsrel=1e-13)[0] for i in range(3)]
    np.testing.assert_allclose(kf.segment_lengths(times, pos), ref, rtol=1e-9)


def test_constant_speed_gives_equal_distances(x64):
    # Independent check: a dense polyline of the same curve (scipy), its cumulative length, and
    # the arc-length position of every sample, found by projecting it onto the polyline.
    times, _, pos, _ = _keys()
    T, P = np.asarray(times), np.asarray(pos)
    tan = np.asarray(kf.spline_tangents(times, pos))
    curve = CubicHermiteSpline(T, P, np.concatenate([tan[:, 0], tan[-1:, 1]]))
    for i in range(3):
        frac = np.linspace(0, 1, N)
        ts = T[i] + frac * (T[i + 1] - T[i])
        samples = np.asarray(kf.spline(times, pos, jnp.asarray(ts), constant_speed=True))
        dense_t = np.linspace(T[i], T[i + 1], 100_001)
        dense = curve(dense_t)
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
        where = np.array([np.argmin(np.linalg.norm(dense - s, axis=1)) for s in samples])
        np.testing.assert_allclose(np.linalg.norm(dense[where] - samples, axis=1), 0, atol=2e-4)  # on the curve
        np.testing.assert_allclose(cum[where], frac * cum[-1], atol=2e-4 * cum[-1])
        # negative control: the plain parameterisation is not equal-distance on these segments
        plain = np.asarray(kf.spline(times, pos, jnp.asarray(ts)))
        where_p = np.array([np.argmin(np.linalg.norm(dense - s, axis=1)) for s in plain])
        assert np.max(np.abs(cum[where_p] - frac * cum[-1])) > 0.01 * cum[-1]


def test_constant_speed_speed_is_constant(x64):
    # central differences of the positions: |p(t + h) - p(t - h)| / 2h is the speed to O(h²)
    times, _, pos, _ = _keys()
    lengths = np.asarray(kf.segment_lengths(times, pos))
    h = 1e-5
    for i in range(3):
        ts = jnp.linspace(times[i] + 0.01, times[i + 1] - 0.01, N)
        ahead = np.asarray(kf.spline(times, pos, ts + h, constant_speed=True))
        behind = np.asarray(kf.spline(times, pos, ts - h, constant_speed=True))
        speed = np.linalg.norm(ahead - behind, axis=-1) / (2 * h)
        np.testing.assert_allclose(speed, lengths[i] / float(times[i + 1] - times[i]), rtol=1e-5)
        plain = np.linalg.norm(np.asarray(kf.spline(times, pos, ts + h)) - np.asarray(kf.spline(times, pos, ts - h)), axis=-1)
        assert np.ptp(plain / (2 * h)) > 0.05 * lengths[i]  # negative control: not constant without it


def test_zero_length_segment_stays_put(x64):
    times = jnp.array([0.0, 1.0, 2.0])
    pos = jnp.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]])
    out = kf.spline(times, pos, jnp.linspace(1, 2, N), kind="linear", constant_speed=True)
    np.testing.assert_allclose(out, np.broadcast_to([1.0, 0, 0], (N, 3)), atol=1e-14)


# ------------------------------------------------------------------ the keyframe interpolator


OPTIONS = [
    {},
    {"relative": True},
    {"rotation": "euler"},
    {"rotation": "euler", "relative": True},
    {"constant_speed": True, "translation": "natural"},
    {"scale": "linear", "translation": "linear"},
]


@pytest.mark.parametrize("opts", OPTIONS, ids=[str(o) for o in OPTIONS])
def test_keys_are_reproduced_and_determinant_stays_positive(opts, x64):
    times, M, _, _ = _keys()
    t = jnp.concatenate([times, jnp.linspace(-0.5, 3.5, N - 4)])
    out = kf.interpolate(times, M, t, **opts)
    np.testing.assert_allclose(out[:4], M, atol=1e-12)
    np.testing.assert_allclose(out[4], M[0], atol=1e-12)  # clamped before the first key
    np.testing.assert_allclose(out[-1], M[-1], atol=1e-12)  # and after the last
    assert out.shape == (N, 4, 4)
    np.testing.assert_array_equal(out[:, 3], np.broadcast_to([0.0, 0, 0, 1], (N, 4)))
    assert float(jnp.min(jnp.linalg.det(out[:, :3, :3]))) > 0.2


def test_rotation_path_is_slerp_with_constant_angular_speed(x64):
    # Reference: scipy's Slerp; the rotation of each interpolated matrix L = R N S is its QR factor.
    times, M, _, q = _keys()
    u = np.linspace(0, 1, N)
    for i in range(3):
        t = times[i] + jnp.asarray(u) * (times[i + 1] - times[i])
        L = np.asarray(kf.interpolate(times, M, t))[:, :3, :3]
        Q, U = np.linalg.qr(L)
        rot = Q * np.sign(np.diagonal(U, axis1=1, axis2=2))[:, None, :]
        keys = Rotation.from_quat(np.asarray(q[i : i + 2]), scalar_first=True)
        ref = Slerp([0.0, 1.0], keys)(u).as_matrix()
        np.testing.assert_allclose(rot, ref, atol=1e-10)
        steps = Rotation.from_matrix(rot[1:] @ rot[:-1].transpose(0, 2, 1)).magnitude()
        np.testing.assert_allclose(steps, steps.mean(), rtol=1e-8)


def test_scale_midpoint_in_the_interpolator(x64):
    times, M = _track(*(np.diag([s, s, s, 1.0]) for s in (0.5, 2.0, 0.5, 2.0)))
    t = jnp.linspace(0, 2, N)  # t[5] = 0.5, halfway between the first two keys
    np.testing.assert_allclose(kf.interpolate(times, M, t)[5, :3, :3], np.eye(3), atol=1e-14)
    lin = kf.interpolate(times, M, t, scale="linear", translation="linear")
    np.testing.assert_allclose(lin[5, :3, :3], 1.25 * np.eye(3), atol=1e-14)


def test_zero_mark_problem_and_the_relative_recipe(x64):
    # GG III.5, p. 122. As animator's parameters, 10° -> 350° lerps through 180° (+340°); the
    # shortest delta goes through 0° (-20°).
    np.testing.assert_allclose(float(kf.lerp(10 * DEG, 350 * DEG, 0.5)), 180 * DEG, atol=1e-14)
    np.testing.assert_allclose(float(10 * DEG + 0.5 * kf.shortest_angle_delta(10 * DEG, 350 * DEG)), 0.0, atol=1e-14)
    # Angles recovered from matrices by atan2 live in (-180°, 180°]: the "zero mark" moves to the
    # branch cut at ±180°. Keys at 170° and 190° (= -170°): absolute Euler lerp sweeps -340° through
    # 0°; slerp and the relative recipe (Euler or slerp) take the +20° path through 180°.
    t = jnp.linspace(0, 1, N)

    def z_angles(a0, a1, **opts):
        times, M = _track(_affine(_rz(a0)), _affine(_rz(a1)))
        R = np.asarray(kf.interpolate(times, M, t, **opts))[:, :3, :3]
        return np.unwrap(np.arctan2(R[:, 1, 0], R[:, 0, 0]))

    naive = z_angles(170 * DEG, 190 * DEG, rotation="euler")
    np.testing.assert_allclose(naive[10], 0.0, atol=1e-12)
    np.testing.assert_allclose(naive[-1] - naive[0], -340 * DEG, atol=1e-12)
    for opts in ({"rotation": "euler", "relative": True}, {}, {"relative": True}):
        a = z_angles(170 * DEG, 190 * DEG, **opts)
        np.testing.assert_allclose(np.abs(a[10]), 180 * DEG, atol=1e-12)
        np.testing.assert_allclose(np.diff(a), 1 * DEG, atol=1e-12)
        b = z_angles(10 * DEG, 350 * DEG, **opts)
        np.testing.assert_allclose(np.diff(b), -1 * DEG, atol=1e-12)


def test_axis_problem_body_axis_rotation(x64):
    # A tilted body turns 120° about its own z axis. The relative recipe (Euler or slerp) turns it
    # about that axis; absolute Euler lerp leaves the axis (a wobble), by tens of degrees here.
    # (About its own x axis, the first of Thomas's rotations, absolute Euler lerp happens to be right.)
    R0 = Rotation.from_euler("xyz", [0.4, -0.9, 0.6]).as_matrix()
    u = np.linspace(0, 1, N)
    for axis, wobbles in (("z", True), ("x", False)):
        R1 = R0 @ Rotation.from_euler(axis, 120 * DEG).as_matrix()
        times, M = _track(_affine(R0), _affine(R1))
        ideal = np.stack([R0 @ Rotation.from_euler(axis, 120 * DEG * s).as_matrix() for s in u])
        for opts in ({"rotation": "euler", "relative": True}, {}, {"relative": True}):
            got = np.asarray(kf.interpolate(times, M, jnp.asarray(u), **opts))[:, :3, :3]
            np.testing.assert_allclose(got, ideal, atol=1e-12)
        naive = np.asarray(kf.interpolate(times, M, jnp.asarray(u), rotation="euler"))[:, :3, :3]
        dev = Rotation.from_matrix(naive @ ideal.transpose(0, 2, 1)).magnitude()
        assert (dev.max() > 20 * DEG) if wobbles else (dev.max() < 1e-12)


def test_relative_equals_absolute_for_rigid_keys(x64):
    # For rotations and translations only, q_i slerp(1, q_i* q_(i+1), u) = slerp(q_i, q_(i+1), u).
    times = jnp.array([0.0, 1.0, 2.5, 3.0])
    q = quat.from_axis_angle(jnp.array([[1.0, 0, 0], [0, 1, 1], [1, 1, 0], [0, 0, 1]]), jnp.array([0.3, 2.4, 1.1, -2.0]))
    M = compose_affine(jnp.ones(3), None, q, jnp.array([[0.0, 0, 0], [1, 2, 3], [0, 1, 0], [2, 2, 2]]))
    t = jnp.concatenate([times, jnp.linspace(-0.5, 3.5, N - 4)])
    np.testing.assert_allclose(kf.interpolate(times, M, t), kf.interpolate(times, M, t, relative=True), atol=1e-12)


def test_matrix_entry_lerp_fails_where_decomposition_does_not(x64):
    # Negative control. Pure rotation by 175°: the entrywise blend squashes the box, det at the
    # midpoint = (1 + cos θ)/2. With a non-uniform scale the blend even turns it inside out (det < 0).
    theta = 175 * DEG
    M0, M1 = _affine(np.eye(3)), _affine(_rz(theta))
    mid = 0.5 * (M0 + M1)
    np.testing.assert_allclose(np.linalg.det(mid[:3, :3]), (1 + np.cos(theta)) / 2, rtol=1e-12)
    times, M = _track(M0, M1)
    t = jnp.linspace(0, 1, N)
    dec = kf.interpolate(times, M, t)
    np.testing.assert_allclose(jnp.linalg.det(dec[:, :3, :3]), 1.0, atol=1e-12)
    S = np.diag([2.0, 0.5, 1.0])
    K0, K1 = _affine(np.eye(3)), _affine(_rz(170 * DEG) @ S)
    blend = np.asarray(kf.lerp(K0, K1, np.asarray(t)[:, None, None]))
    det_blend = np.linalg.det(blend[:, :3, :3])
    assert det_blend.min() < -0.1  # the control fails as it must
    det_dec = np.linalg.det(np.asarray(kf.interpolate(*_track(K0, K1), t))[:, :3, :3])
    assert det_dec.min() > 0.99 and det_dec.max() < 1.01  # s1 s2 s3 = 1 for both keys, log blend keeps it 1
    np.testing.assert_allclose(det_dec, 1.0, atol=1e-12)


# ------------------------------------------------------------------ jit, vmap, dtypes, gradients


def test_jit_vmap_and_dtypes(dtype):
    times, M, _, _ = _keys(dtype)
    t = jnp.linspace(0, 3, N, dtype=dtype)
    eager = kf.interpolate(times, M, t)
    assert eager.dtype == dtype
    tol = 2e-5 if dtype == jnp.float32 else 1e-12
    # jit in one width, vmap in the other (each is one large compilation)
    if dtype == jnp.float64:
        jitted = jax.jit(kf.interpolate, static_argnames=STATIC)(times, M, t)
        np.testing.assert_allclose(jitted, eager, atol=tol)
    else:
        vmapped = jax.vmap(lambda s: kf.interpolate(times, M, s))(t.reshape(3, 7))  # inner batch (7,)
        assert vmapped.shape == (3, 7, 4, 4)
        np.testing.assert_allclose(vmapped.reshape(N, 4, 4), eager, atol=tol)
    np.testing.assert_allclose(kf.interpolate(times, M, t.at[:4].set(times))[:4], M, atol=10 * tol)


def test_gradients(x64):
    # Differentiable in the keys and in the times, arc-length reparameterisation included (forward
    # mode; one joint check, because compiling the derivative dominates the cost).
    times, M, _, _ = _keys()
    t = jnp.linspace(0.05, 2.95, N)  # no key time among them: the derivative in t jumps there
    top = M[:, :3, :]  # the last row (0, 0, 0, 1) is not a free parameter
    check_grads(jax.jit(lambda m, s: kf.interpolate(times, m, s, constant_speed=True)), (top, t), order=1, modes=["fwd"])


# ------------------------------------------------------------------ bad inputs


def test_bad_inputs():
    times, M, pos, _ = _keys(jnp.float32)
    with pytest.raises(ValueError, match="increasing"):
        kf.interpolate(jnp.array([0.0, 2.0, 1.0, 3.0]), M, 0.5)
    with pytest.raises(ValueError, match="K >= 2"):
        kf.interpolate(jnp.array([0.0]), M[:1], 0.5)
    with pytest.raises(ValueError, match="matrices must have shape"):
        kf.interpolate(times, M[:3], 0.5)
    with pytest.raises(ValueError, match="matrices must have shape"):
        kf.interpolate(times, M[:, :3, :3], 0.5)
    with pytest.raises(ValueError, match="rotation"):
        kf.interpolate(times, M, 0.5, rotation="matrix")
    with pytest.raises(ValueError, match="scale"):
        kf.interpolate(times, M, 0.5, scale="cubic")
    with pytest.raises(ValueError, match="translation"):
        kf.interpolate(times, M, 0.5, translation="bezier")
    singular = M.at[1, :3, :3].set(jnp.zeros((3, 3)))
    with pytest.raises(ValueError, match="singular"):
        kf.interpolate(times, singular, 0.5)
    flipped = M.at[1, :3, 0].multiply(-1.0)
    with pytest.raises(ValueError, match="opposite sign"):
        kf.interpolate(times, flipped, 0.5)
    projective = M.at[2, 3, 0].set(0.1)
    with pytest.raises(ValueError, match="affine"):
        kf.interpolate(times, projective, 0.5)
    with pytest.raises(ValueError, match="points must have shape"):
        kf.spline(times, pos[:3], 0.5)
    with pytest.raises(ValueError):
        kf.euler_from_matrix(jnp.eye(4))
    with pytest.raises(ValueError):
        kf.matrix_from_euler(jnp.zeros(2))


# ------------------------------------------------------------------ derivatives at key times (issue 8)

CHAPTER_TIMES = np.array([0.0, 1.0, 2.0, 3.0])
CHAPTER_POS = np.array([[0.0, 0, 0], [2.5, 1.5, 0], [5, -1, 1], [7, 0.5, 0]])


def _reference_velocity(kind, constant_speed, k):
    """dp/dt at key k, from scipy's curves: the one-sided value of the segment that starts at the key
    (the one that ends there for the last key). Constant speed: the segment's length / duration along
    the unit tangent."""
    T, P = CHAPTER_TIMES, CHAPTER_POS
    seg = min(k, len(T) - 2)
    side = T[k]  # scipy evaluates a breakpoint on the segment to its right (the last one: to its left)
    if kind == "linear":
        chord = (P[seg + 1] - P[seg]) / (T[seg + 1] - T[seg])
        v = chord
        curve_d = None
    elif kind == "natural":
        curve_d = CubicSpline(T, P, bc_type="natural").derivative()
        v = curve_d(side)
    else:
        m = np.empty_like(P)
        m[1:-1] = (P[2:] - P[:-2]) / (T[2:] - T[:-2])[:, None]
        m[0], m[-1] = (P[1] - P[0]) / (T[1] - T[0]), (P[-1] - P[-2]) / (T[-1] - T[-2])
        curve_d = CubicHermiteSpline(T, P, m).derivative()
        v = curve_d(side)
    if not constant_speed:
        return np.asarray(v)
    if curve_d is None:
        length = np.linalg.norm(P[seg + 1] - P[seg])
    else:
        length = quad(lambda s: np.linalg.norm(curve_d(s)), T[seg], T[seg + 1], epsabs=1e-12)[0]
    return length / (T[seg + 1] - T[seg]) * v / np.linalg.norm(v)


@pytest.mark.parametrize("kind", kf.TRANSLATIONS)
def test_spline_velocity_at_key_times(kind, x64):
    # Frames on keys are the common case. jnp.clip's derivative at a tie is 1/2, which used to halve the
    # velocity at interior keys and quarter it at the end keys. Reference: scipy's curves (above), and a
    # one-sided second-order difference of our own positions into the segment that starts (ends) there.
    times, pos = jnp.asarray(CHAPTER_TIMES), jnp.asarray(CHAPTER_POS)
    K, h = len(CHAPTER_TIMES), 1e-5
    into = np.where(np.arange(K) < K - 1, 1.0, -1.0)  # the direction into the segment of each key
    stencil = np.concatenate([CHAPTER_TIMES + into * j * h for j in range(3)] + [CHAPTER_TIMES[1:-1] + s * h for s in (1, -1)])
    for cs in (False, True):
        f = lambda s: kf.spline(times, pos, s, kind=kind, constant_speed=cs)  # noqa: B023, E731
        ref = np.stack([_reference_velocity(kind, cs, k) for k in range(K)])
        # reverse mode of the arc-length solver is the costliest compilation: once (the code is shared by the kinds)
        for jac in (jax.jacfwd, jax.jacrev) if (kind == "catmull_rom" or not cs) else (jax.jacfwd,):
            np.testing.assert_allclose(jax.vmap(jac(f))(times), ref, rtol=1e-7, atol=1e-9, err_msg=f"{kind} cs={cs} {jac.__name__}")
        p = np.asarray(f(jnp.asarray(stencil)))
        p0, p1, p2 = p[:K], p[K : 2 * K], p[2 * K : 3 * K]
        np.testing.assert_allclose(into[:, None] * (-3 * p0 + 4 * p1 - p2) / (2 * h), ref, rtol=1e-5, atol=1e-6)
        # a C¹ curve has one velocity at an interior key: the central difference agrees to O(h) (the
        # acceleration jumps there for Catmull-Rom, by 4.5, so the error is about h * 4.5 / 4)
        if kind != "linear" and not cs:
            central = (p[3 * K : 3 * K + K - 2] - p[3 * K + K - 2 :]) / (2 * h)
            np.testing.assert_allclose(central, ref[1:-1], atol=3e-5)


def test_interpolate_translation_velocity_at_key_times(x64):
    times = jnp.asarray(CHAPTER_TIMES)
    M = compose_affine(jnp.ones((4, 3)), None, quat.identity((4,), jnp.float64), jnp.asarray(CHAPTER_POS))
    # the interpolator locates segments as spline() does (tested above for every mode): one compiled check,
    # in the mode with the most clamps (time, segment fraction, sub-interval, Newton steps)
    vel = jax.vmap(jax.jacfwd(lambda s: kf.interpolate(times, M, s, constant_speed=True)[:3, 3]))(times)
    ref = np.stack([_reference_velocity("catmull_rom", True, k) for k in range(4)])
    np.testing.assert_allclose(vel, ref, rtol=1e-7, atol=1e-9)


# ------------------------------------------------------------------ Euler angles near gimbal lock (issue 8)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_euler_round_trip_near_gimbal_lock_against_scipy(sign, x64):
    # Just outside the lock tolerance rx and rz used to come from rounding noise: at ry = π/2 - 1e-14 the
    # round trip lost 7.9e-4. scipy's as_euler loses a few ulps; so must we, at and near the lock.
    for gap in (0.0, 1e-16, 1e-15, 3e-15, 1e-14, 1e-13, 1e-12, 1e-10, 1e-8, 1e-4):
        for rx, rz in ((0.8, 0.3), (-2.9, 3.0), (0.0, -1.2)):
            M = Rotation.from_euler("xyz", [rx, sign * (np.pi / 2 - gap), rz]).as_matrix()
            ours = np.asarray(kf.euler_from_matrix(M))
            err = np.abs(Rotation.from_euler("xyz", ours).as_matrix() - M).max()
            err_rebuilt = np.abs(np.asarray(kf.matrix_from_euler(ours)) - M).max()
            theirs = np.abs(Rotation.from_euler("xyz", Rotation.from_matrix(M).as_euler("xyz")).as_matrix() - M).max()
            assert max(err, err_rebuilt) <= max(2 * theirs, 2e-15), (gap, rx, rz, err, theirs)
            assert abs(ours[1]) <= np.pi / 2 and abs(ours[0]) <= np.pi and abs(ours[2]) <= np.pi


def test_euler_round_trip_near_gimbal_lock_float32():
    for gap in (0.0, 1e-7, 1e-6, 1e-5, 1e-3):
        M = Rotation.from_euler("xyz", [0.8, np.pi / 2 - gap, 0.3]).as_matrix().astype(np.float32)
        e = kf.euler_from_matrix(jnp.asarray(M))
        assert e.dtype == jnp.float32
        assert np.abs(np.asarray(kf.matrix_from_euler(e)) - M).max() < 1e-6


# ------------------------------------------------------------------ non-finite inputs (issue 8)


def test_non_finite_keys_raise():
    times, M, pos, _ = _keys(jnp.float32)
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="finite"):
            kf.interpolate(times, M.at[1, 0, 0].set(bad), 0.5)
        with pytest.raises(ValueError, match="finite"):
            kf.interpolate(times, M.at[2, 1, 3].set(bad), 0.5)
        with pytest.raises(ValueError, match="finite"):
            kf.interpolate(times.at[1].set(bad), M, 0.5)
        with pytest.raises(ValueError, match="finite"):
            kf.spline(times, pos.at[0, 1].set(bad), 0.5)
        with pytest.raises(ValueError, match="finite"):
            kf.segment_lengths(times, pos.at[3, 2].set(bad))
        with pytest.raises(ValueError, match="finite"):
            kf.euler_from_matrix(jnp.eye(3).at[0, 0].set(bad))
    # a NaN evaluation time is not an error: it gives NaN, as in NumPy
    assert bool(jnp.all(jnp.isnan(kf.spline(times, pos, jnp.nan))))


# ------------------------------------------------------------------ squad across keys (C¹ rotation)


def _rigid_keys():
    times, _, pos, q = _keys()
    return times, compose_affine(jnp.ones(3), None, q, pos), q


def _body_rates(R, tk, h):
    """Body angular velocity just before and just after tk, from rotation matrices at tk - h, tk, tk + h."""
    before, at, after = (Rotation.from_matrix(np.asarray(m)) for m in R)
    return (before.inv() * at).as_rotvec() / h, (at.inv() * after).as_rotvec() / h


def test_squad_angular_velocity_is_continuous_at_keys(x64):
    # Non-uniform key times (0, 1, 2.5, 3): Shoemake's equal-spacing controls would not be C¹ here.
    times, M, q = _rigid_keys()
    h = 1e-6
    T = np.asarray(times)
    stencil = jnp.asarray(np.concatenate([[tk - h, tk, tk + h] for tk in T[1:-1]]))
    for rotation, c1 in (("squad", True), ("slerp", False)):
        R = np.asarray(kf.interpolate(times, M, stencil, rotation=rotation))[:, :3, :3].reshape(-1, 3, 3, 3)
        for k, tk in enumerate(T[1:-1], start=1):
            left, right = _body_rates(R[k - 1], tk, h)
            if not c1:  # negative control: slerp's angular velocity jumps at every key
                assert np.linalg.norm(left - right) > 0.1
                continue
            np.testing.assert_allclose(left, right, atol=1e-4)
            # the common rate is the rotational Catmull-Rom tangent (rotvec(q_(k-1)* q_k) + rotvec(q_k* q_(k+1)))/(t_(k+1) - t_(k-1))
            keys = Rotation.from_quat(np.asarray(q), scalar_first=True)
            ref = ((keys[k - 1].inv() * keys[k]).as_rotvec() + (keys[k].inv() * keys[k + 1]).as_rotvec()) / (T[k + 1] - T[k - 1])
            np.testing.assert_allclose(0.5 * (left + right), ref, atol=1e-4)


def test_squad_is_smooth_inside_segments_with_large_turns(x64):
    # The chapter's keys turn by up to 170°: the inner control points of neighbouring keys are then far
    # apart, and a shortest-arc flip of the inner slerps would make the rotation jump inside a segment.
    times = jnp.array([0.0, 1.0, 2.0, 3.0])
    q = quat.from_axis_angle(jnp.array([[0.0, 0, 1], [0, 0, 1], [1, 1, 0], [0, 1, 0]]), jnp.radians(jnp.array([0.0, 170, 120, -60])))
    M = compose_affine(jnp.ones(3), None, q, jnp.zeros((4, 3)))
    t = jnp.linspace(0.0, 3.0, 601)
    R = Rotation.from_matrix(np.asarray(kf.interpolate(times, M, t, rotation="squad"))[:, :3, :3])
    rate = (R[:-1].inv() * R[1:]).as_rotvec() / float(t[1] - t[0])
    assert np.abs(np.diff(rate, axis=0)).max() < 0.1  # (a flip jumps by more than 1)


def _qmul(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _arc(a, b, w):
    """Along the great circle from a to b (no sign flip), the two-term formula."""
    theta = np.arccos(np.clip(a @ b, -1, 1))
    return a if theta < 1e-12 else (np.sin((1 - w) * theta) * a + np.sin(w * theta) * b) / np.sin(theta)


def test_squad_reproduces_keys_and_shoemakes_formula(x64):
    # Equal durations: the controls are Shoemake's s_i = q_i exp(-(log(q_i* q_(i+1)) + log(q_i* q_(i-1)))/4);
    # written here in numpy, with scipy's rotation vectors for the logarithms (rotvec = 2 log).
    _, _, pos, q = _keys()
    times = jnp.array([0.0, 1.0, 2.0, 3.0])
    M = compose_affine(jnp.ones(3), None, q, pos)
    t = jnp.concatenate([times, jnp.linspace(0.05, 2.95, N - 4)])
    out = np.asarray(kf.interpolate(times, M, t, rotation="squad"))
    np.testing.assert_allclose(out[:4], M, atol=1e-12)
    qs = [np.asarray(q[0])]
    for k in range(1, 4):  # chain the signs
        nxt = np.asarray(q[k])
        qs.append(nxt if nxt @ qs[-1] >= 0 else -nxt)
    rot = Rotation.from_quat(np.stack(qs), scalar_first=True)
    ctrl = [qs[0]]
    for i in (1, 2):
        a = -((rot[i].inv() * rot[i + 1]).as_rotvec() + (rot[i].inv() * rot[i - 1]).as_rotvec()) / 8  # log = rotvec / 2
        ctrl.append(_qmul(qs[i], Rotation.from_rotvec(2 * a).as_quat(scalar_first=True)))  # exp(a)
    ctrl.append(qs[3])
    for s, R in zip(np.asarray(t[4:]), out[4:, :3, :3]):
        i = min(int(s), 2)
        u = s - i
        ref = _arc(_arc(qs[i], qs[i + 1], u), _arc(ctrl[i], ctrl[i + 1], u), 2 * u * (1 - u))
        np.testing.assert_allclose(R, Rotation.from_quat(ref, scalar_first=True).as_matrix(), atol=1e-12)


def test_squad_on_a_great_circle_is_slerp(x64):
    # Equal turns about one axis at equal durations: every a_i = 0 and squad is slerp.
    times = jnp.array([0.0, 1.0, 2.0, 3.0])
    q = quat.from_axis_angle(jnp.tile(jnp.array([0.3, -0.5, 0.8]), (4, 1)), jnp.array([0.0, 0.7, 1.4, 2.1]))
    M = compose_affine(jnp.ones(3), None, q, jnp.zeros((4, 3)))
    t = jnp.linspace(0, 3, N)
    np.testing.assert_allclose(kf.interpolate(times, M, t, rotation="squad"), kf.interpolate(times, M, t), atol=1e-12)
    qq, s = kf.squad_controls(times, -q)  # signs are chained and the keys normalised
    np.testing.assert_allclose(s, qq, atol=1e-15)
    with pytest.raises(ValueError, match="squad"):
        kf.interpolate(times, M, t, rotation="squad", relative=True)


# ------------------------------------------------------------------ one speed across all keys


def test_constant_speed_across_the_whole_track(x64):
    times, pos = jnp.asarray(CHAPTER_TIMES), jnp.asarray(CHAPTER_POS)
    lengths = np.asarray(kf.segment_lengths(times, pos))
    total, T = lengths.sum(), CHAPTER_TIMES[-1] - CHAPTER_TIMES[0]
    passes = CHAPTER_TIMES[0] + np.concatenate([[0.0], np.cumsum(lengths)]) / total * T  # when each key is passed
    # positions and exact velocities (forward mode, one pass: each position depends on its own time only) at the
    # pass times, and either side of a grid of times and of the passes for central differences
    h = 1e-5
    ts = np.concatenate([np.linspace(0.01, 2.99, N), passes[1:-1]])
    everywhere = jnp.asarray(np.concatenate([passes, ts + h, ts - h]))
    p, v = (np.asarray(a) for a in jax.jvp(lambda s: kf.spline(times, pos, s, constant_speed="track"), (everywhere,), (jnp.ones_like(everywhere),)))
    np.testing.assert_allclose(p[:4], CHAPTER_POS, atol=1e-9)  # the key positions, at the pass times
    ahead, behind = p[4 : 4 + len(ts)], p[4 + len(ts) :]
    np.testing.assert_allclose(np.linalg.norm(ahead - behind, axis=-1) / (2 * h), total / T, rtol=1e-5)  # one speed
    np.testing.assert_allclose(np.linalg.norm(v, axis=-1), total / T, rtol=1e-7)  # the same, exactly, passes included
    # negative control: per-segment constant speed changes speed at the keys
    per = jax.vmap(jax.jacfwd(lambda s: kf.spline(times, pos, s, constant_speed=True)))(times)
    assert np.ptp(np.linalg.norm(per, axis=-1)) > 0.5
    # the whole key matrix is reached where its position is passed
    M = compose_affine(jnp.array([[1.0, 1, 1], [2, 0.5, 1], [1, 1, 1.5], [0.5, 0.5, 0.5]]), None,
                       quat.from_axis_angle(jnp.array([[0, 0, 1.0], [0, 0, 1], [1, 1, 0], [0, 1, 0]]), jnp.array([0.0, 2.9, 2.1, -1.0])), pos)
    out = kf.interpolate(times, M, jnp.asarray(passes), constant_speed="track")
    np.testing.assert_allclose(out, M, atol=1e-9)
    with pytest.raises(ValueError, match="constant_speed"):
        kf.spline(times, pos, 0.5, constant_speed="world")


# ------------------------------------------------------------------ perspective keys (through GG III.2)


def _projective(M, omega, d_star):
    P = np.eye(4)
    P[3, :3], P[3, 3] = omega, d_star
    return P @ np.asarray(M)


def test_perspective_keys(x64):
    from gems.transform.projective_decomposition import affine_then_projective

    times, A, M, omega, d_star = _perspective_track()
    t = jnp.concatenate([times, jnp.linspace(0.05, 2.95, N - 4)])
    out = kf.interpolate(times, M, t, perspective=True)
    np.testing.assert_allclose(out[:4], M / d_star[:, None, None], atol=1e-12)  # the keys (normalised) at the key times
    # between keys: the affine factor is the affine interpolation of the keys' A / d*, Ω the linear blend, d* = 1
    f = affine_then_projective(out[4:])
    A_norm = jnp.asarray(A).at[:, :3, :].divide(jnp.asarray(d_star)[:, None, None])
    np.testing.assert_allclose(f.affine, kf.interpolate(times, A_norm, t[4:]), atol=1e-12)
    T = np.asarray(times)
    blend = np.stack([np.interp(np.asarray(t[4:]), T, c) for c in omega.T], -1)
    np.testing.assert_allclose(f.omega, blend, atol=1e-12)
    np.testing.assert_allclose(f.d_star, 1.0, atol=1e-12)
    # affine keys: the same as without the option
    np.testing.assert_allclose(kf.interpolate(times, A, t, perspective=True), kf.interpolate(times, A, t), atol=1e-13)
    with pytest.raises(ValueError, match="perspective=True"):
        kf.interpolate(times, M, t)
    # det M (4x4) of opposite signs: L and t of one key negated, not its last row (negating all of it is the same map)
    flipped = M.at[2, :3].multiply(-1.0)
    with pytest.raises(ValueError, match="opposite sign"):
        kf.interpolate(times, flipped, t, perspective=True)
    with pytest.raises(ValueError, match="singular"):
        kf.interpolate(times, M.at[1, 3].set(0.0), t, perspective=True)  # last row 0: d* = 0


# ------------------------------------------------------------------ the gem's axis problem, in general; unmatrix.c


def test_relative_euler_blend_leaves_a_general_axis(x64):
    # GG III.5, p. 122 says the relative recipe solves the axis problem. It does for a turn about a
    # coordinate axis of the first key (test above); about a general axis the Euler-angle blend of D
    # leaves it, by an amount that grows at least like the angle squared, while slerp stays on it.
    rng = np.random.default_rng(1)
    axes = rng.normal(size=(20, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    u = np.linspace(0, 1, N)
    worst = {}
    for deg in (10, 90):  # all 20 axes in one call each (eager calls in a loop cost more than the maths)
        e = np.asarray(kf.euler_from_matrix(Rotation.from_rotvec(axes * deg * DEG).as_matrix()))  # (20, 3)
        path = Rotation.from_matrix(np.asarray(kf.matrix_from_euler(u[None, :, None] * e[:, None, :])).reshape(-1, 3, 3))
        ideal = Rotation.from_rotvec((u[None, :, None] * axes[:, None, :] * deg * DEG).reshape(-1, 3))
        worst[deg] = (path * ideal.inv()).magnitude().max() / DEG
    assert 0.02 < worst[10] < 0.2
    assert worst[90] > 10
    assert worst[90] / worst[10] > 81  # faster than (90/10)²
    # slerp of the relative rotation stays on the axis at any angle
    q = quat.from_axis_angle(jnp.asarray(axes[0]), jnp.asarray(90 * DEG))
    path = np.asarray(quat.to_matrix(quat.slerp(quat.identity((), jnp.float64), q, jnp.asarray(u))))
    ideal = Rotation.from_rotvec(u[:, None] * axes[0] * 90 * DEG).as_matrix()
    np.testing.assert_allclose(path, ideal, atol=1e-12)


def test_unmatrix_gimbal_branch_uses_the_wrong_entry():
    # unmatrix.c (Graphics Gems II), at cos(ry) == 0: rx = atan2(-row[2].x, row[1].y); row[i] is row i
    # of the row-vector matrix, i.e. column i of our R. With rz = 0, R = Ry(±90°) Rx(rx) has -sin rx at
    # R[1, 2] (row[2].y) and cos rx at R[1, 1] (row[1].y): the entry should be row[2].y.
    for ry in (np.pi / 2, -np.pi / 2):
        R = Rotation.from_euler("xyz", [0.8, ry, 0.3]).as_matrix()
        row = R.T
        wrong = np.arctan2(-row[2][0], row[1][1])
        right = np.arctan2(-row[2][1], row[1][1])
        rebuilt = lambda rx: Rotation.from_euler("xyz", [rx, ry, 0.0]).as_matrix()  # noqa: E731
        assert np.abs(rebuilt(wrong) - R).max() > 0.2
        np.testing.assert_allclose(rebuilt(right), R, atol=1e-12)
    # and the branch is unreachable in double precision: cos(asin(1)) is not 0
    assert np.cos(np.arcsin(1.0)) != 0.0


# ------------------------------------------------------------------ second review: key scale, squad at the passes


def _perspective_track():
    times, A, _, _ = _keys()
    omega = np.array([[0.0, 0, 0], [0.1, -0.05, 0.2], [0.0, 0.3, -0.1], [-0.2, 0.1, 0.05]])
    d_star = np.array([1.0, 1.5, 0.8, 2.0])
    return times, A, jnp.asarray(np.stack([_projective(A[k], omega[k], d_star[k]) for k in range(4)])), omega, d_star


def test_perspective_path_does_not_depend_on_the_scale_of_a_key(x64):
    # lambda M is the same projective map as M: the interpolated path must not change, for any nonzero lambda
    # per key, negative ones included (they used to be refused as "d* of opposite sign"), from 1e-12 to 1e12.
    times, _, M, _, d_star = _perspective_track()
    t = jnp.concatenate([times, jnp.linspace(0.05, 2.95, N - 4)])
    ref = np.asarray(kf.interpolate(times, M, t, perspective=True))
    np.testing.assert_allclose(ref[:4], np.asarray(M) / d_star[:, None, None], atol=1e-12)  # keys, normalised to d* = 1
    for lam in ([2.0, 1.0, 1.0, 1.0], [1.0, -1.0, 1.0, -3.0], [1e-12, -1e12, 7.0, -1e-6]):
        scaled = jnp.asarray(np.asarray(lam)[:, None, None] * np.asarray(M))
        np.testing.assert_allclose(kf.interpolate(times, scaled, t, perspective=True), ref, atol=1e-11, err_msg=str(lam))
    # the reviewer's case: keys I and 2I are the same map, so every frame between them is I
    two = jnp.asarray(np.stack([np.eye(4), 2 * np.eye(4)] * 2))
    np.testing.assert_allclose(kf.interpolate(times, two, t, perspective=True), np.broadcast_to(np.eye(4), (N, 4, 4)), atol=1e-14)


def _body_rates_exact(times, M, ts, **opts):
    """Body angular velocity vee(Rᵀ dR/dt) at times ts, with jacfwd (exact, no differences)."""
    def f(s):
        return kf.interpolate(times, M, s, **opts)

    out, dout = jax.jvp(f, (ts,), (jnp.ones_like(ts),))  # each frame depends on its own time only: one pass
    W = np.einsum("nji,njk->nik", np.asarray(out)[:, :3, :3], np.asarray(dout)[:, :3, :3])
    return np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=-1), np.asarray(out)


def test_squad_at_one_speed_is_c1_where_the_keys_are_passed(x64):
    # constant_speed="track" passes the keys at other times than their key times; squad's control points
    # must use those pass times, or the angular velocity jumps at every pass (it jumped by 0.3 rad/s here).
    times, pos = jnp.asarray(CHAPTER_TIMES), jnp.asarray(CHAPTER_POS)
    q = quat.from_axis_angle(jnp.array([[0.0, 0, 1], [0, 0, 1], [1, 1, 0], [0, 1, 0]]), jnp.radians(jnp.array([0.0, 170, 120, -60])))
    M = compose_affine(jnp.ones(3), None, q, pos)
    lengths = np.asarray(kf.segment_lengths(times, pos))
    passes = np.concatenate([[0.0], np.cumsum(lengths)]) / lengths.sum() * 3.0
    eps = 1e-9
    ts = jnp.asarray(np.concatenate([passes[1:3] - eps, passes[1:3] + eps, passes]))
    w, out = _body_rates_exact(times, M, ts, rotation="squad", constant_speed="track")
    np.testing.assert_allclose(w[:2], w[2:4], atol=1e-6)
    # the common rate is the rotational Catmull-Rom tangent over the pass times
    keys = Rotation.from_quat(np.asarray(q), scalar_first=True)
    for j, k in enumerate((1, 2)):
        ref = ((keys[k - 1].inv() * keys[k]).as_rotvec() + (keys[k].inv() * keys[k + 1]).as_rotvec()) / (passes[k + 1] - passes[k - 1])
        np.testing.assert_allclose(w[j + 2], ref, atol=1e-8)
    # and the keys are still reached where they are passed
    np.testing.assert_allclose(out[4:], M, atol=1e-9)
