"""Tests of gems.image.freeman (GG III, I.6): the Freeman-chain boundary follower."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import ndimage as ndi
from scipy.spatial.distance import directed_hausdorff

import cv2
from skimage import draw, measure

from gems.image import freeman as fr

H = W = 16
N = 160
MAX_LEN = 256


def _random_masks(seed=0, n=N):
    """Rough random masks (raw noise and lightly smoothed noise): holes, spurs, pinches, edges."""
    rng = np.random.default_rng(seed)
    masks = []
    for k in range(n):
        if k % 2:
            m = ndi.gaussian_filter(rng.random((H, W)), rng.uniform(0, 0.7)) > rng.uniform(0.4, 0.6)
        else:
            m = rng.random((H, W)) < 0.55
        masks.append(m)
    masks = np.array(masks)
    seeds = []
    for m in masks:
        ys, xs = np.nonzero(m)
        i = rng.integers(len(xs))
        seeds.append((xs[i], ys[i]))
    return masks, np.array(seeds, np.int32)


MASKS, SEEDS = _random_masks()
_gem = jax.jit(jax.vmap(lambda m, s: fr.trace_contour(m, s, MAX_LEN)))
_first = jax.jit(jax.vmap(lambda m, s: fr.trace_contour(m, s, MAX_LEN, first_return=True)))
_outer = jax.jit(jax.vmap(lambda m, s: fr.trace_outer(m, s, MAX_LEN)))


@pytest.fixture(scope="module")
def traces():
    m, s = jnp.asarray(MASKS), jnp.asarray(SEEDS)
    return {k: jax.tree.map(np.asarray, f(m, s)) for k, f in (("gem", _gem), ("first", _first), ("outer", _outer))}


def _canvas(rows):
    """A small case drawn in an 8 x 8 canvas (rows listed top = highest y), so every trace shares one compile."""
    m = np.zeros((8, 8), bool)
    for y, row in enumerate(reversed(rows)):
        m[y, : len(row)] = [c == "#" for c in row]
    return m


def _codes(ch, i):
    return [int(c) for c in ch.codes[i, : ch.n[i]]]


def _component(m, seed):
    lab, _ = ndi.label(m, structure=np.ones((3, 3)))
    return lab == lab[seed[1], seed[0]]


def _points(ch, i):
    """The chain's points with numpy: start, then the running sum of the direction steps."""
    steps = fr.DIRS[ch.codes[i, : ch.n[i]]]
    return np.concatenate([ch.start[i][None], ch.start[i] + np.cumsum(steps, axis=0)])


def _visited(ch, i, shape=(H, W)):
    pts = _points(ch, i)
    v = np.zeros(shape, bool)
    v[pts[:, 1], pts[:, 0]] = True
    return v


# ---------------------------------------------------------------------------------- the gem's example


def test_fig_2a_gives_the_22_vector_chain_and_the_ocr_string_lost_a_digit():
    ch = fr.trace_contour(fr.FIG_2A == fr.FIG_2A_ELEV, fr.FIG_2A_SEED, 64)
    assert "".join(map(str, np.asarray(ch.codes[: ch.n]))) == fr.FIG_2B
    assert int(ch.n) == 22 and tuple(np.asarray(ch.start)) == (1, 2) and bool(ch.closed)
    assert np.array_equal(fr.chain_displacement(ch.codes, ch.n), [0, 0])
    # the C model prints the same chain from the same start, with and without the errata fix
    for errata in (True, False):
        assert fr.contour_c(fr.FIG_2A, 200, 3, 2, errata=errata) == ((1, 2), [int(c) for c in fr.FIG_2B])
    # the printed string has 21 digits and does not close; one '5' inserted gives the chain
    ocr = jnp.asarray([int(c) for c in fr.FIG_2B_OCR])
    assert len(fr.FIG_2B_OCR) == 21 and np.array_equal(fr.chain_displacement(ocr), [1, 1])
    assert any(fr.FIG_2B_OCR[:k] + "5" + fr.FIG_2B_OCR[k:] == fr.FIG_2B for k in range(22))


