"""Tests of gems.image.scallops (GG III, I.9): raster fill + one erosion pass gives the union's envelope."""

from __future__ import annotations

import itertools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import ndimage as ndi
from skimage import draw
from skimage.segmentation import find_boundaries

from gems.image import scallops as sc

CROSS = ndi.generate_binary_structure(2, 1)
BOOK_CIRCLES = [(5, 5, 6), (15, 12, 7), (28, 6, 5)]  # the test input suggested in scallops8.c


def _random_circles(rng, n, size=64, rmax=12):
    c = rng.integers(-4, size + 4, (n, 2))
    r = rng.integers(0, rmax + 1, n)
    return c.astype(np.int32), r.astype(np.int32)


# ---------------------------------------------------------------------------------- the erosion


def test_erosion_equals_scipy_and_skimage_exhaustively_on_tiny_frames():
    """All 4096 Boolean 3 x 4 frames in one call against scipy (both borders, one stacked erosion whose structure
    has no extent along the stack); all 512 frames of 3 x 3 against skimage's find_boundaries."""
    frames = np.array(list(itertools.product([False, True], repeat=12))).reshape(-1, 3, 4)
    for border, value in (("open", 1), ("closed", 0)):
        ref = frames & ~ndi.binary_erosion(frames, CROSS[None], border_value=value)
        assert np.array_equal(np.asarray(sc.erode4_boundary(frames, border)), ref), border
    small = np.array(list(itertools.product([False, True], repeat=9))).reshape(-1, 3, 3)
    fb = np.array([find_boundaries(f, connectivity=1, mode="inner") for f in small])
    assert np.array_equal(np.asarray(sc.erode4_boundary(small, "open")), fb)


def test_erosion_of_random_composited_discs_matches_references():
    rng = np.random.default_rng(0)
    for _ in range(6):
        m = np.zeros((64, 64), bool)
        for _ in range(rng.integers(1, 12)):
            m[draw.disk(tuple(rng.uniform(-5, 69, 2)), rng.uniform(1, 14), shape=m.shape)] = True
        for border, value in (("open", 1), ("closed", 0)):
            ref = m & ~ndi.binary_erosion(m, CROSS, border_value=value)
            assert np.array_equal(np.asarray(sc.erode4_boundary(m, border)), ref)
        assert np.array_equal(np.asarray(sc.erode4_boundary(m, "open")), find_boundaries(m, connectivity=1, mode="inner"))


def test_open_and_closed_borders_differ_only_on_the_frame_edge():
    m = np.asarray(sc.fill_circles((64, 64), [[0, 16], [63, 63], [30, 0]], [8, 6, 9]))
    o, c = np.asarray(sc.erode4_boundary(m, "open")), np.asarray(sc.erode4_boundary(m, "closed"))
    edge = np.zeros_like(m)
    edge[0, :] = edge[-1, :] = edge[:, 0] = edge[:, -1] = True
    assert np.array_equal(o & ~edge, c & ~edge)
    assert np.array_equal(c & edge, m & edge) and not (o & edge & m).all()  # closed: the clipped edge is drawn


# ---------------------------------------------------------------------------------- the fill


def test_midpoint_fill_equals_the_model_of_fill_circle_exhaustively_for_r_up_to_64():
    radii = np.arange(65)
    hw = np.asarray(jax.vmap(lambda r: sc.midpoint_half_widths(r, 64))(jnp.asarray(radii)))
    for r in radii:
        buf = bytearray(140 * 140)
        sc.fill_circle_c(buf, 70, 70, int(r), 1, 140, fixed=True)
        ref = np.frombuffer(bytes(buf), np.uint8).reshape(140, 140) == 1
        ours = np.zeros_like(ref)
        for k in range(r + 1):
            for row in (70 - k, 70 + k):
                ours[row, 70 - hw[r, k] : 70 + hw[r, k] + 1] = True
        assert np.array_equal(ours, ref), r
        assert np.all(hw[r, r + 1 :] == -1) and np.all(hw[r, : r + 1] >= 0)
        Y, X = np.mgrid[-70:70, -70:70]
        assert np.array_equal(ref, ref.T)  # symmetric in x and y
        assert not np.any(ref & (X * X + Y * Y > r * r + r))  # inside x^2 + y^2 <= r^2 + r
        assert np.all(ref[(X * X + Y * Y) <= r * r - r]) if r else ref.sum() == 1  # and contains the inner disc


