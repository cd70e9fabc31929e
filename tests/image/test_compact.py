"""Tests for gems.image.compact (GG III, I.5: Compact Cubes, Moore and Warren).

References used: a pure-Python model of the gem's two-step pseudo-code (dicts and loops), brute-force nearest
grid points, NumPy group-by means, skimage's own Marching-Cubes vertices, exact distances to analytic surfaces
and dense samples of them in a ``scipy.spatial.cKDTree``, analytic areas, and Euler characteristics of
hand-built meshes.
"""

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy.spatial import cKDTree
from skimage.measure import find_contours, marching_cubes

from gems.image import compact as cc

N = 32
SHAPE = (N, N, N)
X = np.indices(SHAPE).astype(np.float64)
C0 = np.array([15.71, 15.37, 15.58])  # off-grid centre: no sample exactly on the level set


def sphere(r=10.3, c=C0):
    return np.sqrt(((X - c[:, None, None, None]) ** 2).sum(0)) - r


def torus(big=9.0, small=3.6, c=C0):
    q = np.hypot(X[0] - c[0], X[1] - c[1]) - big
    return np.hypot(q, X[2] - c[2]) - small


def gyroid(period=11.0):
    p = 2 * np.pi * (X + 0.37) / period
    return np.sin(p[0]) * np.cos(p[1]) + np.sin(p[1]) * np.cos(p[2]) + np.sin(p[2]) * np.cos(p[0])


def gaussians():
    blobs = [((10.2, 11.3, 12.1), 5.0), ((21.4, 18.2, 16.7), 5.5), ((14.3, 22.6, 21.5), 4.2)]
    return sum(np.exp(-((X - np.array(m)[:, None, None, None]) ** 2).sum(0) / (2 * s * s)) for m, s in blobs) - 0.5


FIELDS = {"sphere": sphere, "torus": torus, "gyroid": gyroid, "gaussians": gaussians}


@functools.cache
def meshes(name):
    """(marching-cubes verts, faces, compact verts, compact faces) of a named field, computed once."""
    f = FIELDS[name]()
    v, fa, _, _ = marching_cubes(f, 0.0, allow_degenerate=False)
    cv, cf = cc.compact_cubes(v, fa, SHAPE)
    return v, fa, cv, cf


def reference_compact(verts, faces):
    """The gem's pseudo-code (GG III, I.5, p. 25), literally: dicts, loops, Python floats."""
    sat = [tuple(int(math.floor(c + 0.5)) for c in p) for p in verts.tolist()]
    members = {}
    for p, g in zip(verts.tolist(), sat):
        members.setdefault(g, []).append(p)
    tris = []
    for a, b, c in faces.tolist():
        ga, gb, gc = sat[a], sat[b], sat[c]
        if len({ga, gb, gc}) == 3:
            tris.append((ga, gb, gc))
    pos = {g: tuple(sum(q[k] for q in ps) / len(ps) for k in range(3)) for g, ps in members.items()}
    return [tuple(pos[g] for g in t) for t in tris]


# ---------------------------------------------------------------------------------------------
# the per-vertex maths


def test_satellites_are_nearest_endpoints_with_a_consistent_tie_rule():
    rng = np.random.default_rng(1)
    p0 = rng.integers(0, N - 1, (2000, 3))
    axis = rng.integers(0, 3, 2000)
    t = rng.uniform(0, 1, 2000)
    t[:200] = 0.5  # exact midpoints: the tie rule
    t[200:300] = 0.0  # exactly on a grid point
    step = np.eye(3, dtype=int)[axis]
    v = p0 + t[:, None] * step
    gid = np.asarray(jax.jit(cc.satellites, static_argnums=1)(v.astype(np.float32), SHAPE))
    near = np.where((t < 0.5)[:, None], p0, p0 + step)  # brute force: the nearer endpoint, ties to the larger
    assert np.array_equal(gid, np.ravel_multi_index(near.T, SHAPE))
    # the same vertex seen from both cells that share the edge gets one answer: it is a function of the point only
    batched = jax.vmap(lambda w: cc.satellites(w, SHAPE))(jnp.stack([v, v[::-1]]).astype(jnp.float32))
    assert np.array_equal(np.asarray(batched[1]), gid[::-1])