def test_walk_left_start_and_first_move_of_the_example():
    ch = fr.trace_contour(fr.FIG_2A == 200, (3, 2), 64)
    assert tuple(np.asarray(ch.start)) == (1, 2)  # walked left from (3, 2) to (1, 2)
    assert int(ch.codes[0]) == 2  # first move (1, 2) -> (1, 3): north


# ---------------------------------------------------------------------------------- reference models


def test_matches_the_model_of_contour_c_on_random_masks(traces):
    for rule, ch in (("gem", traces["gem"]), ("first", traces["first"])):
        for i, (m, s) in enumerate(zip(MASKS, SEEDS)):
            start, chain = fr.contour_c(m.astype(np.int32), 1, int(s[0]), int(s[1]), errata=rule == "gem")
            assert tuple(ch.start[i]) == start
            if chain == [0] and ch.n[i] == 0:  # isolated sample: C emits one arbitrary vector, we none
                continue
            assert _codes(ch, i) == chain, (rule, i)
            assert ch.closed[i]


def test_original_termination_cuts_chains_short_and_the_errata_rule_does_not(traces):
    g, f = traces["gem"], traces["first"]
    shorter = f.n < g.n
    assert shorter.sum() >= 5 and np.all(f.n <= g.n)
    for i in np.nonzero(shorter)[0]:
        assert _codes(f, i) == _codes(g, i)[: f.n[i]]  # a prefix: it stopped at the first return
    # the smallest case: a chevron '<' whose start is the pinch of two strokes
    m = _canvas([".#", "#.", ".#"])
    assert fr.contour_c(m, True, 0, 1, errata=False)[1] == [1, 5]
    ch = fr.trace_contour(m, (0, 1), 64)
    assert [int(c) for c in ch.codes[: ch.n]] == [1, 5, 7, 3] == fr.contour_c(m, True, 0, 1)[1]


def test_outer_trace_visits_exactly_the_pixels_4_adjacent_to_the_exterior(traces):
    """scipy reference: component & ~erosion4(fill_holes(component)), array edge counting as outside."""
    ch = traces["outer"]
    for i, (m, s) in enumerate(zip(MASKS, SEEDS)):
        comp = _component(m, s)
        ref = comp & ~ndi.binary_erosion(ndi.binary_fill_holes(comp))
        assert np.array_equal(_visited(ch, i), ref), i
        assert ch.closed[i] and ch.n[i] < MAX_LEN


def test_gem_start_rule_traces_a_hole_when_one_lies_left_of_the_seed(traces):
    g, o = traces["gem"], traces["outer"]
    area_g = np.asarray(fr.chain_area(g.codes, g.n))
    area_o = np.asarray(fr.chain_area(o.codes, o.n))
    assert np.all(area_o <= 0)  # outer boundaries run clockwise (y up)
    hole = area_g > 0
    assert hole.sum() >= 10  # the walk-left stopped at a hole in many random cases
    for i in range(N):
        comp = _component(MASKS[i], SEEDS[i])
        x, y = g.start[i]
        left_is_hole = x > 0 and ndi.binary_fill_holes(comp)[y, x - 1] and not comp[y, x - 1]
        assert bool(hole[i]) == bool(left_is_hole), i
        if not hole[i]:  # elsewhere the gem's start gives the outer boundary too (same cycle, other start)
            assert np.array_equal(_visited(g, i), _visited(o, i))
    # a ring with the seed right of its hole: the gem traces the hole, trace_outer the ring's outside
    ring = _canvas([".......", ".#####", ".#####", ".#.###", ".#####", ".#####"])
    assert not ring[2, 2] and ring[2, 1]  # the hole at (2, 2)
    gem, out = fr.trace_contour(ring, (4, 2), 64), fr.trace_outer(ring, (4, 2), 64)
    assert float(fr.chain_area(gem.codes, gem.n)) == 2.0 and tuple(np.asarray(gem.start)) == (3, 2)
    assert int(gem.n) == 4 and bool(gem.closed)  # the hole's four neighbours, counter-clockwise
    assert float(fr.chain_area(out.codes, out.n)) == -16.0 and tuple(np.asarray(out.start)) == (1, 2)