def test_fill_circles_union_clipping_and_disk_method():
    rng = np.random.default_rng(1)
    c, r = _random_circles(rng, 15)
    m = np.asarray(sc.fill_circles((64, 64), c, r))
    perm = rng.permutation(15)
    assert np.array_equal(m, np.asarray(sc.fill_circles((64, 64), c[perm], r[perm])))  # order-independent union
    buf = bytearray(96 * 96)  # the fixed C model on a larger frame, cropped: correct clipping
    for (x, y), rad in zip(c, r):
        sc.fill_circle_c(buf, int(x) + 16, int(y) + 16, int(rad), 1, 96, fixed=True)
    assert np.array_equal(m, (np.frombuffer(bytes(buf), np.uint8).reshape(96, 96) == 1)[16:80, 16:80])
    # the disk predicate against skimage.draw.disk (which uses a strict <): they differ on the rim only
    r = np.maximum(r, 1)  # skimage.draw.disk divides by the radius
    d = np.asarray(sc.fill_circles((64, 64), c.astype(float), r.astype(float), method="disk"))
    sk = np.zeros((64, 64), bool)
    for (x, y), rad in zip(c, r):
        sk[draw.disk((y, x), rad, shape=sk.shape)] = True
    Y, X = np.mgrid[0:64, 0:64]
    rim = np.zeros_like(sk)
    for (x, y), rad in zip(c, r):
        rim |= (X - x) ** 2 + (Y - y) ** 2 == rad * rad
    assert np.array_equal(d & ~rim, sk & ~rim) and np.all(sk <= d)


def test_degenerate_circles():
    m = np.asarray(sc.fill_circles((64, 64), [[5, 5], [5, 5], [-50, 3]], [0, 0, 4]))
    assert m.sum() == 1 and m[5, 5]  # r = 0 is one pixel; a circle far outside draws nothing
    pairs = sc.fill_circles((64, 64), [[16, 16], [17, 16], [40, 40]], [10, 3, 7])  # nested, and a duplicate below
    alone = sc.fill_circles((64, 64), [[16, 16], [40, 40], [40, 40]], [10, 7, 7])
    assert np.array_equal(sc.erode4_boundary(pairs), sc.erode4_boundary(alone))  # the inner one adds nothing
    assert not np.asarray(sc.fill_circles((8, 8), np.zeros((0, 2), np.int32), np.zeros(0, np.int32))).any()


# ---------------------------------------------------------------------------------- the envelope


def test_envelope_is_within_a_pixel_of_the_analytic_arcs_and_outside_the_other_discs():
    rng = np.random.default_rng(2)
    c, r = _random_circles(rng, 12, rmax=10)
    r = np.maximum(r, 2)
    b = np.asarray(sc.scallops((64, 64), c, r, border="open"))
    ys, xs = np.nonzero(b)
    pts = np.stack([xs, ys], 1)
    arcs, tests = sc.envelope_arcs(c, r)
    assert tests == 12 * 11
    dist = sc.distance_to_envelope(pts, c, r, arcs)
    assert dist.max() <= 1.0  # "accurate to the nearest pixel"
    # every boundary pixel has a 4-neighbour outside the union: it is not deep inside any disc
    depth = np.min(np.hypot(xs[:, None] - c[None, :, 0], ys[:, None] - c[None, :, 1]) - r[None], axis=1)
    assert depth.min() > -1.5
    # the analytic arcs: every arc point lies on no other disc's interior
    for i, t0, t1 in arcs:
        t = np.linspace(t0, t1, 7)
        p = c[i] + r[i] * np.stack([np.cos(t), np.sin(t)], 1)
        others = np.delete(np.arange(12), i)
        assert np.all(np.hypot(p[:, None, 0] - c[others, 0], p[:, None, 1] - c[others, 1]) >= r[others] - 1e-9)