def test_satellite_means_match_a_numpy_groupby(dtype):
    rng = np.random.default_rng(2)
    v = rng.uniform(0, 5, (500, 3))
    gid = rng.integers(0, 40, 500)
    means, counts = cc.satellite_means(jnp.asarray(v, dtype), gid, 50)
    means, counts = np.asarray(means), np.asarray(counts)
    assert means.dtype == dtype
    for g in range(50):
        sel = gid == g
        assert counts[g] == sel.sum()
        want = v[sel].mean(0) if sel.any() else np.zeros(3)
        np.testing.assert_allclose(means[g], want, rtol=1e-5 if dtype == jnp.float32 else 1e-12)


def test_collapse_faces_keeps_exactly_the_triangles_with_three_distinct_grid_points():
    gid = jnp.array([7, 7, 3, 9, 3])
    faces = jnp.array([[0, 2, 3], [0, 1, 2], [2, 4, 3], [1, 3, 4], [4, 2, 2]])
    g, keep = cc.collapse_faces(faces, gid)
    assert np.array_equal(np.asarray(g), [[7, 3, 9], [7, 7, 3], [3, 3, 9], [7, 9, 3], [3, 3, 3]])
    assert np.array_equal(np.asarray(keep), [True, False, False, True, False])


def test_edge_vertices_reproduce_skimage_marching_cubes():
    f = sphere()
    v, _, _, _ = marching_cubes(f, 0.0)
    p0, p1 = cc.edge_endpoints(v)
    assert np.array_equal(np.abs(np.asarray(p1 - p0)).sum(1), np.ones(len(v)))  # one unit edge each
    w = cc.edge_vertices(jnp.asarray(f, jnp.float32), p0, p1, 0.0)
    np.testing.assert_allclose(np.asarray(w), v, atol=2e-5)


def test_moved_points_are_differentiable_in_the_samples(x64):
    n = 6
    xg = np.indices((n, n, n)).astype(np.float64)
    field = jnp.asarray(np.sqrt(((xg - 2.4) ** 2).sum(0)) - 1.7)
    v, f, _, _ = marching_cubes(np.asarray(field), 0.0)
    p0, p1 = cc.edge_endpoints(v)
    gid = cc.satellites(v, (n, n, n))

    @jax.jit
    def moved(fld):
        return cc.satellite_means(cc.edge_vertices(fld, p0, p1, 0.0), gid, n**3)[0]

    check_grads(moved, (field,), order=1, modes=["rev"], atol=1e-5, rtol=1e-5)
    # closed form at a structured point, the plane F = x - a: every vertex sits at x = a, so d(mean x)/da = 1 and
    # the other coordinates do not move
    a = 3.3
    plane = jnp.asarray(xg[0] - a)
    vp, _, _, _ = marching_cubes(np.asarray(plane), 0.0)
    q0, q1 = cc.edge_endpoints(vp)
    gp = cc.satellites(vp, (n, n, n))
    used = np.unique(np.asarray(gp))
    jac = jax.jit(jax.jacfwd(lambda s: cc.satellite_means(cc.edge_vertices(plane - s, q0, q1, 0.0), gp, n**3)[0][used]))(0.0)
    np.testing.assert_allclose(np.asarray(jac), np.tile([1.0, 0.0, 0.0], (len(used), 1)), atol=1e-12)