def test_sample_c_is_outside_at_every_step_of_every_trace(traces):
    """GG III p. 31: the neighbour counter-clockwise of the first probe is never inside: on the outer traces
    and on the gem's own traces, those that go around a hole included (the induction of the chapter)."""
    for o, region in ((traces["outer"], _component), (traces["gem"], lambda m, s: m)):
        for i, (m, s) in enumerate(zip(MASKS, SEEDS)):
            comp = np.pad(region(m, s), 1)
            pts = _points(o, i)
            last = 1
            for k in range(o.n[i]):
                d0 = (last + 1) % 8 if last % 2 == 0 else (last + 2) % 8
                q = pts[k] + fr.DIRS[(d0 + 1) % 8] + 1
                assert not comp[q[1], q[0]], i
                last = o.codes[i, k]


def test_outline_matches_find_contours_and_measures(traces):
    """The 0.5 iso-line of the filled component runs exactly half a pixel from the chain's vertices."""
    o = traces["outer"]
    for i in range(0, N, 4):
        comp = ndi.binary_fill_holes(_component(MASKS[i], SEEDS[i]))
        if o.n[i] == 0:
            continue
        pts = _points(o, i)[:-1].astype(float)
        iso = max(measure.find_contours(np.pad(comp, 1).astype(float), 0.5, fully_connected="high"), key=len)[:, ::-1] - 1  # (x, y)
        assert max(directed_hausdorff(pts, iso)[0], directed_hausdorff(iso, pts)[0]) == pytest.approx(0.5)


