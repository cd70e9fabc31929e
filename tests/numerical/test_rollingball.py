"""Tests for gems.numerical.rollingball (GG III, II.3, Hanson: the rolling ball).

Independent references: the axis-angle formula Eq. (3) evaluated in NumPy, scipy.spatial.transform.Rotation
(scalar-first quaternions, rotation vectors, composition), scipy.linalg.expm of the Lie-algebra generators,
differential operators applied with jax.jvp (for the commutator signs of the text), the closed-form Wigner angle
of two boosts, and a pure-Python model of the behaviour of the gem's 3d.c as the design notes describe it.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from scipy.spatial.transform import Rotation

from gems.numerical import rollingball as rb
from gems.transform import quaternion as quat

R0 = 100.0
LAWS = ("atan", "linear")
matrix = jax.jit(rb.rolling_matrix, static_argnames=("law", "screen"))
quaternion = jax.jit(rb.rolling_quaternion, static_argnames=("law", "screen"))
path = jax.jit(rb.roll_path, static_argnames=("law", "screen", "frame"))
path_q = jax.jit(rb.roll_path_quaternion, static_argnames=("law", "screen", "frame"))
# jitted once here and reused: eager calls would dispatch (and compile) every primitive separately
axis = jax.jit(rb.screen_axis, static_argnames=("screen",))
angle = jax.jit(rb.roll_angle, static_argnames=("law",))
su2 = jax.jit(rb.su2, static_argnames=("law", "screen"))
o4 = jax.jit(rb.o4_rolling_matrix, static_argnames=("sign", "law", "screen"))
boost = jax.jit(rb.boost)


def increments(n=64, seed=0, scale=30.0):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 2)) * scale
    d[0] = 0.0  # a zero motion in every batch
    d[1] = (7.0, 0.0)
    d[2] = (0.0, -5.0)
    return d


def eq3(n, c, s):
    """The printed Eq. (3): rotation by the angle with cosine c and sine s about the unit axis n (NumPy)."""
    nx, ny, nz = n
    v = 1 - c
    return np.array(
        [
            [c + nx * nx * v, ny * nx * v - nz * s, nx * nz * v + ny * s],
            [ny * nx * v + nz * s, c + ny * ny * v, ny * nz * v - nx * s],
            [nz * nx * v - ny * s, nz * ny * v + nx * s, c + nz * nz * v],
        ]
    )


def eq4_printed(dx, dy, R, fix=False):
    """Eq. (4) as printed (p. 54); with fix=True the (2, 2) entry reads (dx/dr)² instead of (dy/dr)²."""
    dr = math.hypot(dx, dy)
    c, s = R / math.hypot(R, dr), dr / math.hypot(R, dr)
    a, b, v = dx / dr, dy / dr, 1 - c
    return np.array(
        [
            [c + b * b * v, -a * b * v, a * s],
            [-a * b * v, c + (a * a if fix else b * b) * v, b * s],
            [-a * s, -b * s, c],
        ]
    )


def c_model_axis(dx, dy):
    """3d.c's axis as the notes describe it: n = (+dy, dx, 0)/dr, with no guard for dr = 0 (IEEE 0/0 = NaN)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        dr = np.hypot(np.float64(dx), np.float64(dy))
        return np.array([np.float64(dy) / dr, np.float64(dx) / dr, 0.0])


def circle(rho, n=720, cw=False):
    """Closed polygonal mouse loop of radius rho starting (and ending) at the origin; CCW unless cw."""
    t = np.linspace(0.0, 2 * np.pi, n + 1) * (-1 if cw else 1)
    pts = rho * np.stack([np.cos(t) - 1.0, np.sin(t)], -1)
    area = 0.5 * n * rho * rho * math.sin(2 * math.pi / n) * (-1 if cw else 1)  # signed polygon area
    return pts, area


# ----------------------------------------------------------------------------------------------- one step
@pytest.mark.parametrize("law", LAWS)
def test_matrix_is_the_rotation_of_eqs_1_to_3(law, dtype):
    d = increments().astype(dtype)
    out = matrix(jnp.asarray(d), R0, law=law)
    assert out.dtype == dtype
    m = np.asarray(out, np.float64)
    tol = 1e-5 if dtype == jnp.float32 else 1e-13
    np.testing.assert_allclose(m @ np.swapaxes(m, 1, 2), np.broadcast_to(np.eye(3), m.shape), atol=tol)
    np.testing.assert_allclose(np.linalg.det(m), 1.0, atol=tol)
    d64 = d.astype(np.float64)
    dr = np.hypot(d64[:, 0], d64[:, 1])
    theta = np.arctan(dr / R0) if law == "atan" else dr / R0
    for k in range(len(d64)):
        n = np.array([-d64[k, 1], d64[k, 0], 0.0]) / dr[k] if dr[k] > 0 else np.array([1.0, 0.0, 0.0])
        np.testing.assert_allclose(m[k], eq3(n, np.cos(theta[k]), np.sin(theta[k])), atol=10 * tol)
    scale = np.divide(theta, dr, out=np.zeros_like(dr), where=dr > 0)
    rv = np.stack([-d64[:, 1], d64[:, 0], 0 * dr], -1) * scale[:, None]
    np.testing.assert_allclose(m, Rotation.from_rotvec(rv).as_matrix(), atol=10 * tol)