def test_envelope_arcs_of_two_circles_closed_form():
    arcs, tests = sc.envelope_arcs([[0, 0], [10, 0]], [6, 6])
    assert tests == 2 and len(arcs) == 2
    half = np.arccos(10 / 12)  # the covered half-angle of each circle
    lengths = sorted(t1 - t0 for _, t0, t1 in arcs)
    assert lengths == pytest.approx([2 * np.pi - 2 * half] * 2)
    assert sc.envelope_arcs([[0, 0], [1, 0]], [5, 2])[0] == [(0, 0.0, 2 * np.pi)]  # nested: the big circle only


# ---------------------------------------------------------------------------------- the book's C code


def test_book_input_reproduces_the_x_clipping_bug_and_ours_fixes_it():
    f, e, info = sc.scallops_c(BOOK_CIRCLES, 8, 1)
    assert info["skipped"] == [] and info["fill_overflow"] == 0
    # the circle (5, 5, 6) starts spans at x = -1 on rows 3..7: they wrap into column 63 of rows 2..6
    assert np.array_equal(np.nonzero(f[:, 63])[0], [2, 3, 4, 5, 6])
    ours = np.asarray(sc.fill_circles((64, 64), [[x, y] for x, y, _ in BOOK_CIRCLES], [r for *_, r in BOOK_CIRCLES]))
    assert not ours[:, 63].any()
    ff, ee, _ = sc.scallops_c(BOOK_CIRCLES, 8, 1, fixed=True)
    assert np.array_equal(ff == 8, ours) and np.array_equal(f[:, :40] == 8, ours[:, :40])  # same where no wrap
    assert np.array_equal(ee == 8, np.asarray(sc.erode4_boundary(ours, "open")))  # the C's border is "open"
    assert np.array_equal(np.asarray(sc.erode_frame(ff, 8, 1)), ee)
    # spans past x = 63 run on into the next row
    f2, _, _ = sc.scallops_c([(62, 30, 4)], 8, 1)
    assert f2[31:35, 0].any() and not np.asarray(sc.fill_circles((64, 64), [[62, 30]], [4]))[:, :10].any()


def test_erode_overflows_its_row_buffer_by_one_byte():
    _, _, info = sc.scallops_c(BOOK_CIRCLES, 8, 1)
    assert info["erode_overflow"] == 1  # counted by the row-buffer model, on the last row only
    assert sc.scallops_c(BOOK_CIRCLES, 8, 1, fixed=True)[2]["erode_overflow"] == 0
    assert sc.erode_c(bytearray(16 * 16), 8, 1, size=16) == 1  # whatever the frame holds


def test_in_place_three_buffer_erosion_equals_the_vectorised_one():
    """The row-buffer model of the C's erode (fixed) against erode_frame, on multi-colour frames; unfixed, against
    the sum rule l + r + t + b == (4 v) mod 256 computed directly."""
    rng = np.random.default_rng(8)
    for v in (8, 64, 200):
        frame = np.where(rng.random((16, 16)) < 0.8, v, rng.choice([0, 3, v + 5 & 0xFF], (16, 16))).astype(np.uint8)
        buf = bytearray(frame.tobytes())
        assert sc.erode_c(buf, v, 1, size=16, fixed=True) == 0
        ours = np.asarray(sc.erode_frame(frame, v, 1))
        assert np.array_equal(np.frombuffer(bytes(buf), np.uint8).reshape(16, 16), ours)
        buf = bytearray(frame.tobytes())
        sc.erode_c(buf, v, 1, size=16)
        p = np.pad(frame.astype(int), 1, constant_values=v)
        rule = (frame == v) & (p[1:-1, :-2] + p[1:-1, 2:] + p[:-2, 1:-1] + p[2:, 1:-1] == (4 * v) & 0xFF)
        assert np.array_equal(np.frombuffer(bytes(buf), np.uint8).reshape(16, 16), np.where(rule, 1, frame))