def test_triangle_quality_of_known_triangles():
    v = jnp.array([[0, 0, 0], [1, 0, 0], [0.5, math.sqrt(3) / 2, 0], [0, 1, 0], [2, 0, 0]], jnp.float32)
    faces = jnp.array([[0, 1, 2], [0, 1, 3], [0, 1, 4], [3, 3, 3]])  # equilateral, right, collinear, one point
    ang, ratio = (np.asarray(a) for a in cc.triangle_quality(v, faces))
    np.testing.assert_allclose(ang, [math.pi / 3, math.pi / 4, 0.0, 0.0], atol=1e-6)
    # right isosceles: r = (2 - sqrt 2)/2, R = sqrt(2)/2, 2r/R = 2(sqrt 2 - 1)
    np.testing.assert_allclose(ratio, [1.0, 2 * (math.sqrt(2) - 1), 0.0, 0.0], atol=1e-6)


# ---------------------------------------------------------------------------------------------
# the gem's claims on analytic surfaces


def test_matches_the_pseudo_code_model():
    v, fa, cv, cf = meshes("torus")
    want = reference_compact(v.astype(np.float64), fa)
    got = [tuple(tuple(p) for p in cv[t]) for t in cf]
    assert len(got) == len(want)
    np.testing.assert_allclose(np.array(got), np.array(want), atol=1e-5)


@pytest.mark.parametrize("name", list(FIELDS))
def test_reduction_is_40_to_60_percent_and_shapes_improve(name):
    v, fa, cv, cf = meshes(name)
    face_cut, vert_cut = 1 - len(cf) / len(fa), 1 - len(cv) / len(v)
    assert 0.35 <= face_cut <= 0.65, face_cut  # gem: "40 % to 60 %" (wide tolerance)
    assert 0.35 <= vert_cut <= 0.65, vert_cut  # gem: "about 50 %" of the representation
    a0, r0 = (np.degrees(np.asarray(q)) if i == 0 else np.asarray(q) for i, q in enumerate(cc.triangle_quality(v, fa)))
    a1, r1 = (np.degrees(np.asarray(q)) if i == 0 else np.asarray(q) for i, q in enumerate(cc.triangle_quality(cv, cf)))
    assert np.percentile(a1, 5) > np.percentile(a0, 5) + 20  # the slivers are gone
    assert (a0 < 10).mean() > 0.1 and (a1 < 10).mean() < 0.005
    assert np.median(r1) > np.median(r0)


@pytest.mark.parametrize("name", list(FIELDS))
def test_tiny_and_narrow_triangles_are_a_large_share_and_all_collapse(name):
    # GG III, I.5, p. 24: tiny and narrow triangles are "up to 50 %" of the mesh. Geometric definition, independent
    # of the collapse: tiny = area under 0.05 cell^2, narrow = smallest angle under 15 degrees.
    v, fa, _, _ = meshes(name)
    ang = np.degrees(np.asarray(cc.triangle_quality(v, fa)[0]))
    area = 0.5 * np.linalg.norm(np.cross(v[fa[:, 1]] - v[fa[:, 0]], v[fa[:, 2]] - v[fa[:, 0]]), axis=1)
    bad = (ang < 15) | (area < 0.05)
    _, keep = cc.collapse_faces(fa, cc.satellites(v, SHAPE))
    keep = np.asarray(keep)
    assert 0.2 < bad.mean() <= 0.5  # a large share, within the gem's "up to 50 %"
    assert not keep[bad].any()  # every one of them collapses
    assert 0.4 <= 1 - keep.mean() <= 0.6  # and they are about half of what collapses


@pytest.mark.parametrize("name,chi", [("sphere", 2), ("torus", 0), ("gaussians", 2)])
def test_closed_surfaces_stay_closed_manifolds_of_the_same_topology(name, chi):
    v, fa, cv, cf = meshes(name)
    for faces in (fa, cf):
        assert cc.euler_characteristic(faces) == chi
        _, counts = cc.edge_face_counts(faces)
        assert np.all(counts == 2)
        assert len(cc.nonmanifold_vertices(faces)[0]) == 0


def _area(v, f):
    return 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1).sum()