def test_gem_angle_eq2_needs_no_trigonometry(x64):
    d = jnp.asarray(increments())
    dr = np.hypot(*np.asarray(d).T)
    m = np.asarray(matrix(d, R0, law="atan"))
    np.testing.assert_allclose(m[:, 2, 2], R0 / np.sqrt(R0**2 + dr**2), rtol=1e-14)  # cos θ = R/√(R² + dr²)
    np.testing.assert_allclose(np.hypot(m[:, 0, 2], m[:, 1, 2]), dr / np.sqrt(R0**2 + dr**2), atol=1e-14)
    theta = np.asarray(angle(d, R0))
    np.testing.assert_allclose(theta, np.arctan(dr / R0), rtol=1e-14)
    # θ = arctan(dr/R) ≈ dr/R to third order: the two laws differ by (dr/R)³/3
    small = np.array([[0.5, 0.0], [1.0, 1.0], [3.0, -2.0]])
    gap = np.asarray(angle(small, R0, "linear") - angle(small, R0, "atan"))
    np.testing.assert_allclose(gap, (np.hypot(*small.T) / R0) ** 3 / 3, rtol=1e-3)


def test_printed_eq4_has_a_wrong_entry_and_the_corrected_one_is_ours(x64):
    for dx, dy in [(3.0, 4.0), (-7.0, 1.5), (10.0, -20.0)]:
        printed = eq4_printed(dx, dy, R0)
        fixed = eq4_printed(dx, dy, R0, fix=True)
        dr = math.hypot(dx, dy)
        c, s = R0 / math.hypot(R0, dr), dr / math.hypot(R0, dr)
        ref = eq3(np.array([-dy, dx, 0.0]) / dr, c, s)  # Eq. (1) substituted into Eq. (3)
        wrong = np.abs(printed - ref) > 1e-12
        assert wrong.sum() == 1 and wrong[1, 1], "only the (2, 2) entry of the printed Eq. (4) differs"
        assert np.abs(printed @ printed.T - np.eye(3)).max() > 1e-4, "the printed matrix is not orthogonal"
        np.testing.assert_allclose(fixed, ref, atol=1e-15)
        np.testing.assert_allclose(np.asarray(matrix(jnp.array([dx, dy]), R0)), fixed, atol=1e-15)


def test_axis_lies_in_the_screen_plane_perpendicular_to_the_motion(x64):
    d = jnp.asarray(increments())
    n = np.asarray(axis(d))
    moving = np.hypot(*np.asarray(d).T) > 0
    np.testing.assert_allclose(np.linalg.norm(n[moving], axis=1), 1.0, rtol=1e-14)
    assert np.all(n[:, 2] == 0)
    np.testing.assert_allclose(np.sum(n[:, :2] * np.asarray(d), axis=1), 0.0, atol=1e-12)
    np.testing.assert_array_equal(n[~moving], 0.0)
    # moving right (+x) turns about +y; moving up (+y) turns about -x
    np.testing.assert_allclose(np.asarray(axis(jnp.array([[2.0, 0.0], [0.0, 3.0]]))), [[0, 1, 0], [-1, 0, 0]])
    # the right-hand rule: the point of the ball nearest the viewer moves with the mouse
    m = np.asarray(matrix(jnp.array([[5.0, 0.0], [0.0, 5.0]]), R0))
    front = np.array([0.0, 0.0, 1.0])
    assert (m[0] @ front)[0] > 0 and (m[1] @ front)[1] > 0