def test_val4_wraps_for_fill_values_of_64_and_more():
    for v in (63, 64, 100, 255):
        f, e, _ = sc.scallops_c([(20, 20, 10)], v, 1)
        assert (f == v).sum() == 349  # the midpoint disc of radius 10
        interior = int((e == 1).sum())
        if v < 64:
            assert interior > 250
        else:
            assert interior == 0  # (4 v) mod 256 != 4 v: nothing erodes, 349 "boundary" pixels
        ours = np.asarray(sc.erode_frame(f, v, 1))
        assert (ours == 1).sum() == (np.asarray(sc.erode4_boundary(f == v, "open")) == 0)[f == v].sum() > 250
    # for v = 64, 128, 192, val4 == 0: an isolated pixel (all four neighbours background) *is* eroded
    for v in (64, 128, 192):
        assert sc.scallops_c([(20, 20, 0)], v, 1)[1][20, 20] == 1
    assert sc.scallops_c([(20, 20, 0)], 63, 1)[1][20, 20] == 63
    # the sum test is fooled by other colours: 16 + 0 + 8 + 8 == 4 * 8
    frame = np.zeros((3, 3), np.uint8)
    frame[1, 1] = frame[1, 2] = frame[2, 1] = 8
    frame[0, 1] = 16
    pad = np.pad(frame.astype(int), 1, constant_values=8)
    c_rule = pad[2, 1] + pad[2, 3] + pad[1, 2] + pad[3, 2] == (4 * 8) & 0xFF
    assert c_rule and np.asarray(sc.erode_frame(frame, 8, 1))[1, 1] == 8