def test_sphere_hausdorff_distance_and_area():
    r = 10.3
    v, fa, cv, cf = meshes("sphere")
    # dense samples of the analytic sphere (spacing about 0.08 cell)
    k = np.arange(200_000) + 0.5
    z, phi = 1 - 2 * k / len(k), math.pi * (1 + 5**0.5) * k
    s = C0 + r * np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], 1)
    tree = cKDTree(s)
    for verts, bound in ((v, 0.1), (cv, 0.3)):
        exact = np.abs(np.linalg.norm(verts - C0, axis=1) - r)
        d_to_surface = tree.query(verts)[0]
        assert np.all(d_to_surface >= exact - 1e-9) and np.max(d_to_surface - exact) < 0.06  # the tree agrees
        hausdorff = max(d_to_surface.max(), cKDTree(verts).query(s)[0].max())
        assert exact.max() < bound and hausdorff < 1.0  # surface samples lie within a triangle's size of a vertex
    area = 4 * math.pi * r * r
    assert abs(_area(v, fa) / area - 1) < 0.01 and abs(_area(cv, cf) / area - 1) < 0.03


def test_moved_points_lie_near_the_contour():
    for name in ("sphere", "torus"):  # signed distance fields: |F(g)| is the distance to the surface
        f = FIELDS[name]
        _, _, cv, _ = meshes(name)
        if name == "sphere":
            dist = np.abs(np.linalg.norm(cv - C0, axis=1) - 10.3)
        else:
            q = np.hypot(cv[:, 0] - C0[0], cv[:, 1] - C0[1]) - 9.0
            dist = np.abs(np.hypot(q, cv[:, 2] - C0[2]) - 3.6)
        assert f is not None and dist.max() < 0.3 and np.median(dist) < 0.05


def test_two_sheets_near_one_grid_point_are_fused():
    # two balls of radius 6 whose surfaces pass 0.45 cell on either side of the grid point (15, 15, 15)
    gap = 0.9
    a, b = np.array([15 - gap / 2 - 6, 15.0, 15.0]), np.array([15 + gap / 2 + 6, 15.0, 15.0])
    f = np.minimum(sphere(6.0, a), sphere(6.0, b))
    v, fa, _, _ = marching_cubes(f, 0.0)
    cv, cf = cc.compact_cubes(v, fa, SHAPE)
    assert cc.euler_characteristic(fa) == 4 and len(cc.nonmanifold_vertices(fa)[0]) == 0  # two spheres
    verts, fans = cc.nonmanifold_vertices(cf)
    assert cc.euler_characteristic(cf) == 3 and np.array_equal(fans, [2])  # one vertex shared by two sheets
    np.testing.assert_allclose(cv[verts[0]], [15, 15, 15], atol=0.05)
    # a narrower gap fuses whole edges: edges shared by four faces
    f = np.minimum(sphere(6.0, a + [0.05, 0, 0]), sphere(6.0, b - [0.05, 0, 0]))
    v, fa, _, _ = marching_cubes(f, 0.0)
    _, cf = cc.compact_cubes(v, fa, SHAPE)
    assert cc.edge_face_counts(cf)[1].max() == 4


def test_boundary_of_an_open_surface_leaves_the_grid_boundary():
    v, fa, cv, cf = meshes("gyroid")

    def on_box(p):
        return ((p <= 1e-4) | (p >= N - 1 - 1e-4)).any(1)

    for verts, faces, all_on in ((v, fa, True), (cv, cf, False)):
        e, c = cc.edge_face_counts(faces)
        b = np.unique(e[c == 1])
        assert len(b) > 100 and bool(on_box(verts[b]).all()) is all_on
    e, c = cc.edge_face_counts(cf)
    assert on_box(cv[np.unique(e[c == 1])]).mean() < 0.9