def test_c_model_axis_is_eq1_with_y_down_and_nan_at_zero_motion(x64):
    d = increments()
    ours = np.asarray(axis(jnp.asarray(d), screen="y-down"))
    flipped = np.asarray(axis(jnp.asarray(d * [1.0, -1.0])))
    for k, (dx, dy) in enumerate(d):
        if dx == 0 and dy == 0:
            n = c_model_axis(dx, dy)
            assert np.isnan(n[:2]).all(), "the C code divides 0 by 0"
            with np.errstate(invalid="ignore"):
                assert np.isnan(eq3(n, 1.0, 0.0)).sum() >= 4, "and the NaN spreads into the matrix (and the object)"
            np.testing.assert_array_equal(ours[k], 0.0)
        else:
            np.testing.assert_allclose(ours[k], c_model_axis(dx, dy), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(ours, flipped, atol=1e-15)  # y-down = Eq. (1) with dy negated
    np.testing.assert_array_equal(np.asarray(matrix(jnp.zeros((2,)), R0, screen="y-down")), np.eye(3))


@pytest.mark.parametrize("law", LAWS)
def test_quaternion_and_su2_match_the_matrix_and_scipy(law, x64):
    d = jnp.asarray(increments())
    q = np.asarray(quaternion(d, R0, law=law))
    m = np.asarray(matrix(d, R0, law=law))
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(Rotation.from_quat(q, scalar_first=True).as_matrix(), m, atol=1e-14)
    np.testing.assert_allclose(np.asarray(quat.to_matrix(jnp.asarray(q))), m, atol=1e-14)
    if law == "atan":  # half-angle form of the gem's law: q ∝ (R + √(R² + dr²), -dy, dx, 0)
        dd = np.asarray(d)
        raw = np.stack([R0 + np.hypot(R0, np.hypot(*dd.T)), -dd[:, 1], dd[:, 0], 0 * dd[:, 0]], -1)
        np.testing.assert_allclose(q, raw / np.linalg.norm(raw, axis=1, keepdims=True), atol=1e-15)
    # SU(2): U (v·σ) U† = (M v)·σ
    sig = np.array([[[0, 1], [1, 0]], [[0, -1j], [1j, 0]], [[1, 0], [0, -1]]])
    u = np.asarray(su2(d, R0, law))
    np.testing.assert_allclose(u @ np.conj(np.swapaxes(u, 1, 2)), np.broadcast_to(np.eye(2), u.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(u), 1.0, atol=1e-14)
    v = np.array([0.3, -1.2, 0.7])
    lhs = u @ np.einsum("i,ijk->jk", v, sig) @ np.conj(np.swapaxes(u, 1, 2))
    np.testing.assert_allclose(lhs, np.einsum("ni,ijk->njk", m @ v, sig), atol=1e-13)
    # Eq. (8) literally: U = I cos θ/2 - i (n·σ) sin θ/2
    th = np.asarray(angle(d, R0, law))
    n = np.asarray(axis(d))
    nsig = np.einsum("ni,ijk->njk", n, sig)
    eq8 = np.cos(th / 2)[:, None, None] * np.eye(2) - 1j * np.sin(th / 2)[:, None, None] * nsig
    np.testing.assert_allclose(u, eq8, atol=1e-15)


# ------------------------------------------------------------------------------------------ dr = 0, grads
def _both_laws(d):
    return jnp.concatenate(
        [jnp.concatenate([rb.rolling_matrix(d, R0, law).ravel(), rb.rolling_quaternion(d, R0, law)]) for law in LAWS]
    )


both_laws = jax.jit(_both_laws)
both_laws_jacobian = jax.jit(jax.jacfwd(_both_laws))
both_laws_hessian = jax.jit(jax.jacrev(jax.jacfwd(_both_laws)))  # forward over reverse: both modes at once


def test_zero_motion_is_the_identity_with_finite_gradients(x64):
    z = jnp.zeros((2,))
    ident = np.concatenate([np.eye(3).ravel(), [1.0, 0, 0, 0]])
    np.testing.assert_array_equal(np.asarray(both_laws(z)), np.tile(ident, 2))
    # first and second derivatives at rest against central differences of the jitted value and Jacobian
    h, e = 1e-4, np.eye(2) * 1e-4
    jac0, hess0 = np.asarray(both_laws_jacobian(z)), np.asarray(both_laws_hessian(z))
    for i in range(2):
        fd1 = (np.asarray(both_laws(z + e[i])) - np.asarray(both_laws(z - e[i]))) / (2 * h)
        np.testing.assert_allclose(jac0[:, i], fd1, atol=1e-9)
        fd2 = (np.asarray(both_laws_jacobian(z + e[i])) - np.asarray(both_laws_jacobian(z - e[i]))) / (2 * h)
        np.testing.assert_allclose(hess0[:, :, i], fd2, atol=1e-9)
    assert np.abs(hess0).max() > 1e-5 and np.all(np.isfinite(hess0)), "second derivatives at rest: finite, not all 0"
    # the first derivatives at rest are the generators: dM/d(dx) = K_y/R, dM/d(dy) = -K_x/R, for both laws
    K = np.asarray(rb.rotation_generators())
    jac = np.asarray(both_laws_jacobian(z))
    for off in (0, 13):
        np.testing.assert_allclose(jac[off : off + 9, 0].reshape(3, 3), K[1] / R0, atol=1e-15)
        np.testing.assert_allclose(jac[off : off + 9, 1].reshape(3, 3), -K[0] / R0, atol=1e-15)
        np.testing.assert_allclose(jac[off + 9 : off + 13], [[0, 0], [0, -0.5 / R0], [0.5 / R0, 0], [0, 0]], atol=1e-15)
    # just off zero the derivatives are still finite and close to those at zero
    near = np.asarray(both_laws_jacobian(jnp.array([1e-30, 0.0])))
    np.testing.assert_allclose(near, jac, atol=1e-15)
    # the axis alone has no limit at 0; its gradient there is finite (zero), never NaN
    assert np.all(np.isfinite(np.asarray(jax.jit(jax.jacrev(rb.screen_axis))(z))))


def test_float32_jit_vmap_and_batches_agree():
    d = jnp.asarray(increments(8), jnp.float32)
    a = matrix(d, R0)
    b = jax.jit(jax.vmap(lambda x: rb.rolling_matrix(x, R0)))(d)
    assert a.dtype == jnp.float32 and a.shape == (8, 3, 3)
    np.testing.assert_allclose(np.asarray(a), np.asarray(b), atol=1e-6)
    pts = jnp.asarray(np.cumsum(increments(17, 3), 0).reshape(1, 17, 2).repeat(2, 0), jnp.float32)
    batch = path(pts, R0)
    assert batch.shape == (2, 3, 3) and batch.dtype == jnp.float32
    np.testing.assert_allclose(np.asarray(batch[0]), np.asarray(path(pts[0], R0)), atol=1e-6)
    hist = jax.jit(rb.roll_path_history)(pts, R0)
    assert hist.shape == (2, 17, 3, 3)
    np.testing.assert_allclose(np.asarray(hist[:, -1]), np.asarray(batch), atol=1e-6)
    np.testing.assert_array_equal(np.asarray(hist[:, 0]), np.broadcast_to(np.eye(3), (2, 3, 3)))


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="shape"):
        rb.rolling_matrix(jnp.zeros(3))
    with pytest.raises(ValueError, match="positive"):
        rb.rolling_matrix(jnp.ones(2), R=0.0)
    with pytest.raises(ValueError, match="law"):
        rb.rolling_matrix(jnp.ones(2), law="tan")
    with pytest.raises(ValueError, match="screen"):
        rb.rolling_quaternion(jnp.ones(2), screen="left")
    with pytest.raises(ValueError, match="frame"):
        rb.roll_path(jnp.zeros((3, 2)), frame="world")
    with pytest.raises(ValueError, match="increments"):
        rb.roll_path(jnp.zeros((1, 2)))
    with pytest.raises(ValueError, match="dr < s"):
        rb.boost(jnp.array([60.0, 80.0]), 100.0)
    with pytest.raises(ValueError, match="dr < s"):
        rb.boost_path(jnp.array([[0.0, 0.0], [1.0, 0.0], [200.0, 0.0]]), 100.0)
    with pytest.raises(ValueError, match="sign"):
        rb.o4_generators(2)
    with pytest.raises(ValueError, match="substeps"):
        rb.strokes_path(jnp.ones((2, 2)), 0)
    with pytest.raises(ValueError, match="real"):
        rb.rolling_matrix(jnp.ones(2) * 1j)
    # under jit a speed >= 1 cannot raise: it gives non-finite entries
    out = jax.jit(rb.boost)(jnp.array([80.0, 80.0]), 100.0)
    assert not np.all(np.isfinite(np.asarray(out)))


# ------------------------------------------------------------------------------------------------ paths
def test_scan_path_matches_a_python_loop_quaternions_and_scipy(x64):
    pts = jnp.asarray(np.cumsum(increments(40, 5), 0))
    incs = np.diff(np.asarray(pts), axis=0)
    mats = np.asarray(matrix(jnp.asarray(incs), R0))
    loop, body = np.eye(3), np.eye(3)
    for mk in mats:
        loop, body = mk @ loop, body @ mk
    np.testing.assert_allclose(np.asarray(path(pts, R0)), loop, atol=1e-13)
    np.testing.assert_allclose(np.asarray(path(pts, R0, frame="body")), body, atol=1e-13)
    rot = Rotation.identity()
    for q in np.asarray(quaternion(jnp.asarray(incs), R0)):
        rot = Rotation.from_quat(q, scalar_first=True) * rot  # the new increment acts after the old ones
    np.testing.assert_allclose(rot.as_matrix(), loop, atol=1e-13)
    for frame, ref in (("space", loop), ("body", body)):
        q = np.asarray(path_q(pts, R0, frame=frame))
        np.testing.assert_allclose(Rotation.from_quat(q, scalar_first=True).as_matrix(), ref, atol=1e-13)


def test_context_free_only_increments_matter(x64):
    pts = jnp.asarray(np.cumsum(increments(40, 5), 0))
    moved = np.asarray(path(pts + jnp.array([123.0, -45.0]), R0))
    np.testing.assert_allclose(moved, np.asarray(path(pts, R0)), atol=1e-13)
    p = rb.strokes_path(jnp.array([[30.0, 0.0], [0.0, -20.0]]), 4, start=(5.0, 5.0))
    assert p.shape == (9, 2)
    np.testing.assert_allclose(np.asarray(p[-1]), [35.0, -15.0])
    np.testing.assert_allclose(np.asarray(jnp.diff(p, axis=0)[:4]), np.tile([7.5, 0.0], (4, 1)))


def test_single_step_versus_x_then_y_differs_at_second_order(x64):
    errs = []
    for h in (8.0, 4.0, 2.0):
        m = np.asarray(matrix(jnp.array([[h, h], [0.0, h], [h, 0.0]]), R0, law="linear"))
        one, seq = m[0], m[1] @ m[2]
        errs.append(np.abs(one - seq).max())
        # the second-order term is half the commutator of the two first-order steps: -(h/R)²/2 K_z
        np.testing.assert_allclose((seq - one)[0, 1], 0.5 * (h / R0) ** 2, rtol=0.05)
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.05) and errs[1] / errs[2] == pytest.approx(4.0, rel=0.05)


