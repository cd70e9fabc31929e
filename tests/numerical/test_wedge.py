"""Tests for gems.numerical.wedge (GG III, II.8, Goldman: cross product in four dimensions and beyond).

References independent of the module: exact ``fractions.Fraction`` determinants on integer inputs, ``numpy.cross``,
NumPy norms and angles, ``scipy.stats.special_ortho_group`` rotations, and the identities of the gem.
"""

from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy.stats import special_ortho_group

from gems.numerical import wedge as W
from tests.exact import fraction_det

DIMS = (3, 4, 7)


class J:
    """The module's functions jitted once: a compiled program per shape costs far less than eager op-by-op dispatch
    (the eager path is compared with these in test_jit_and_vmap_agree_with_eager and used by the bad-input tests)."""

    wedge = staticmethod(jax.jit(W.wedge))
    cross_nd = staticmethod(jax.jit(W.cross_nd))
    cross_nd_rowform = staticmethod(jax.jit(W.cross_nd_rowform))
    wedge_to_cross3 = staticmethod(jax.jit(W.wedge_to_cross3))
    bivector_components = staticmethod(jax.jit(W.bivector_components))
    contract = staticmethod(jax.jit(W.contract))
    row_contract = staticmethod(jax.jit(W.row_contract))
    gram_volume = staticmethod(jax.jit(W.gram_volume))


def frac_cross(vs):
    """Exact generalised cross product: c_i = det[v_1; ...; v_{n-1}; e_i] (Fraction)."""
    n = len(vs[0])
    return [fraction_det([list(v) for v in vs] + [[int(i == j) for j in range(n)]]) for i in range(n)]


def rng(seed=0):
    return np.random.default_rng(seed)


# ---------------------------------------------------------------- exact references on integer inputs


@pytest.mark.parametrize("n", DIMS)
def test_cross_nd_equals_exact_cofactor_determinants_and_gram_volume(n, x64):
    r = rng(n)
    vs = r.integers(-9, 10, size=(20, n - 1, n))
    got = np.asarray(J.cross_nd(jnp.asarray(vs, jnp.float64)))
    for k in range(len(vs)):
        exact = frac_cross(vs[k])
        # rounds to the exact value; bit-exact where the minors are at most 3 x 3 (Leibniz formula, n <= 4)
        assert [Fraction(int(round(x))) for x in got[k]] == exact
        scale = max(1.0, float(max(abs(c) for c in exact)))
        assert np.max(np.abs(got[k] - np.array([float(c) for c in exact]))) <= (0 if n <= 4 else 1e-12 * scale)
        gram = fraction_det([[sum(Fraction(int(a)) * int(b) for a, b in zip(p, q)) for q in vs[k]] for p in vs[k]])
        assert sum(c * c for c in exact) == gram  # |c|^2 = det(V V^T), exactly
        assert all(sum(c * int(x) for c, x in zip(exact, v)) == 0 for v in vs[k])  # orthogonal, exactly
        assert fraction_det([list(map(int, v)) for v in vs[k]] + [exact]) == gram  # positively oriented frame