def test_invariant_to_face_order_and_to_whole_cell_translations():
    v, fa, cv, cf = meshes("torus")
    perm = np.random.default_rng(3).permutation(len(fa))
    cv2, cf2 = cc.compact_cubes(v, fa[perm], SHAPE)
    tri = lambda vv, ff: np.sort(np.round(vv[ff], 4).reshape(len(ff), -1), axis=0)
    np.testing.assert_array_equal(tri(cv, cf), tri(cv2, cf2))
    shifted = torus(c=C0 + [2, -1, 3])  # the same field moved by whole cells
    vs, fs, _, _ = marching_cubes(shifted, 0.0, allow_degenerate=False)
    cvs, cfs = cc.compact_cubes(vs, fs, SHAPE)
    np.testing.assert_allclose(tri(cvs - [2, -1, 3], cfs), tri(cv, cf), atol=2e-4)


def test_padded_version_under_jit_and_padding_do_not_change_the_result():
    v, fa, cv, cf = meshes("sphere")
    # compact_cubes pads to power-of-two capacities; here: other paddings, garbage in the padding rows
    # (the capacities of compact_cubes, so the compiled function is shared)
    cap_v, cap_f = 1 << (len(v) - 1).bit_length(), 1 << (len(fa) - 1).bit_length()
    vpad = np.concatenate([v, np.full((cap_v - len(v), 3), 3.0, np.float32)])
    fpad = np.concatenate([fa, np.zeros((cap_f - len(fa), 3), fa.dtype)])
    assert cap_v > len(v) + 30 and cap_f > len(fa) + 30
    nv, vv, nf, fv = (np.asarray(a) for a in cc.compact_padded(vpad, fpad, SHAPE, n_verts=len(v)))
    assert vv.sum() == len(cv) and fv.sum() == len(cf) and not vv[len(v):].any() and not fv[len(fa):].any()
    assert vv[nf[fv]].all() and np.all(nv[~vv] == 0)
    tri = lambda vs, fs: np.sort(np.round(vs[fs], 4).reshape(len(fs), -1), axis=0)
    np.testing.assert_array_equal(tri(nv, nf[fv]), tri(cv, cf))


def test_compact_padded_under_jit_and_vmap():
    n = 8
    xg = np.indices((n, n, n)).astype(np.float64)
    meshes_ = [marching_cubes(np.sqrt(((xg - c) ** 2).sum(0)) - 2.3, 0.0)[:2] for c in (3.4, 4.4)]  # moved by one cell
    cap = max(len(m[0]) for m in meshes_), max(len(m[1]) for m in meshes_)
    vs = np.stack([np.pad(v, ((0, cap[0] - len(v)), (0, 0))) for v, _ in meshes_])
    fs = np.stack([np.pad(f, ((0, cap[1] - len(f)), (0, 0))) for _, f in meshes_])
    nvs = jnp.array([len(v) for v, _ in meshes_])
    out = jax.jit(jax.vmap(lambda v, f, k: cc.compact_padded(v, f, (n, n, n), k)))(vs, fs, nvs)
    tri = lambda vv, ff: np.sort(np.round(vv[ff], 4).reshape(len(ff), -1), axis=0)
    for b, (v, f) in enumerate(meshes_):
        nv, vv, nf, fv = (np.asarray(a[b]) for a in out)
        cv, cf = cc.compact_cubes(v, f, (n, n, n))
        np.testing.assert_allclose(tri(nv, nf[fv]), tri(cv, cf), atol=1e-4)
    # float64 in, float64 out, the same mesh
    with jax.enable_x64(True):
        cv64, cf64 = cc.compact_cubes(meshes_[0][0].astype(np.float64), meshes_[0][1], (n, n, n))
        assert cv64.dtype == np.float64
    cv, cf = cc.compact_cubes(*meshes_[0], (n, n, n))
    np.testing.assert_array_equal(cf64, cf)
    np.testing.assert_allclose(cv64, cv, atol=1e-5)