def test_large_rotation_about_the_view_axis_by_rolling_90_degrees(x64):
    # p. 53: roll a quarter turn, turn about the former view axis, roll back
    phi, q = 0.7, R0 * np.pi / 2
    pts = rb.strokes_path(jnp.array([[0.0, q], [phi * R0, 0.0], [0.0, -q]]), 16)
    m = np.asarray(path(pts, R0, law="linear"))
    np.testing.assert_allclose(m, Rotation.from_rotvec([0.0, 0.0, phi]).as_matrix(), atol=1e-13)


# ---------------------------------------------------------------------------------------------- holonomy
RHOS = np.array([2.0, 4.0, 8.0, 5.0, 10.0])
_LOOPS = [circle(r) for r in RHOS] + [circle(r, cw=True) for r in RHOS]
LOOPS = np.stack([p for p, _ in _LOOPS])  # (10, 721, 2): CCW circles, then the same clockwise
AREAS = np.array([a for _, a in _LOOPS])


@jax.jit
def loop_results(pts):
    """Everything the loop tests need, compiled once for the one batch shape."""
    mats = {
        "atan": rb.roll_path(pts, R0, "atan"),
        "linear": rb.roll_path(pts, R0, "linear"),
        "body": rb.roll_path(pts, R0, "atan", frame="body"),
    }
    out = dict(mats)
    out.update({"hol_" + k: rb.holonomy_angle(m) for k, m in mats.items()})
    out["tilt"] = jnp.linalg.norm(rb.rotation_vector(mats["atan"])[:, :2], axis=1)
    out["thomas"] = rb.lorentz_decompose(rb.boost_path(pts, R0))[1]
    return out