@pytest.mark.parametrize("n", DIMS)
def test_wedge_entries_are_the_bivector_components_exactly(n, x64):
    r = rng(10 + n)
    u, v = r.integers(-50, 51, size=(2, 30, n))
    m = np.asarray(J.wedge(jnp.asarray(u, jnp.float64), jnp.asarray(v, jnp.float64)))
    ref = np.einsum("bi,bj->bij", u, v) - np.einsum("bj,bi->bij", u, v)
    assert np.array_equal(m, ref)
    i, j = np.triu_indices(n, 1)
    comps = np.asarray(J.bivector_components(m))
    assert comps.shape == (30, n * (n - 1) // 2)
    assert np.array_equal(comps, u[:, i] * v[:, j] - u[:, j] * v[:, i])
    # |u ^ v|^2 = |u|^2 |v|^2 - (u.v)^2 (Lagrange), exactly in integers
    lhs = np.sum(m.astype(np.int64) ** 2, axis=(1, 2)) // 2
    assert np.array_equal(lhs, np.sum(u * u, 1) * np.sum(v * v, 1) - np.sum(u * v, 1) ** 2)


def test_independent_entries_equal_n_only_for_0_and_3():
    assert [n for n in range(100) if n * (n - 1) // 2 == n] == [0, 3]
    assert W.bivector_components(jnp.zeros((4, 4))).shape == (6,)


# ---------------------------------------------------------------- three dimensions


def test_wedge_and_cross_nd_reproduce_numpy_cross_with_the_right_sign(dtype):
    r = rng(1)
    u, v = r.standard_normal((2, 500, 3))
    ref = np.cross(u, v)
    tol = 1e-5 if dtype == jnp.float32 else 1e-12
    a = J.wedge_to_cross3(J.wedge(jnp.asarray(u, dtype), jnp.asarray(v, dtype)))
    b = J.cross_nd(jnp.asarray(np.stack([u, v], 1), dtype))
    assert a.dtype == dtype and b.dtype == dtype
    np.testing.assert_allclose(np.asarray(a), ref, atol=tol)
    np.testing.assert_allclose(np.asarray(b), ref, atol=tol)
    # sign convention fixed on the basis: e_x x e_y = e_z, in every form
    e = jnp.eye(3, dtype=dtype)
    assert np.array_equal(np.asarray(J.cross_nd(e[:2])), [0, 0, 1])
    assert np.array_equal(np.asarray(J.cross_nd_rowform(e[:2])), [0, 0, 1])
    assert np.array_equal(np.asarray(J.wedge_to_cross3(J.wedge(e[0], e[1]))), [0, 0, 1])


def test_3d_identities_of_the_gem(x64):
    r = rng(2)
    u, v, w = r.standard_normal((3, 200, 3))
    dot = lambda a, b: np.sum(a * b, -1, keepdims=True)
    np.testing.assert_allclose(np.cross(np.cross(u, v), w), dot(w, u) * v - dot(w, v) * u, atol=1e-12)
    # the book's row form of Eq. (1) is the same vector as (u x v) x w
    np.testing.assert_allclose(np.asarray(J.row_contract(w, J.wedge(u, v))), np.cross(np.cross(u, v), w), atol=1e-12)


def test_mirror_flips_the_cross_product_but_not_the_wedge(x64):
    # reflection in the plane of u, v (normal n): (Mu) x (Mv) = u x v = -M (u x v)
    r = rng(3)
    u, v = r.standard_normal((2, 3))
    nrm = np.cross(u, v) / np.linalg.norm(np.cross(u, v))
    mir = np.eye(3) - 2 * np.outer(nrm, nrm)
    c = np.asarray(J.cross_nd(np.stack([mir @ u, mir @ v])))
    np.testing.assert_allclose(c, np.cross(u, v), atol=1e-12)
    np.testing.assert_allclose(c, -mir @ np.cross(u, v), atol=1e-12)
    # the wedge is a tensor: it transforms as M (u ^ v) M^T for the mirror too
    np.testing.assert_allclose(np.asarray(J.wedge(mir @ u, mir @ v)), mir @ np.asarray(J.wedge(u, v)) @ mir.T, atol=1e-12)


# ---------------------------------------------------------------- identities in n dimensions


@jax.jit
def _identity_residuals(u, v, w, s, t, c):
    """Every identity of the gem as a residual array (all should be ~0), in one compiled program per shape."""
    uv, vu = W.wedge(u, v), W.wedge(v, u)
    d = lambda a, b: jnp.sum(a * b, -1, keepdims=True)
    return {
        "anticommutative": uv + vu,
        "antisymmetric": jnp.swapaxes(uv, -1, -2) + uv,
        "u^u = 0": W.wedge(u, u),
        "linear (2nd)": W.wedge(u, c * v) - c[..., None] * uv,
        "linear (1st)": W.wedge(c * u, v) - c[..., None] * uv,
        "distributive": W.wedge(u, v + w) - uv - W.wedge(u, w),
        "Eq. (1), column form": W.contract(uv, w) - (d(v, w) * u - d(u, w) * v),
        "Eq. (1), row form": W.row_contract(w, uv) - (d(w, u) * v - d(w, v) * u),
        "row = -column": W.row_contract(w, uv) + W.contract(uv, w),
        "Jacobi": W.contract(W.wedge(v, w), u) + W.contract(W.wedge(w, u), v) + W.contract(uv, w),
        "Lagrange": jnp.einsum("bi,bij,bj->b", s, uv, t) - (d(s, u) * d(t, v) - d(s, v) * d(t, u))[:, 0],
        "(u^v)u": W.contract(uv, u) - (d(u, u) * (-v) + d(u, v) * u),
        "u (u^v) u^t = 0": jnp.einsum("bi,bij,bj->b", u, uv, u),
        "wedge_norm = gram_volume": W.wedge_norm(uv) - W.gram_volume(jnp.stack([u, v], 1)),
    }, W.wedge_norm(uv), jnp.einsum("bi,bij,bj->b", u, uv, v)


@pytest.mark.parametrize("n", (2, 3, 4, 5, 7))
def test_wedge_identities_in_n_dimensions(n, x64):
    # vectors of R^n as the vectors of R^7 with 7 - n zero coordinates: every identity holds in that subspace,
    # and all dimensions share one compiled program (the true n-D shapes are exercised by the exact tests)
    r = rng(20 + n)
    x = np.zeros((5, 64, 7))
    x[..., :n] = r.standard_normal((5, 64, n))
    u, v, w, s, t = (jnp.asarray(y) for y in x)
    c = jnp.asarray(r.standard_normal(64)[:, None])
    res, norm, sandwich = _identity_residuals(u, v, w, s, t, c)
    for name, e in res.items():
        assert float(jnp.max(jnp.abs(e))) < 1e-11, name
    # |u ^ v| = |u||v| sin(angle), with the angle from NumPy; u^T (u ^ v) v = |u|^2 |v|^2 sin^2 (p. 86)
    u, v = np.asarray(u), np.asarray(v)
    un, vn = np.linalg.norm(u, axis=-1), np.linalg.norm(v, axis=-1)
    ang = np.arccos(np.clip(np.sum(u * v, -1) / (un * vn), -1, 1))
    np.testing.assert_allclose(np.asarray(norm), un * vn * np.sin(ang), rtol=1e-9)
    np.testing.assert_allclose(np.asarray(sandwich), (un * vn * np.sin(ang)) ** 2, rtol=1e-8)


@pytest.mark.parametrize("n", (3, 4, 5))
def test_wedge_is_not_associative(n, x64):
    u, v, w = (jnp.asarray(x) for x in rng(30 + n).standard_normal((3, n)))
    # u (v ^ w) versus (u ^ v) w^T, in the book's row form (p. 85)
    assert not np.allclose(np.asarray(J.row_contract(u, J.wedge(v, w))), np.asarray(J.contract(J.wedge(u, v), w)))


def test_plane_normal_test_recognises_normals(x64):
    r = rng(4)
    u, v = r.standard_normal((2, 5))
    q, _ = np.linalg.qr(np.stack([u, v, *r.standard_normal((3, 5))], 1))
    normals, inside = q[:, 2:].T, r.standard_normal(5)
    m = J.wedge(u, v)
    assert np.all(np.abs(np.asarray(J.contract(m, normals))) < 1e-12)
    assert np.linalg.norm(np.asarray(J.contract(m, inside))) > 1e-3
    # the 3-D test of p. 86: w x (u x v) = 0 iff w is perpendicular to u and v (exact, on integers)
    u3, v3 = np.array([1, 2, 3]), np.array([-2, 0, 5])
    c3 = np.asarray(J.cross_nd(jnp.asarray(np.stack([u3, v3]), jnp.float64))).round().astype(int)
    for w in (c3, -3 * c3, np.array([1, 0, 0]), u3, u3 + c3):
        perpendicular = w @ u3 == 0 and w @ v3 == 0
        assert (not np.any(np.cross(w, c3))) == perpendicular, w


@pytest.mark.parametrize("n", (4, 7))
def test_rotation_equivariance_and_reflection_sign(n, x64):
    qs = special_ortho_group.rvs(n, size=8, random_state=5 + n)
    r = rng(40 + n)
    u, v = r.standard_normal((2, 8, n))
    vs = r.standard_normal((8, n - 1, n))
    rot = lambda q, x: np.einsum("bij,b...j->b...i", q, x)
    m = np.asarray(J.wedge(u, v))
    np.testing.assert_allclose(np.asarray(J.wedge(rot(qs, u), rot(qs, v))), qs @ m @ np.swapaxes(qs, 1, 2), atol=1e-12)
    c = np.asarray(J.cross_nd(vs))
    np.testing.assert_allclose(np.asarray(J.cross_nd(rot(qs, vs))), rot(qs, c), atol=1e-10)
    refl = qs @ np.diag([-1.0] + [1.0] * (n - 1))  # det = -1
    np.testing.assert_allclose(np.asarray(J.cross_nd(rot(refl, vs))), -rot(refl, c), atol=1e-10)
    np.testing.assert_allclose(np.asarray(J.wedge(rot(refl, u), rot(refl, v))), refl @ m @ np.swapaxes(refl, 1, 2), atol=1e-12)


@pytest.mark.parametrize("n", (2, 4, 7))
def test_cross_nd_orthogonal_multilinear_alternating_oriented(n, x64):
    r = rng(50 + n)
    vs = r.standard_normal((16, n - 1, n))
    c = np.asarray(J.cross_nd(vs))
    assert np.all(np.abs(np.einsum("bki,bi->bk", vs, c)) < 1e-11)
    np.testing.assert_allclose(np.linalg.det(np.concatenate([vs, c[:, None]], 1)), np.sum(c * c, 1), rtol=1e-9)
    np.testing.assert_allclose(np.sum(c * c, 1), np.linalg.det(vs @ np.swapaxes(vs, 1, 2)), rtol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(c, axis=1), np.asarray(J.gram_volume(vs)), rtol=1e-9)
    # multilinear in the first vector
    a, b = r.standard_normal((2, 16, n))
    va, vb = vs.copy(), vs.copy()
    va[:, 0], vb[:, 0] = a, b
    vab = vs.copy()
    vab[:, 0] = 2 * a - 3 * b
    np.testing.assert_allclose(np.asarray(J.cross_nd(vab)), 2 * np.asarray(J.cross_nd(va)) - 3 * np.asarray(J.cross_nd(vb)), atol=1e-10)
    # the row form differs by (-1)^(n-1)
    np.testing.assert_allclose(np.asarray(J.cross_nd_rowform(vs)), (-1) ** (n - 1) * c, atol=1e-12)
    if n > 2:  # alternating: swapping two vectors flips the sign, a repeated vector gives zero
        sw = vs[:, [1, 0, *range(2, n - 1)]]
        np.testing.assert_allclose(np.asarray(J.cross_nd(sw)), -c, atol=1e-10)
        rep = vs.copy()
        rep[:, 1] = rep[:, 0]
        assert np.all(np.abs(np.asarray(J.cross_nd(rep))) < 1e-10)


def test_row_form_sign_in_4d_on_the_basis():
    e = jnp.eye(4)
    assert np.array_equal(np.asarray(W.cross_nd(e[:3])), [0, 0, 0, 1])  # det[e1, e2, e3, e4] = +1
    assert np.array_equal(np.asarray(W.cross_nd_rowform(e[:3])), [0, 0, 0, -1])


# ---------------------------------------------------------------- degenerate and bad inputs


def test_degenerate_inputs_give_zero_not_nan():
    u = jnp.array([1.0, -2.0, 3.0, 0.5])
    assert np.array_equal(np.asarray(W.wedge(u, -2.5 * u)), np.zeros((4, 4)))
    assert float(W.wedge_norm(W.wedge(u, 2 * u))) == 0.0
    assert np.array_equal(np.asarray(W.cross_nd(jnp.stack([u, 2 * u, u + 1]))), np.zeros(4))
    assert float(W.gram_volume(jnp.stack([u, 2 * u]))) == 0.0
    g = jax.jit(jax.grad(lambda a: W.wedge_norm(W.wedge(a, 2 * a))))(u)
    assert np.array_equal(np.asarray(g), np.zeros(4))


def test_norms_propagate_nan_and_inf_and_do_not_overflow_in_float32():
    # NaN must not be swallowed by the zero-guard of the square root (it returned 0 before the review)
    assert np.isnan(float(W.wedge_norm(jnp.full((3, 3), jnp.nan))))
    assert np.isnan(float(W.gram_volume(jnp.array([[jnp.nan, 0.0, 0.0], [0.0, 1.0, 0.0]]))))
    assert float(W.wedge_norm(jnp.array([[0.0, jnp.inf], [-jnp.inf, 0.0]]))) == np.inf
    # entries whose squares overflow (1e40) or underflow (1e-48) in float32, while the norms are representable
    for big in (1e20, 1e-24):
        m = jnp.array([[0.0, big, 0.0], [-big, 0.0, 0.0], [0.0, 0.0, 0.0]], jnp.float32)
        assert np.isclose(float(W.wedge_norm(m)), big, rtol=1e-6)
    for s in (1e15, 1e-15):  # Gram entries 1e30 (fine) but det 1e60 overflows; 1e-60 underflows
        vs = jnp.array([[s, 0.0, 0.0], [0.0, s, 0.0]], jnp.float32)
        assert np.isclose(float(W.gram_volume(vs)), s * s, rtol=1e-6)
    assert float(W.gram_volume(jnp.zeros((0, 3)))) == 1.0  # the empty product


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="broadcast"):
        W.wedge(jnp.ones((2, 3)), jnp.ones((5, 3)))
    with pytest.raises(ValueError, match="broadcast"):
        W.tensor(jnp.ones((2, 3)), jnp.ones((5, 3)))
    with pytest.raises(ValueError, match="same dimension"):
        W.wedge(jnp.ones(3), jnp.ones(4))
    with pytest.raises(ValueError, match="vectors"):
        W.wedge(1.0, 2.0)
    with pytest.raises(ValueError, match=r"\(\.\.\., n-1, n\)"):
        W.cross_nd(jnp.ones((3, 3)))
    with pytest.raises(ValueError, match=r"\(\.\.\., n-1, n\)"):
        W.cross_nd(jnp.ones(4))
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 3\)"):
        W.wedge_to_cross3(jnp.ones((4, 4)))
    with pytest.raises(ValueError, match=r"\(\.\.\., n, n\)"):
        W.wedge_norm(jnp.ones((3, 4)))
    with pytest.raises(ValueError):
        W.contract(jnp.ones((3, 3)), jnp.ones(4))
    with pytest.raises(ValueError, match="real"):
        W.wedge(jnp.ones(3) * 1j, jnp.ones(3))