def test_compact_squares_on_circles_and_a_figure_eight():
    yx = np.indices((48, 48)).astype(float)
    img = np.hypot(yx[0] - 23.3, yx[1] - 24.1) - 12.7
    cs = find_contours(img, 0.0)
    new = cc.compact_squares(cs, img.shape)
    assert len(cs) == len(new) == 1 and np.array_equal(new[0][0], new[0][-1])  # still one closed curve
    assert 0.2 < 1 - (len(new[0]) - 1) / (len(cs[0]) - 1) < 0.45
    dist = np.abs(np.hypot(new[0][:, 0] - 23.3, new[0][:, 1] - 24.1) - 12.7)
    assert dist.max() < 0.3
    # two circles passing 0.45 cell either side of grid point (24, 24): the compact curves touch there
    two = np.minimum(np.hypot(yx[0] - 24, yx[1] - 24 + 0.45 + 9), np.hypot(yx[0] - 24, yx[1] - 24 - 0.45 - 9)) - 9
    cs = find_contours(two, 0.0)
    new = cc.compact_squares(cs, two.shape)
    assert len(cs) == 2 and min(np.abs(p - q).sum() for p in cs[0] for q in cs[1]) > 0.8
    shared = {tuple(np.round(p, 6)) for p in new[0]} & {tuple(np.round(p, 6)) for p in new[1]}
    assert len(shared) == 1
    np.testing.assert_allclose(list(shared)[0], [24, 24], atol=0.01)


def test_degenerate_inputs():
    assert cc.compact_squares([], (8, 8)) == []
    cv, cf = cc.compact_cubes(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), (4, 4, 4))
    assert cv.shape == (0, 3) and cf.shape == (0, 3)
    # a contour exactly through grid points: the vertices are their own satellites and nothing moves
    img = np.indices((10, 10))[1].astype(float) - 4.0
    new = cc.compact_squares(find_contours(img, 0.0), img.shape)
    np.testing.assert_allclose(new[0][:, 1], 4.0)
    assert cc.euler_characteristic(np.zeros((0, 3), int)) == 0


def test_topology_tools_on_hand_built_meshes():
    tet = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    assert cc.euler_characteristic(tet) == 2 and np.all(cc.edge_face_counts(tet)[1] == 2)
    square = np.array([[0, 1, 2], [0, 2, 3]])
    assert cc.euler_characteristic(square) == 1 and sorted(cc.edge_face_counts(square)[1]) == [1, 1, 1, 1, 2]
    bowtie = np.concatenate([tet, tet + 3])  # two tetrahedra sharing vertex 3
    verts, fans = cc.nonmanifold_vertices(bowtie)
    assert cc.euler_characteristic(bowtie) == 3 and list(verts) == [3] and list(fans) == [2]
    assert len(cc.nonmanifold_vertices(tet)[0]) == 0