@pytest.fixture(scope="module")
def loops():
    with jax.enable_x64(True):
        out = {k: np.asarray(v) for k, v in loop_results(jnp.asarray(LOOPS)).items()}
        neg = {k: np.asarray(v) for k, v in loop_results(jnp.asarray(-LOOPS)).items()}
    out["neg_body"], out["neg_hol_body"] = neg["body"], neg["hol_body"]
    return out


def test_small_circles_counter_rotate_by_minus_area_over_r2(loops):
    ccw, cw = slice(0, 3), slice(5, 8)  # rho = 2, 4, 8
    rhos, area = RHOS[:3], AREAS[ccw]
    for law in LAWS:
        ang = loops["hol_" + law][ccw]
        rel = np.abs(ang / (-area / R0**2) - 1)
        assert np.all(np.sign(ang) == -1), "a CCW loop turns the ball clockwise"
        assert np.all(rel < 2 * rhos**2 / R0**2), "relative error O(rho²/R²)"
        assert rel[1] / rel[0] == pytest.approx(4, rel=0.1) and rel[2] / rel[1] == pytest.approx(4, rel=0.1)
    # clockwise loops: the opposite sign; the body frame: the opposite sign too
    np.testing.assert_allclose(loops["hol_atan"][cw], -AREAS[cw] / R0**2, rtol=2 * (8 / R0) ** 2)
    np.testing.assert_allclose(loops["hol_body"][ccw], area / R0**2, rtol=2 * (8 / R0) ** 2)
    # the tilt away from the view axis is third order
    assert np.all(loops["tilt"][ccw] < 2 * np.pi * (rhos / R0) ** 3)
    # the notes' numbers: R = 100, rho = 5 and 10
    np.testing.assert_allclose(loops["hol_atan"][3:5], [-0.00784, -0.0312], atol=5e-5)


def test_viewpoint_sign_flip_is_the_inverse_seen_from_the_camera(loops):
    # p. 55: flipping n (equivalently the increments) and composing in the camera's own frame turns the
    # viewpoint by the inverse of the object's rotation, so the object is seen to turn exactly as before
    np.testing.assert_allclose(loops["neg_body"], np.swapaxes(loops["atan"], 1, 2), atol=1e-14)
    cw = AREAS < 0
    assert np.all(loops["neg_hol_body"][cw] < 0), "clockwise hand: clockwise viewpoint"
    assert np.all(loops["hol_atan"][cw] > 0), "clockwise hand: counter-clockwise object"


def test_thomas_precession_of_small_mouse_circles(loops):
    phi = loops["thomas"]
    rhos, area = RHOS[:3], AREAS[:3]
    rel = np.abs(phi[:3] / (area / R0**2) - 1)
    assert np.all(phi[:5] > 0), "CCW loop of boosts: CCW rotation (the opposite of the rolling ball)"
    assert np.all(rel < 2 * rhos**2 / R0**2)
    assert rel[2] / rel[1] == pytest.approx(4, rel=0.15)
    assert np.all(phi[5:] < 0), "p. 59: a clockwise mouse circle gives a clockwise spatial rotation"
    np.testing.assert_allclose(phi[9], -0.0317, atol=1e-4)  # rho = 10, s = 100, clockwise