def test_jit_vmap_and_dtypes():
    f = jax.jit(lambda c, r: sc.fill_circles((64, 64), c, r, r_max=16))
    a = f(jnp.asarray([[10, 10], [20, 18], [50, 40]]), jnp.asarray([5, 8, 12]))
    assert np.array_equal(a, sc.fill_circles((64, 64), [[10, 10], [20, 18], [50, 40]], [5, 8, 12]))
    batch = jnp.stack([a, ~a])
    assert np.array_equal(sc.erode4_boundary(batch)[1], sc.erode4_boundary(~a))
    fr = jnp.asarray(np.where(np.asarray(a), 200, 0), jnp.uint8)
    out = sc.erode_frame(fr, 200, 7, border="closed")
    assert out.dtype == jnp.uint8
    assert np.array_equal(np.asarray(out) == 200, np.asarray(sc.erode4_boundary(a, "closed")))


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="radii must be >= 0"):
        sc.fill_circles((8, 8), [[1, 1]], [-1])
    with pytest.raises(ValueError, match="shape"):
        sc.fill_circles((8,), [[1, 1]], [1])
    with pytest.raises(ValueError, match="centers"):
        sc.fill_circles((8, 8), [1, 1], [1])
    with pytest.raises(ValueError, match="integers"):
        sc.fill_circles((8, 8), [[1.5, 1]], [1])
    with pytest.raises(ValueError, match="method"):
        sc.fill_circles((8, 8), [[1, 1]], [1], method="ellipse")
    with pytest.raises(ValueError, match="border"):
        sc.erode4_boundary(np.ones((4, 4), bool), "wrap")
    with pytest.raises(ValueError, match="fit"):
        sc.erode_frame(np.zeros((4, 4), np.uint8), 300, 1)
    with pytest.raises(ValueError, match="r_max"):
        jax.jit(lambda r: sc.fill_circles((8, 8), [[1, 1]], r))(jnp.asarray([2]))
    with pytest.raises(ValueError, match="radii must be >= 0"):
        sc.envelope_arcs([[0, 0]], [-2])
    with pytest.raises(ValueError, match="finite"):
        sc.envelope_arcs([[np.nan, 0]], [2])
    with pytest.raises(ValueError, match="shape"):
        sc.fill_circles((8.5, 8), [[1, 1]], [1])
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="finite"):
            sc.fill_circles((8, 8), [[1.0, 1.0]], [bad], method="disk")
        with pytest.raises(ValueError, match="finite"):
            sc.fill_circles((8, 8), [[bad, 1.0]], [2.0], method="disk")
    for r, r_max in ((-3, 4), (10, 4), (2.5, 4)):
        with pytest.raises(ValueError, match="r "):
            sc.midpoint_half_widths(r, r_max)
    with pytest.raises(ValueError, match="r_max"):
        sc.midpoint_half_widths(3, -1)
    with pytest.raises(ValueError, match="integer"):
        sc.erode_frame(np.zeros((4, 4), np.uint8), 1.7, 0)
    # documented behaviour under jit: negative radii fill nothing, the disk method needs no r_max
    g = jax.jit(lambda c, r: sc.fill_circles((8, 8), c, r, r_max=4))
    assert not np.asarray(g(jnp.asarray([[3, 3]]), jnp.asarray([-2]))).any()
    h = jax.jit(lambda c, r: sc.fill_circles((8, 8), c, r, method="disk"))
    assert np.asarray(h(jnp.asarray([[3.0, 3.0]]), jnp.asarray([1.0]))).sum() == 5
    assert not np.asarray(h(jnp.asarray([[np.nan, 3.0]]), jnp.asarray([1.0]))).any()
    assert np.asarray(jax.jit(lambda r: sc.midpoint_half_widths(r, 4))(-3)).tolist() == [-1] * 5


def test_pair_tests_grow_quadratically_and_raster_work_linearly():
    rng = np.random.default_rng(5)
    for n in (5, 10, 20, 40):
        c = rng.integers(0, 128, (n, 2))
        r = rng.integers(3, 12, n)
        assert sc.envelope_arcs(c, r)[1] == n * (n - 1)
    # the raster work: count every byte the span fill (the fixed model of fill_circle) writes. Overlapping
    # circles are written again (no "already filled" test), so the count is the sum of the circles' own
    # counts, between their total area and area + 2 (2r + 1), whatever the union's area.

    class Counting(bytearray):
        writes = 0

        def __setitem__(self, i, v):
            self.writes += 1
            super().__setitem__(i, v)

    hw = np.asarray(jax.vmap(lambda k: sc.midpoint_half_widths(k, 16))(jnp.arange(17)))
    area = np.array([(2 * hw[k, 0] + 1) + 2 * np.sum(2 * hw[k, 1 : k + 1] + 1) for k in range(17)])
    for k in (0, 3, 7, 16):
        assert area[k] == np.asarray(sc.fill_circles((40, 40), [[20, 20]], [k])).sum()
    for same_centre in (False, True):
        r = rng.integers(3, 17, 30)
        c = np.full((30, 2), 48) if same_centre else rng.integers(16, 80, (30, 2))
        buf = Counting(96 * 96)
        for (x, y), k in zip(c, r):
            sc.fill_circle_c(buf, int(x), int(y), int(k), 1, 96, fixed=True)
        assert area[r].sum() <= buf.writes <= area[r].sum() + 2 * np.sum(2 * r + 1)
        union = sum(1 for b in buf if b)
        assert union == np.asarray(sc.fill_circles((96, 96), c, r)).sum()
    assert buf.writes > 10 * union  # 30 concentric circles: the work is the total area, not the union's