# ---------------------------------------------------------------- jit, vmap, gradients

_cross_jit = jax.jit(W.cross_nd)
_wedge_jit = jax.jit(W.wedge)


def test_jit_and_vmap_agree_with_eager(x64):
    r = rng(6)
    vs = jnp.asarray(r.standard_normal((10, 3, 4)))
    np.testing.assert_allclose(np.asarray(_cross_jit(vs)), np.asarray(W.cross_nd(vs)), atol=1e-13)
    np.testing.assert_allclose(np.asarray(jax.vmap(W.cross_nd)(vs)), np.asarray(W.cross_nd(vs)), atol=1e-13)
    u, v = vs[:, 0], vs[:, 1]
    np.testing.assert_allclose(np.asarray(jax.vmap(_wedge_jit)(u, v)), np.asarray(W.wedge(u, v)), atol=0)
    # broadcasting: one u against a batch of v
    np.testing.assert_allclose(np.asarray(W.wedge(u[0], v)), np.asarray(W.wedge(jnp.broadcast_to(u[0], v.shape), v)))


def test_gradients_at_generic_and_structured_points(x64):
    r = rng(7)
    area = jax.jit(lambda u, v: W.wedge_norm(W.wedge(u, v)))
    e = jnp.eye(5)
    for u, v in [(jnp.asarray(r.standard_normal(5)), jnp.asarray(r.standard_normal(5))), (e[0], e[1])]:
        check_grads(area, (u, v), order=1, modes=("fwd", "rev"))
    # d|u ^ v|/du at the basis: (|v|^2 u - (u.v) v)/|u ^ v| = e_0
    np.testing.assert_allclose(np.asarray(jax.grad(area)(e[0], e[1])), np.asarray(e[0]), atol=1e-14)
    f4 = jax.jit(lambda vs: W.cross_nd(vs) @ jnp.arange(1.0, 5.0))  # 3 x 3 minors: Leibniz formula
    for vs in [jnp.asarray(r.standard_normal((3, 4))), jnp.eye(4)[:3]]:
        check_grads(f4, (vs,), order=1, modes=("fwd", "rev"))
    # 4 x 4 minors go through LU; at the basis most of them are singular, and the derivative is still right
    f5 = jax.jit(lambda vs: W.cross_nd(vs) @ jnp.arange(1.0, 6.0))
    check_grads(f5, (e[:4],), order=1, modes=("rev",))
    check_grads(jax.jit(W.gram_volume), (e[:3],), order=1, modes=("rev",))