# ------------------------------------------------------------------------------------------- Lie algebra
@jax.jit
def _op_bracket_residual(A, B, C, pts):
    """|([X_A, X_B] - X_C) f| at each point, for the differential operators X_A f(p) = (A p)·∇f(p)."""

    def f(p):
        return jnp.sin(p @ jnp.array([0.3, -0.7, 1.1, 0.4])[: p.shape[0]]) + p[0] ** 2 * p[1] + jnp.exp(0.2 * p[-1])

    def X(M, g):
        return lambda p: jax.jvp(g, (p,), (M @ p,))[1]

    def residual(p):
        return X(A, X(B, f))(p) - X(B, X(A, f))(p) - X(C, f)(p)

    return jnp.abs(jax.vmap(residual)(pts))


def _op_commutator_residual(A, B, C, pts):
    """max |([X_A, X_B] - X_C) f| over pts (one compilation per matrix size)."""
    return float(np.max(np.asarray(_op_bracket_residual(jnp.asarray(A), jnp.asarray(B), jnp.asarray(C), pts))))


def test_commutator_signs_matrices_versus_differential_operators(x64):
    K = np.asarray(rb.rotation_generators())
    Kj = jnp.asarray(K)
    pts = jnp.asarray(np.random.default_rng(1).normal(size=(2, 3)))
    for i, j, k in [(0, 1, 2), (1, 2, 0), (2, 0, 1)]:
        np.testing.assert_array_equal(K[i] @ K[j] - K[j] @ K[i], K[k])  # matrices: +
        assert _op_commutator_residual(Kj[i], Kj[j], -Kj[k], pts) < 1e-12  # Eqs. (5)–(7), operators: -
        assert _op_commutator_residual(Kj[i], Kj[j], Kj[k], pts) > 1e-3
    # K_x p is the vector field of L_x = y ∂z - z ∂y; exp(θ K_z) is the right-handed rotation about z
    p = np.array([0.2, -0.5, 0.9])
    np.testing.assert_allclose(K[0] @ p, [0.0, -p[2], p[1]])
    np.testing.assert_allclose(scipy.linalg.expm(0.4 * K[2]), Rotation.from_rotvec([0, 0, 0.4]).as_matrix(), atol=1e-15)
    # a mouse increment's matrix is the exponential of its generator
    d = np.array([6.0, -2.0])
    gen = (d[0] * K[1] - d[1] * K[0]) / R0
    np.testing.assert_allclose(scipy.linalg.expm(gen), np.asarray(matrix(jnp.asarray(d), R0, law="linear")), atol=1e-15)


def _so4_basis():
    """K_i (3-D rotations, embedded) and L_4i = x_4 ∂_i - x_i ∂_4 as matrices (e_i e_4ᵀ - e_4 e_iᵀ)."""
    K = np.zeros((3, 4, 4))
    K[:, :3, :3] = np.asarray(rb.rotation_generators())
    L4 = np.zeros((3, 4, 4))
    for i in range(3):
        L4[i, i, 3], L4[i, 3, i] = 1.0, -1.0
    return K, L4


def test_o4_printed_matrices_eq9_normalisation_and_eq10(x64):
    Gp, Gm = np.asarray(rb.o4_generators(+1)), np.asarray(rb.o4_generators(-1))
    K, L4 = _so4_basis()
    eps = np.zeros((3, 3, 3))
    for i, j, k in [(0, 1, 2), (1, 2, 0), (2, 0, 1)]:
        eps[i, j, k], eps[j, i, k] = 1, -1
    # Eq. (9) with the operator convention: L± = ½(K_i ± L_4i); the printed n·L± is 2 L∓
    Lp, Lm = 0.5 * (K + L4), 0.5 * (K - L4)
    np.testing.assert_array_equal(Gp, 2 * Lm)
    np.testing.assert_array_equal(Gm, 2 * Lp)
    for i in range(3):
        for j in range(3):
            for a in (Lp, Lm):  # first relation of Eq. (10), as matrices (+); operators carry the minus sign
                np.testing.assert_allclose(a[i] @ a[j] - a[j] @ a[i], np.einsum("k,kab->ab", eps[i, j], a), atol=1e-15)
            np.testing.assert_array_equal(Lp[i] @ Lm[j] - Lm[j] @ Lp[i], 0.0)  # the corrected second relation
    assert np.abs(Lp[0] @ Lp[1] - Lp[1] @ Lp[0]).max() > 0.1, "the second relation as printed, [L±, L±] = 0, is false"
    pts = jnp.asarray(np.random.default_rng(2).normal(size=(2, 4)))
    assert _op_commutator_residual(jnp.asarray(Lp[0]), jnp.asarray(Lp[1]), -jnp.asarray(Lp[2]), pts) < 1e-12
    # the six generators span so(4): two rolling balls reach every 4-D orientation
    assert np.linalg.matrix_rank(np.concatenate([Lp, Lm]).reshape(6, 16)) == 6