def test_bad_inputs():
    v = np.array([[0.5, 1.0, 1.0], [1.0, 1.5, 1.0], [1.0, 1.0, 1.5]], np.float32)
    with pytest.raises(ValueError, match="faces index"):
        cc.compact_cubes(v, np.array([[0, 1, 3]]), (4, 4, 4))
    with pytest.raises(ValueError, match="integer"):
        cc.compact_padded(v, np.array([[0.0, 1.0, 2.0]]), (4, 4, 4))
    with pytest.raises(ValueError, match="inside the grid"):
        cc.satellites(v + 3, (4, 4, 4))
    with pytest.raises(ValueError, match="entries"):
        cc.satellites(v, (4, 4))
    with pytest.raises(ValueError, match="finite"):
        cc.satellites(np.array([[np.nan, 1.0, 1.0]]), (4, 4, 4))
    with pytest.raises(ValueError, match="shape"):
        cc.triangle_quality(np.zeros((3, 2)), np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="gid must lie"):
        cc.satellite_means(v, np.array([0, 1, 64]), 64)
    with pytest.raises(ValueError, match="n_verts"):
        cc.compact_padded(v, np.array([[0, 1, 2]]), (4, 4, 4), n_verts=9)
    # found in review: these were accepted silently and gave garbage
    with pytest.raises(ValueError, match="integer"):
        cc.compact_cubes(v, np.array([[0.7, 1.2, 2.9]]), (4, 4, 4))  # was truncated to (0, 1, 2)
    with pytest.raises(ValueError, match=r"\(F, 3\)"):
        cc.compact_cubes(v, np.array([0, 1, 2]), (4, 4, 4))  # was broadcast into every padded row
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        cc.compact_squares([np.array([[0.5, 1, 1], [1, 1.5, 1], [1, 1, 1.5], [0.5, 1, 1]])], (4, 4))  # was reshaped
    with pytest.raises(ValueError, match="integer entries"):
        cc.satellites(v, (4.5, 4, 4))
    with pytest.raises(ValueError, match="2\\*\\*31"):
        cc.satellites(v, (2000, 2000, 2000))  # int32 linear indices would wrap
    with pytest.raises(ValueError, match="index the field"):
        cc.edge_vertices(np.zeros((4, 4, 4)), np.array([[3, 3, 3]]), np.array([[4, 3, 3]]))
    with pytest.raises(ValueError, match="grid edges"):
        cc.edge_endpoints(np.array([[0.3, 0.4, 1.0]]))
    with pytest.raises(ValueError, match="finite"):
        cc.triangle_quality(np.full((3, 3), np.nan), np.array([[0, 1, 2]]))
    # under jit values cannot be checked: outside points are clipped to the grid, as documented
    out = jax.jit(cc.satellites, static_argnums=1)(jnp.asarray(v + 3), (4, 4, 4))
    assert np.array_equal(np.asarray(out), [63, 63, 63])


def test_the_marching_cubes_reference_is_spelled_lorensen():
    # GG III, I.5, p. 24 writes "Lorenson and Cline"; the book's bibliography has the published spelling
    import pathlib

    bib = (pathlib.Path(__file__).resolve().parents[2] / "references.bib").read_text()
    entry = bib[bib.index("@article{lorensen1987marching") :].split("\n}\n")[0]
    assert "Lorensen, William E." in entry and "Lorenson" not in entry
    assert "Lorensen" in marching_cubes.__doc__ and "Lorenson" not in marching_cubes.__doc__  # scikit-image agrees


def test_topology_equals_vtk_vertex_clustering_on_the_dual_grid():
    # Compact Cubes is vertex clustering in unit bins centred on the grid points: VTK's vtkQuadricClustering with
    # those bins (an independent implementation, after Rossignac-Borrel and Lindstrom) must give the same triangles
    from vtkmodules.util.numpy_support import vtk_to_numpy

    from benchmarks.bench_compact import vtk_grid_clustering

    v, fa, cv, cf = meshes("gyroid")
    qc = vtk_grid_clustering(v, fa)
    qc.Update()
    out = qc.GetOutput()
    pts = vtk_to_numpy(out.GetPoints().GetData())
    tri = vtk_to_numpy(out.GetPolys().GetConnectivityArray()).reshape(-1, 3)
    assert np.array_equal(vtk_to_numpy(out.GetPolys().GetOffsetsArray()), np.arange(0, 3 * len(tri) + 1, 3))
    theirs = np.ravel_multi_index(np.floor(pts + 0.5).astype(int).T, SHAPE)[tri]
    g, keep = cc.collapse_faces(fa, cc.satellites(v, SHAPE))
    ours = np.asarray(g)[np.asarray(keep)]
    assert len(pts) == len(cv)
    np.testing.assert_array_equal(np.unique(np.sort(theirs, 1), axis=0), np.unique(np.sort(ours, 1), axis=0))
    assert len(theirs) == len(ours) == len(cf)