def test_tensor_product_row_and_column_forms_and_noncommutativity():
    u, v, w = jnp.array([1.0, 2.0, -1.0, 3.0]), jnp.array([0.0, 1.0, 4.0, -2.0]), jnp.array([2.0, -1.0, 1.0, 1.0])
    t = W.tensor(u, v)
    assert np.array_equal(np.asarray(t), np.outer(np.asarray(u), np.asarray(v)))
    assert np.array_equal(np.asarray(w @ t), float(w @ u) * np.asarray(v))  # the book's row form, p. 84
    assert np.array_equal(np.asarray(t @ w), float(v @ w) * np.asarray(u))  # the column form
    assert not np.array_equal(np.asarray(t), np.asarray(W.tensor(v, u)))
    assert np.array_equal(np.asarray(W.wedge(u, v)), np.asarray(t - W.tensor(v, u)))


def test_cross_length_identity_needs_the_square():
    # p. 85 prints |u x v| = |u|^2 |v|^2 sin^2; with u = (1, 0, 0), v = (1, 2, 0): |u x v| = 2, the right side 4
    u, v = np.array([1, 0, 0]), np.array([1, 2, 0])
    c = np.asarray(W.cross_nd(jnp.asarray(np.stack([u, v]), jnp.float32)))
    rhs = Fraction(int(u @ u) * int(v @ v) - int(u @ v) ** 2)  # |u|^2 |v|^2 sin^2, exactly
    assert Fraction(int(c @ c)) == rhs == 4
    assert float(np.sqrt(c @ c)) == 2.0 != float(rhs)