def test_o4_rolling_balls_are_rotations_that_commute(x64):
    d = jnp.asarray(increments(16, 7))
    n = np.asarray(axis(d))
    th = np.asarray(angle(d, R0))
    rp, rm = np.asarray(o4(d, R0, +1)), np.asarray(o4(d, R0, -1))
    moving = np.linalg.norm(n, axis=1) > 0
    for G, r in ((np.asarray(rb.o4_generators(1)), rp), (np.asarray(rb.o4_generators(-1)), rm)):
        nL = np.einsum("ni,iab->nab", n, G)
        np.testing.assert_allclose(nL[moving] @ nL[moving], np.broadcast_to(-np.eye(4), nL[moving].shape), atol=1e-15)
        np.testing.assert_allclose(r @ np.swapaxes(r, 1, 2), np.broadcast_to(np.eye(4), r.shape), atol=1e-14)
        np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-14)
        for k in range(len(th)):  # Eq. (11) is the exponential of θ (n·L±)
            np.testing.assert_allclose(r[k], scipy.linalg.expm(th[k] * nL[k]), atol=1e-14)
    np.testing.assert_allclose(rp[3] @ rm[5], rm[5] @ rp[3], atol=1e-15)
    assert np.abs(rp[3] @ rp[5] - rp[5] @ rp[3]).max() > 1e-3
    # the O(3,1) remark: complexified J ± iK split the Lorentz algebra into two commuting su(2)'s
    J = np.zeros((3, 4, 4))
    J[:, :3, :3] = np.asarray(rb.rotation_generators())
    B = np.zeros((3, 4, 4))
    for i in range(3):
        B[i, i, 3] = B[i, 3, i] = 1.0
    A, C = 0.5 * (J + 1j * B), 0.5 * (J - 1j * B)
    for i in range(3):
        for j in range(3):
            np.testing.assert_allclose(A[i] @ C[j] - C[j] @ A[i], 0.0, atol=1e-15)


# ------------------------------------------------------------------------------------------------ Lorentz
boost_jacobian = jax.jit(jax.jacfwd(lambda x: rb.boost(x, R0)))
boost_hessian = jax.jit(jax.jacrev(jax.jacfwd(lambda x: rb.boost(x, R0))))


def test_boost_eq12_preserves_the_form_and_is_an_exponential(x64):
    d = increments(16, 8, scale=25.0)
    lam = np.asarray(boost(jnp.asarray(d), R0))
    eta = np.diag([1.0, 1.0, -1.0])
    np.testing.assert_allclose(np.swapaxes(lam, 1, 2) @ eta @ lam, np.broadcast_to(eta, lam.shape), atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(lam), 1.0, atol=1e-13)
    np.testing.assert_array_equal(lam[0], np.eye(3))
    G = np.asarray(rb.boost_generators())
    for k in range(1, len(d)):
        dr = np.hypot(*d[k])
        xi, vhat = np.arctanh(dr / R0), d[k] / dr
        ref = np.eye(3)  # Eq. (12) literally
        ref[:2, :2] += np.outer(vhat, vhat) * (np.cosh(xi) - 1)
        ref[:2, 2] = ref[2, :2] = vhat * np.sinh(xi)
        ref[2, 2] = np.cosh(xi)
        np.testing.assert_allclose(lam[k], ref, atol=1e-13)
        np.testing.assert_allclose(lam[k], scipy.linalg.expm(xi * (vhat[0] * G[0] + vhat[1] * G[1])), atol=1e-13)
    # first and second derivatives at rest (forward over reverse) against central differences
    z, h, e = jnp.zeros(2), 1e-4, np.eye(2) * 1e-4
    jac0, hess0 = np.asarray(boost_jacobian(z)), np.asarray(boost_hessian(z))
    for i in range(2):
        np.testing.assert_allclose(jac0[..., i], (np.asarray(boost(z + e[i], R0)) - np.asarray(boost(z - e[i], R0))) / (2 * h), atol=1e-9)
        fd2 = (np.asarray(boost_jacobian(z + e[i])) - np.asarray(boost_jacobian(z - e[i]))) / (2 * h)
        np.testing.assert_allclose(hess0[..., i], fd2, atol=1e-9)
    np.testing.assert_allclose(jac0[..., 0], G[0] / R0, atol=1e-15)  # dB/d(dx) at rest = K_x/s
    assert np.abs(hess0).max() > 1e-5


def test_lorentz_commutators_as_printed_for_operators(x64):
    Bx, By, L = (jnp.asarray(g) for g in rb.boost_generators())
    pts = jnp.asarray(np.random.default_rng(3).normal(size=(2, 3)))
    assert _op_commutator_residual(L, Bx, -By, pts) < 1e-12  # [L, B_x] = -B_y
    assert _op_commutator_residual(L, By, Bx, pts) < 1e-12  # [L, B_y] = +B_x
    assert _op_commutator_residual(Bx, By, L, pts) < 1e-12  # [B_x, B_y] = +L
    assert _op_commutator_residual(Bx, By, -L, pts) > 1e-3
    np.testing.assert_array_equal(np.asarray(Bx @ By - By @ Bx), -np.asarray(L))  # matrices: the other sign