def test_skimage_marching_cubes_leaves_no_cracks_even_on_noise():
    # why the gem's remark on cracks of the 1987 table (p. 24) cannot be reproduced with scikit-image: both of
    # its methods give meshes whose only boundary edges lie on the faces of the box, even for random samples
    f = np.random.default_rng(4).standard_normal((20, 20, 20))
    for method in ("lewiner", "lorensen"):
        v, fa, _, _ = marching_cubes(f, 0.0, method=method)
        e, count = cc.edge_face_counts(fa)
        b = v[np.unique(e[count == 1])]
        assert count.max() == 2 and len(b) > 100
        assert ((b <= 1e-4) | (b >= 19 - 1e-4)).any(axis=1).all()


def _face_pairs_1987(positive, face):
    """Which crossing edges of one cube face the 1987 Marching-Cubes table joins (a model of its described rule).

    Lorensen and Cline reduce the 256 sign patterns to 15 cases by symmetry *and complement*: the "marked" corners
    are the positive ones when at most four are positive, the negative ones otherwise, and on a face with two
    diagonal marked corners every one of the 15 cases cuts each marked corner off separately.
    ``positive``: dict corner -> bool for the cube's eight corners; ``face``: its four corners in cyclic order.
    """
    k = sum(positive.values())
    marked = [positive[c] if k <= 4 else not positive[c] for c in face]
    edges = [frozenset((face[i], face[(i + 1) % 4])) for i in range(4)]  # edge i joins corners i and i + 1
    crossing = [edges[i] for i in range(4) if marked[i] != marked[(i + 1) % 4]]
    if len(crossing) == 2:
        return {frozenset(crossing)}
    if len(crossing) == 4:  # ambiguous face: the two edges around each marked corner are joined
        i = marked.index(True)
        return {frozenset((edges[i - 1], edges[i])), frozenset((edges[(i + 1) % 4], edges[(i + 2) % 4]))}
    return set()


def test_the_1987_table_cracks_on_an_ambiguous_face_and_skimage_does_not():
    # GG III, I.5, p. 24 (after Durst 1988): two cubes sharing the face x = 1 with diagonal positive corners
    # (1,0,0), (1,1,1). Cube A (x in 0..1) has no other positive corner (2 positive: positives are marked); cube B
    # (x in 1..2) has its four far corners positive (6 positive: by complement the negatives are marked)
    pos = {(1, 0, 0), (1, 1, 1)} | {(2, y, z) for y in (0, 1) for z in (0, 1)}
    face = [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)]
    cube = lambda x0: {(x, y, z): (x, y, z) in pos for x in (x0, x0 + 1) for y in (0, 1) for z in (0, 1)}
    a, b = _face_pairs_1987(cube(0), face), _face_pairs_1987(cube(1), face)
    assert len(a) == len(b) == 2 and a.isdisjoint(b)  # same four face points, joined differently: a hole
    # a face that is not ambiguous is joined the same way from both sides (no crack), the negative control
    pos2 = {(1, 0, 0), (1, 1, 0)} | {(2, y, z) for y in (0, 1) for z in (0, 1)}
    cube2 = lambda x0: {(x, y, z): (x, y, z) in pos2 for x in (x0, x0 + 1) for y in (0, 1) for z in (0, 1)}
    assert _face_pairs_1987(cube2(0), face) == _face_pairs_1987(cube2(1), face)
    # scikit-image's "lorensen" method (Lewiner's 256-entry classic table) closes the same configuration
    vol = np.array([[[1.0 if (x, y, z) in pos else -1.0 for z in (0, 1)] for y in (0, 1)] for x in (0, 1, 2)])
    for method in ("lewiner", "lorensen"):
        v, fa, _, _ = marching_cubes(vol, 0.0, method=method)
        e, count = cc.edge_face_counts(fa)
        inner = np.isclose(v[e[count == 1]][..., 0], 1.0).all(axis=1)  # a boundary edge lying in the shared face
        assert not inner.any(), method
