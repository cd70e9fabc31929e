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
    check_grads(lambda m, s: kf.interpolate(times, m, s, constant_speed=True), (top, t), order=1, modes=["fwd"])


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