def test_wigner_angle_of_two_boosts_matches_the_closed_form(x64):
    for x1, x2, al in [(0.3, 0.5, 1.0), (1.2, 0.7, 2.5), (0.5, 0.5, -0.7), (2.0, 1.5, 3.0)]:
        u1 = np.tanh(x1) * np.array([1.0, 0.0])
        u2 = np.tanh(x2) * np.array([np.cos(al), np.sin(al)])
        lam = boost(jnp.asarray(u2), 1.0) @ boost(jnp.asarray(u1), 1.0)
        v, phi = rb.lorentz_decompose(lam)
        s1, s2, c1, c2 = np.sinh(x1 / 2), np.sinh(x2 / 2), np.cosh(x1 / 2), np.cosh(x2 / 2)
        closed = 2 * np.arctan2(np.sin(al) * s1 * s2, c1 * c2 + np.cos(al) * s1 * s2)
        assert float(phi) == pytest.approx(closed, abs=1e-12)
        # the closed loop in velocity space (rest -> u1 -> w -> rest) is the pure rotation
        back = np.asarray(boost(-v, 1.0) @ lam)
        rot = np.eye(3)
        rot[:2, :2] = [[np.cos(closed), -np.sin(closed)], [np.sin(closed), np.cos(closed)]]
        np.testing.assert_allclose(back, rot, atol=1e-12)


# --------------------------------------------------------------------------------- gradients put to work
K_STROKES, SUB = 4, 6


def _loss(strokes, target):
    m = rb.roll_path(rb.strokes_path(strokes, SUB), R0)
    return jnp.sum((m - target) ** 2)


loss_grad = jax.jit(jax.value_and_grad(_loss))
loss_batch = jax.jit(jax.vmap(_loss, in_axes=(0, None)))


def test_path_gradient_matches_finite_differences(x64):
    rng = np.random.default_rng(4)
    strokes = rng.normal(size=(K_STROKES, 2)) * 40
    target = jnp.asarray(Rotation.from_rotvec([0.2, -0.4, 0.9]).as_matrix())
    _, g = loss_grad(jnp.asarray(strokes), target)
    h = 1e-5
    e = np.eye(2 * K_STROKES).reshape(-1, K_STROKES, 2) * h
    lp = np.asarray(loss_batch(jnp.asarray(strokes + e), target))
    lm = np.asarray(loss_batch(jnp.asarray(strokes - e), target))
    fd = ((lp - lm) / (2 * h)).reshape(K_STROKES, 2)
    np.testing.assert_allclose(np.asarray(g), fd, rtol=1e-6, atol=1e-10)


def test_gradient_at_zero_motion_is_the_closed_form(x64):
    # at rest M = I and dM/d(dx_k) = K_y/R, dM/d(dy_k) = -K_x/R, so dL/d(dx_k) = -2<T, K_y>/R for every stroke
    K = np.asarray(rb.rotation_generators())
    zero = jnp.zeros((K_STROKES, 2))
    for rv in ([0.3, -0.5, 0.2], [1.0, 2.0, -0.5]):
        T = Rotation.from_rotvec(rv).as_matrix()
        _, g = loss_grad(zero, jnp.asarray(T))
        want = np.array([-2 * np.sum(T * K[1]) / R0, 2 * np.sum(T * K[0]) / R0])
        np.testing.assert_allclose(np.asarray(g), np.tile(want, (K_STROKES, 1)), atol=1e-15)
    # a pure twist about the view axis: zero motion is a critical point, the gradient vanishes exactly
    _, g = loss_grad(zero, jnp.asarray(Rotation.from_rotvec([0, 0, 1.0]).as_matrix()))
    np.testing.assert_array_equal(np.asarray(g), 0.0)


def test_huge_increments_give_the_quarter_turn_not_nan():
    # θ = arctan(dr/R) → π/2 (moving down by 3e30 px: a quarter turn about +x): the matrix depends on dxdy/R only, so dx² must not be formed unscaled (it overflows)
    d = jnp.asarray([[1e20, 0.0], [0.0, -3e30], [1e38, 1e38], [3.0, 4.0]], jnp.float32)
    m = np.asarray(matrix(d, R0), np.float64)
    assert np.all(np.isfinite(m))
    np.testing.assert_allclose(m[0], Rotation.from_rotvec([0.0, np.pi / 2, 0.0]).as_matrix(), atol=1e-6)
    np.testing.assert_allclose(m[1], Rotation.from_rotvec([np.pi / 2, 0.0, 0.0]).as_matrix(), atol=1e-6)
    np.testing.assert_allclose(m[2], Rotation.from_rotvec(np.array([-1.0, 1.0, 0.0]) * np.pi / 2 / np.sqrt(2)).as_matrix(), atol=1e-6)
    q = np.asarray(quaternion(d, R0), np.float64)
    np.testing.assert_allclose(q[0], [np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0], atol=1e-6)
    assert np.all(np.isfinite(np.asarray(o4(d, R0))))
    # only the ratio dxdy/R matters: scaling both by 2^100 changes nothing
    np.testing.assert_array_equal(np.asarray(matrix(d[3:] * 2.0**100, R0 * 2.0**100)), np.asarray(matrix(d[3:], R0)))