def _cv2_outer(comp):
    """OpenCV's outer border of a Boolean component, as (x, y) points with our indexing mask[y, x]."""
    cs, _ = cv2.findContours(comp.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    assert len(cs) == 1
    return cs[0][:, 0, :]


def test_outer_chain_is_opencv_findcontours_up_to_its_start(traces):
    """cv2.findContours (Suzuki-Abe border following, RETR_EXTERNAL, CHAIN_APPROX_NONE) as an independent peer.

    Conventions: cv2 returns points (x = column, y = row), we return a start and vectors; same numbers in
    index space. Both take the region 8-connected (and the outside 4-connected), both treat samples beyond
    the array as outside, and both walk a one-pixel spur out and back. cv2 walks the *same cycle in the same
    order*: with row 0 at the top (cv2's picture) it is counter-clockwise, with y up (ours, the gem's)
    clockwise. Only the start differs: cv2 starts at the component's first pixel in raster order (smallest
    row, then smallest column); we at the leftmost pixel of the seed's row. A single pixel is one cv2 point
    and our empty chain (n = 0) of one point. RETR_EXTERNAL skips regions that lie inside another region's
    hole, so cv2 is given the component alone.
    """
    o = traces["outer"]
    for i, (m, s) in enumerate(zip(MASKS, SEEDS)):
        comp = _component(m, s)
        c = _cv2_outer(comp)
        ys, xs = np.nonzero(comp)
        assert tuple(c[0]) == (xs[np.argmin(ys)], ys.min())  # cv2's start: first pixel in raster order
        p = _points(o, i)[: max(int(o.n[i]), 1)]  # our closed cycle without its repeated end point
        assert len(c) == len(p), i
        visits = np.nonzero((p == c[0]).all(axis=1))[0]  # cv2's start in our cycle (a pinch is visited twice)
        assert any(np.array_equal(np.roll(p, -k, axis=0), c) for k in visits), i  # same cycle, same order
    # connectivity: two pixels touching at a corner are one region for both (8-connected)
    diag = _canvas(["", ".#", "#."])
    assert len(_cv2_outer(diag)) == 2 == int(fr.trace_outer(diag, (0, 0), 64).n)


def test_disc_perimeter_equals_skimage_and_area_is_below_the_pixel_count():
    """On digital discs the chain length equals skimage.measure.perimeter (4-neighbourhood weights) exactly,
    the polygon through the centres is smaller than the pixel count (regionprops), and both approach the disc."""
    radii = np.arange(2, 22)
    discs = np.zeros((len(radii), 48, 48), bool)
    for d, r in zip(discs, radii):
        d[draw.disk((24, 24), r)] = True
    seeds = jnp.full((len(radii), 2), 24, jnp.int32)
    ch = jax.tree.map(np.asarray, jax.vmap(lambda m, s: fr.trace_contour(m, s, 256))(jnp.asarray(discs), seeds))
    per = np.asarray(fr.chain_perimeter(ch.codes, ch.n))
    area = -np.asarray(fr.chain_area(ch.codes, ch.n))
    for d, r, p, a in zip(discs, radii, per, area):
        assert p == pytest.approx(measure.perimeter(d), abs=1e-4)
        pixels = measure.regionprops(d.astype(int))[0].area
        assert pixels == d.sum() > a > np.pi * (r - 1) ** 2
    assert abs(per[-1] / (2 * np.pi * radii[-1]) - 1) < 0.05


# ---------------------------------------------------------------------------------- invariants, cases


def test_closure_orientation_and_lattice_area_identity(traces):
    o = traces["outer"]
    assert np.all(np.asarray(fr.chain_displacement(o.codes, o.n)) == 0)
    twice = 2 * np.asarray(fr.chain_area(o.codes, o.n))
    assert np.array_equal(twice, np.round(twice))  # half-integers, exactly
    # shoelace on the points (numpy, float64) agrees with the integer formula
    for i in range(0, N, 7):
        p = np.asarray(fr.chain_to_points(o.start[i], o.codes[i], o.n[i]))[: o.n[i] + 1].astype(float)
        assert np.array_equal(p, _points(o, i))
        shoelace = 0.5 * np.sum(p[:-1, 0] * p[1:, 1] - p[1:, 0] * p[:-1, 1])
        assert shoelace == float(fr.chain_area(o.codes[i], o.n[i]))


def test_single_pixel_lines_and_edges():
    one = _canvas(["", ".#"])
    ch = fr.trace_contour(one, (1, 0), 64)
    assert int(ch.n) == 0 and bool(ch.closed)
    assert fr.contour_c(one, True, 1, 0) == ((1, 0), [0])  # contour.c: one arbitrary vector, not closing
    line = _canvas(["########"])  # a 1-pixel-wide line touching both edges: out and back
    ch = fr.trace_contour(line, (3, 0), 64)
    assert [int(c) for c in ch.codes[: ch.n]] == [0] * 7 + [4] * 7
    assert float(fr.chain_area(ch.codes, ch.n)) == 0.0
    full = np.ones((8, 8), bool)  # the whole array: its border
    ch = fr.trace_contour(full, (2, 2), 64)
    assert int(ch.n) == 28 and float(fr.chain_area(ch.codes, ch.n)) == -49.0


def test_max_len_overflow_is_flagged():
    disc = fr.FIG_2A == 200
    full = fr.trace_contour(disc, (3, 2), 64)
    for k in (int(full.n) - 1, int(full.n)):
        ch = fr.trace_contour(disc, (3, 2), k)
        assert int(ch.n) == k and bool(ch.closed) == (k == int(full.n))
        assert np.array_equal(ch.codes, full.codes[:k])


def test_vmap_over_seeds_jit_and_integer_masks():
    m = fr.FIG_2A == 200
    seeds = jnp.asarray([[3, 2], [2, 2], [4, 5], [6, 6]], jnp.int32)
    chs = jax.vmap(lambda s: fr.trace_contour(m, s, 64))(seeds)
    assert np.all(np.asarray(chs.n)[:3] == 22)  # every seed of row 2 walks to (1, 2); (4, 5) to (1, 5)
    assert np.all(np.asarray(chs.closed))
    assert np.all(np.asarray(fr.chain_displacement(chs.codes, chs.n)) == 0)
    a = jax.jit(lambda mm, s: fr.trace_contour(mm, s, 64))(jnp.asarray(m), jnp.asarray([3, 2]))
    b = fr.trace_contour(m.astype(np.int32), (3, 2), 64)
    assert np.array_equal(a.codes, b.codes) and int(a.n) == int(b.n) == 22
    # under jit a seed outside the region cannot raise: it gives n = 0, closed = False
    bad = jax.jit(lambda s: fr.trace_contour(m, s, 64))(jnp.asarray([0, 0]))
    assert int(bad.n) == 0 and not bool(bad.closed)
    # ... and so does a seed outside the array: no wrap-around of negative indices (x - W would wrap back to
    # the seed itself, in the region), no clamping to the edge (reuses the module-level compilations)
    far = SEEDS.copy()
    far[0::4, 0] -= W; far[1::4, 1] -= H; far[2::4, 0] += W; far[3::4, 1] += 3 * H
    for f in (_gem, _outer):
        ch = f(jnp.asarray(MASKS), jnp.asarray(far))
        assert np.all(np.asarray(ch.n) == 0) and not np.asarray(ch.closed).any()


def test_pack3_uses_three_bits_per_vector_and_round_trips():
    rng = np.random.default_rng(1)
    c = jnp.asarray(rng.integers(0, 8, (50, 40)), jnp.int32)  # 50 chains of 40 vectors: 15 bytes each
    p = fr.pack3(c)
    assert p.dtype == jnp.uint8 and p.shape == (50, 15)
    assert np.array_equal(fr.unpack3(p, 40), c)
    assert np.array_equal(fr.unpack3(p[:, :11], 29), c[:, :29])  # a prefix decodes from the prefix bytes
    chain = jnp.asarray([int(c) for c in fr.FIG_2B])
    p = np.asarray(fr.pack3(chain))
    assert p.nbytes == 9  # 66 bits
    bits = np.unpackbits(p, bitorder="little")[: 3 * 22].reshape(22, 3)
    assert np.array_equal(bits @ [1, 2, 4], chain)  # independent decoding with numpy


def test_component_matches_scipy_label():
    for i in range(0, N, 10):
        comp = fr.component(MASKS[i], SEEDS[i])
        assert np.array_equal(np.asarray(comp), _component(MASKS[i], SEEDS[i]))


def test_bad_inputs_raise():
    m = fr.FIG_2A == 200
    with pytest.raises(ValueError, match="not in the region"):
        fr.trace_contour(m, (0, 0))
    with pytest.raises(ValueError, match="outside"):
        fr.trace_contour(m, (8, 2))
    with pytest.raises(ValueError, match="outside"):
        fr.trace_outer(m, (-1, 2))
    with pytest.raises(ValueError, match="2-D"):
        fr.trace_contour(m[0], (1, 0))
    with pytest.raises(ValueError, match="pair of integers"):
        fr.trace_contour(m, (1, 2, 3))
    with pytest.raises(ValueError, match="integers"):
        fr.trace_contour(m, (1.5, 2.0))
    with pytest.raises(ValueError, match="max_len"):
        fr.trace_contour(m, (3, 2), 0)
    with pytest.raises(ValueError, match="0..7"):
        fr.chain_area(jnp.asarray([0, 8]))
    with pytest.raises(ValueError, match="n must"):
        fr.chain_perimeter(jnp.asarray([0, 1]), 3)
    with pytest.raises(ValueError, match="length"):
        fr.unpack3(jnp.zeros(2, jnp.uint8), 6)
    nan = np.ones((4, 4)); nan[1, 1] = np.nan  # NaN != 0 would silently count as inside
    with pytest.raises(ValueError, match="NaN"):
        fr.trace_contour(nan, (0, 0))
    with pytest.raises(ValueError, match="NaN"):
        fr.trace_contours(nan, np.zeros((1, 2), np.int32))
    with pytest.raises(ValueError, match="outside"):
        fr.trace_contour(m, (10**12, 2))  # not an int32 OverflowError
