"""Tests of gems.image.stretch (GG III, I.1, fast bitmap stretching).

Independent references: exact rationals (``fractions.Fraction``), pure-Python reference models of the
behaviour of the book's C code (``Stretch``, ``RectStretch``, ``CircleStretch``/``Stretch2Lines``) and of
its printed pseudocode, each with an iteration cap so that a hang shows as an exception instead of a
hung test; ``jax.image.resize``, Pillow and OpenCV (``INTER_NEAREST``, ``INTER_NEAREST_EXACT``) for the
conventions of today's libraries.
"""

from __future__ import annotations

from fractions import Fraction

import cv2
import jax
import jax.extend.core
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from PIL import Image

from gems.image import stretch as st

N = 64  # exhaustive checks over all 1 <= n_dst, n_src <= N
CAP = 10_000  # iterations after which a reference model declares a hang


class Hang(Exception):
    """The reference model of the C code did not finish within CAP iterations."""


# --------------------------------------------------------------------------------------------------------------
# Reference models (pure Python; the behaviour of the book's C code and pseudocode, quirks included)


def c_sign(v):
    return 1 if v > 0 else -1


def c_stretch(x1, x2, y1, y2, cap=CAP):
    """The C code's Stretch(x1, x2, y1, y2, ...): destination x1..x2, source y1..y2 (inclusive).

    Returns the list of (destination x, source y) pairs in the order written; raises Hang after ``cap``
    iterations of the inner while loop or of the pixel loop.
    """
    dx, dy = abs(x2 - x1), abs(y2 - y1)
    sx, sy = c_sign(x2 - x1), c_sign(y2 - y1)
    e = 2 * dy - dx
    dx2, dy2 = 2 * dx, 2 * dy
    out, work = [], 0
    d = 0
    while d <= dx:
        out.append((x1, y1))
        while e >= 0:
            y1 += sy
            e -= dx2
            work += 1
            if work > cap:
                raise Hang(f"Stretch({x1}, {x2}, ...): {cap} iterations of the inner loop, e = {e}")
        x1 += sx
        e += dy2
        d += 1
    return out


def c_rect_stretch(src, xs1, ys1, xs2, ys2, xd1, yd1, xd2, yd2, dst, cap=CAP):
    """The C code's RectStretch: the stepper over destination rows, Stretch for each row. ``src[y][x]``."""
    dx, dy = abs(yd2 - yd1), abs(ys2 - ys1)
    sx, sy = c_sign(yd2 - yd1), c_sign(ys2 - ys1)
    e = 2 * dy - dx
    work = 0
    for _ in range(dx + 1):
        for x, y in c_stretch(xd1, xd2, xs1, xs2, cap):
            dst[yd1][x] = src[ys1][y]
        while e >= 0:
            ys1 += sy
            e -= 2 * dx
            work += 1
            if work > cap:
                raise Hang("RectStretch: the row stepper does not advance")
        yd1 += sx
        e += 2 * dy


def c_circle_stretch(sbminx, sbmaxx, xc, yc, r, read, write, cap=CAP):
    """The C code's CircleStretch with Stretch2Lines; ``read(x, y)`` and ``write(x, y, value)`` are callbacks."""

    def stretch2(x1, x2, y1, y2, yr1, yw1, yr2, yw2):
        for xw, xr in c_stretch(x1, x2, y1, y2, cap):
            write(xw, yw1, read(xr, yr1))
            write(xw, yw2, read(xr, yr2))

    p, x, y = 3 - 2 * r, 0, r
    while x < y:
        stretch2(xc - y, xc + y, sbminx, sbmaxx, r - x, yc - x, r + x, yc + x)
        if p < 0:
            p += 4 * x + 6
        else:
            stretch2(xc - x, xc + x, sbminx, sbmaxx, r - y, yc - y, r + y, yc + y)
            p += 4 * (x - y) + 10
            y -= 1
        x += 1
    if x == y:
        stretch2(xc - x, xc + x, sbminx, sbmaxx, r - y, yc - y, r + y, yc + y)


def pseudocode_stretch(x1, y1, x2, y2):
    """The printed pseudocode of p. 6 (typos read as dx2 and dy): ``for i <- 0, i < dx``."""
    dx, dy = abs(x2 - x1), abs(y2 - y1)
    sx, sy = c_sign(x2 - x1), c_sign(y2 - y1)
    e = 2 * dy - dx
    out = []
    for _ in range(dx):
        out.append((x1, y1))
        while e >= 0:
            y1 += sy
            e -= 2 * dx
        x1 += sx
        e += 2 * dy
    return out


def pseudocode_line(x1, y1, x2, y2):
    """The printed first-octant line of pp. 4-5: ``for i <- 1, i <= dx``."""
    dx, dy = x2 - x1, y2 - y1
    e = 2 * dy - dx
    out = []
    for _ in range(1, dx + 1):
        out.append((x1, y1))
        while e >= 0:
            y1 += 1
            e -= 2 * dx
        x1 += 1
        e += 2 * dy
    return out


def round_half_up(num: Fraction) -> int:
    return int((num + Fraction(1, 2)).__floor__())


def all_pairs(n=N):
    nd, ns = np.meshgrid(np.arange(1, n + 1), np.arange(1, n + 1), indexing="ij")
    return nd.ravel(), ns.ravel()


def closed_form_np(nd, ns):
    """The closed form for every pair at once: (pairs, N) with -1 past each n_dst."""
    i = np.arange(N)[None, :]
    dx, dy = (nd - 1)[:, None], (ns - 1)[:, None]
    s = np.where(dx > 0, (2 * i * dy + dx) // (2 * np.maximum(dx, 1)), 0)
    return np.where(i < nd[:, None], s, -1)


_vmapped_stepper = jax.jit(jax.vmap(lambda dx, dy: st._stepper(dx, dy, N)))
_vmapped_stepper_rev = jax.jit(jax.vmap(lambda dx, dy: st._stepper(dx, dy, N, reverse=True)))


# --------------------------------------------------------------------------------------------------------------
# The stepper and its closed form


def test_closed_form_is_round_half_up_of_i_dy_over_dx():
    n = 40
    nd, ns = all_pairs(n)
    i = jnp.arange(n)[None, :]
    got = np.asarray(st._closed_form(i, jnp.asarray(nd - 1)[:, None], jnp.asarray(ns - 1)[:, None]))  # int32, traced
    np.testing.assert_array_equal(st._closed_form_np(np.arange(n)[None, :], (nd - 1)[:, None], (ns - 1)[:, None]), got)
    for k, (n_dst, n_src) in enumerate(zip(nd, ns)):
        dx, dy = n_dst - 1, n_src - 1
        want = [0] if dx == 0 else [round_half_up(Fraction(j * dy, dx)) for j in range(n_dst)]
        assert got[k, :n_dst].tolist() == want, (n_dst, n_src)
    for n_dst, n_src in [(1, 1), (1, 9), (9, 1), (9, 3), (3, 9), (40, 40), (17, 33)]:  # the public function
        assert np.asarray(st.stretch_indices(n_dst, n_src)).tolist() == got[(n_dst - 1) * n + n_src - 1, :n_dst].tolist()


def test_scan_equals_closed_form_for_all_sizes_up_to_64():
    nd, ns = all_pairs()
    want = closed_form_np(nd, ns)
    got = np.asarray(_vmapped_stepper(nd - 1, ns - 1))
    valid = want >= 0
    np.testing.assert_array_equal(np.where(valid, got, -1), want)
    got_rev = np.asarray(_vmapped_stepper_rev(nd - 1, ns - 1))
    mirrored = np.where(valid, (ns - 1)[:, None] - want, -1)
    np.testing.assert_array_equal(np.where(valid, got_rev, -1), mirrored)
    # and the public functions, at a few shapes
    for n_dst, n_src in [(1, 1), (1, 7), (7, 1), (13, 5), (5, 13), (64, 64), (200, 3)]:
        for rev in (False, True):
            a = np.asarray(st.bresenham_stretch_scan(n_dst, n_src, rev))
            b = np.asarray(st.stretch_indices(n_dst, n_src, rev))
            np.testing.assert_array_equal(a, b)
            assert a.dtype == np.int32 and a.shape == (n_dst,)


def test_c_reference_model_equals_closed_form_in_all_four_directions():
    nd, ns = all_pairs()
    want = closed_form_np(nd, ns)
    for k, (n_dst, n_src) in enumerate(zip(nd, ns)):
        if n_dst == 1:
            continue  # the C code hangs there (next test)
        dx, dy = n_dst - 1, n_src - 1
        s = want[k, :n_dst]
        # sx only moves the destination coordinate (the source sequence cannot depend on it): both signs of sy
        # for every pair, the reversed destination for the pairs up to 24
        for sx in (1, -1) if max(n_dst, n_src) <= 24 else (1,):
            for sy in (1, -1):
                x0, y0 = (0, dx)[sx < 0], (0, dy)[sy < 0]
                pairs = c_stretch(x0, x0 + sx * dx, y0, y0 + sy * dy)
                xs = [p[0] for p in pairs]
                ys = np.array([p[1] for p in pairs])
                assert xs == [x0 + sx * i for i in range(n_dst)]
                np.testing.assert_array_equal(ys, y0 + sy * s, err_msg=str((n_dst, n_src, sx, sy)))


def test_c_stretch_never_returns_for_a_one_pixel_destination_and_ours_does():
    for n_src in (1, 2, 5, 64):
        with pytest.raises(Hang):
            c_stretch(3, 3, 0, n_src - 1)  # dx = 0: e = 2 dy >= 0 and e -= 2 dx changes nothing
        assert np.asarray(st.stretch_indices(1, n_src)).tolist() == [0]
        assert np.asarray(st.bresenham_stretch_scan(1, n_src)).tolist() == [0]
        assert np.asarray(st.stretch_indices(1, n_src, reverse=True)).tolist() == [n_src - 1]
    # dy = 0 (a one-pixel source) is fine in the C code: e starts negative
    assert c_stretch(0, 4, 2, 2) == [(x, 2) for x in range(5)]
    # RectStretch onto a single row or a single column hangs too
    src = [[1, 2], [3, 4]]
    for xd2, yd2 in [(3, 0), (0, 3)]:
        dst = [[0] * 4 for _ in range(4)]
        with pytest.raises(Hang):
            c_rect_stretch(src, 0, 0, 1, 1, 0, 0, xd2, yd2, dst)
    assert st.rect_stretch(jnp.array(src), (1, 4)).shape == (1, 4)
    assert st.rect_stretch(jnp.array(src), (4, 1)).shape == (4, 1)


def test_printed_pseudocode_writes_dx_pixels_and_nothing_for_dx_0():
    for dx in range(0, 20):
        for dy in range(0, 20):
            pc = pseudocode_stretch(0, 0, dx, dy)
            assert len(pc) == dx  # one short: the destination has dx + 1 pixels
            if dx > 0:
                assert pc == c_stretch(0, dx, 0, dy)[:dx]  # the same pixels, without the last one
    assert pseudocode_stretch(5, 0, 5, 9) == []


def test_printed_line_misses_its_end_point():
    for dx in range(1, 30):
        for dy in range(0, dx + 1):
            pts = pseudocode_line(0, 0, dx, dy)
            assert len(pts) == dx and pts[0] == (0, 0)
            assert (dx, dy) not in pts
            assert pts[-1][0] == dx - 1
            # the C loop (d <= dx) reaches it
            assert c_stretch(0, dx, 0, dy)[-1] == (dx, dy)


def test_printed_typos_read_literally_break_the_stepper():
    # "e <- e - dx^2" read as dx squared instead of dx2 = 2 dx: wrong indices for most sizes
    def squared(dx, dy):
        e, y, out = 2 * dy - dx, 0, []
        for _ in range(dx + 1):
            out.append(y)
            while e >= 0:
                y += 1
                e -= dx * dx
            e += 2 * dy
        return out

    wrong = sum(squared(n - 1, m - 1) != np.asarray(st.stretch_indices(n, m)).tolist() for n in range(4, 20) for m in range(2, 20))
    assert wrong > 200  # of 288 pairs


def _primitives(jaxpr, acc):
    for eqn in jaxpr.eqns:
        acc.add(eqn.primitive.name)
        for sub in jax.extend.core.jaxprs_in_params(eqn.params):
            _primitives(sub, acc)
    return acc


def test_loop_uses_only_integer_additions_and_comparisons():
    closed = jax.make_jaxpr(lambda: st.bresenham_stretch_scan(37, 11))()
    loops = [e for e in closed.jaxpr.eqns if e.primitive.name == "scan"]
    assert len(loops) == 1
    body = _primitives(loops[0].params["jaxpr"].jaxpr, set())
    assert body <= {"while", "add", "sub", "ge", "and"}, body
    assert not body & {"mul", "div", "rem", "integer_pow", "floor", "round"}
    assert loops[0].params["jaxpr"].jaxpr.outvars[-1].aval.dtype == jnp.int32


def test_index_map_properties_magnify_minify_identity():
    nd, ns = all_pairs()
    s = closed_form_np(nd, ns)
    for k, (n_dst, n_src) in enumerate(zip(nd, ns)):
        row = s[k, :n_dst]
        steps = np.diff(row)
        assert row[0] == 0 and row[-1] == (n_src - 1 if n_dst > 1 else 0)
        assert np.all(steps >= 0)
        if n_dst == n_src:
            np.testing.assert_array_equal(row, np.arange(n_dst))
        elif n_dst > n_src:  # enlarging: no source pixel is skipped
            assert np.all(steps <= 1)
        elif n_dst > 1:  # diminishing: strictly increasing, and some source pixels are skipped
            assert np.all(steps >= 1) and np.any(steps >= 2)


def test_second_octant_lines_are_not_continuous():
    # for dy > dx the stepper jumps: the largest jump is ceil(dy/dx) or floor(dy/dx)
    for dx in range(1, 30):
        for dy in range(dx + 1, 60):
            jumps = np.diff(np.asarray([p[1] for p in c_stretch(0, dx, 0, dy)]))
            assert jumps.max() >= 2
            assert set(jumps.tolist()) <= {dy // dx, -(-dy // dx)}


def test_use_counts_when_magnifying():
    nd, ns = all_pairs()
    s = closed_form_np(nd, ns)
    for k, (n_dst, n_src) in enumerate(zip(nd, ns)):
        dx, dy = n_dst - 1, n_src - 1
        if not 1 <= dy <= dx:
            continue
        c = np.bincount(s[k, :n_dst], minlength=n_src)
        assert c.sum() == n_dst
        assert c[0] == -(-dx // (2 * dy)) and c[-1] == dx // (2 * dy) + 1
        assert np.all((c[1:-1] == dx // dy) | (c[1:-1] == -(-dx // dy)))


def test_reversal_symmetry_holds_off_ties_and_breaks_by_one_on_ties():
    nd, ns = all_pairs()
    s = closed_form_np(nd, ns)
    ties_seen = 0
    for k, (n_dst, n_src) in enumerate(zip(nd, ns)):
        dx, dy = n_dst - 1, n_src - 1
        if dx == 0:
            continue
        i = np.arange(n_dst)
        row = s[k, :n_dst]
        mirrored = dy - row[::-1]  # s_{dx-i} mirrored
        tie = (2 * i * dy + dx) % (2 * dx) == 0
        np.testing.assert_array_equal(row[~tie], mirrored[~tie])
        np.testing.assert_array_equal(row[tie], mirrored[tie] + 1)
        ties_seen += tie.sum()
    assert ties_seen > 1000


# --------------------------------------------------------------------------------------------------------------
# The documented difference from pixel-centred nearest neighbour


def centred(n_dst, n_src):
    """Exact floor((i + 1/2) n_src / n_dst): the pixel-centred nearest-neighbour index."""
    return np.array([((2 * i + 1) * n_src) // (2 * n_dst) for i in range(n_dst)])


def test_jax_image_resize_nearest_is_pixel_centred_and_differs_as_documented():
    # a 2-D index image resized checks a pair of sizes per call; values row * 64 + col are exact in float32
    grid = jnp.arange(64)[:, None] * 64 + jnp.arange(64)[None, :]
    for (h, w), (oh, ow) in [((1, 2), (3, 1)), ((3, 5), (9, 7)), ((8, 9), (16, 31)), ((31, 64), (64, 9)),
                             ((16, 7), (5, 2)), ((64, 2), (7, 8)), ((9, 31), (3, 64)), ((5, 3), (1, 16))]:
        got = np.asarray(jax.image.resize(grid[:h, :w].astype(jnp.float32), (oh, ow), "nearest")).astype(int)
        np.testing.assert_array_equal(got // 64, np.repeat(centred(oh, h)[:, None], ow, 1))
        np.testing.assert_array_equal(got % 64, np.repeat(centred(ow, w)[None, :], oh, 0))
    nd, ns = all_pairs()
    s = closed_form_np(nd, ns)
    for k, (n_dst, n_src) in enumerate(zip(nd, ns)):
        ours, c = s[k, :n_dst], centred(n_dst, n_src)
        off = np.abs(ours - c).max()
        if n_dst >= n_src:
            assert off <= 1, (n_dst, n_src)  # magnifying: at most one pixel apart
        else:
            f = n_src / n_dst
            assert off < (f - 1) / 2 + 1, (n_dst, n_src)  # minifying by f: up to about (f - 1)/2
        if n_src >= 2 * n_dst:  # the centred rule never reads the first source pixel; ours always does
            assert c[0] > 0 and ours[0] == 0
        if n_src > 2 * n_dst and n_dst > 1:  # nor the last one
            assert c[-1] < n_src - 1 and ours[-1] == n_src - 1


def test_pillow_nearest_is_pixel_centred_but_breaks_some_ties_downwards():
    ties = down = 0
    for n_src in (2, 3, 5, 16, 64):
        line = Image.fromarray(np.arange(n_src, dtype=np.int32)[None, :], mode="I")
        for n_dst in (1, 3, 7, 9, 16, 17, 64, 100):
            got = np.asarray(line.resize((n_dst, 1), Image.Resampling.NEAREST))[0].astype(int)
            c = centred(n_dst, n_src)
            tie = ((2 * np.arange(n_dst) + 1) * n_src) % (2 * n_dst) == 0  # (i + 1/2) n_src / n_dst an integer
            np.testing.assert_array_equal(got[~tie], c[~tie], err_msg=str((n_dst, n_src)))
            assert np.all((got[tie] == c[tie]) | (got[tie] == c[tie] - 1))
            ties, down = ties + tie.sum(), down + (got[tie] < c[tie]).sum()
    assert 0 < down < ties  # e.g. 2 -> 7 pixels: pixel 3 reads source 0, where the exact rule says 1
    two = Image.fromarray(np.arange(2, dtype=np.int32)[None, :], mode="I")
    assert np.asarray(two.resize((7, 1), Image.Resampling.NEAREST))[0].tolist() == [0, 0, 0, 0, 1, 1, 1]
    assert centred(7, 2).tolist() == [0, 0, 0, 1, 1, 1, 1]


def test_opencv_inter_nearest_is_floor_of_i_times_scale():
    ties = down = 0
    for n_src in (2, 3, 5, 6, 16, 64):
        for n_dst in (1, 3, 7, 9, 16, 17, 34, 64, 98, 100):
            got = cv2.resize(np.arange(n_src, dtype=np.float32)[None, :], (n_dst, 1), interpolation=cv2.INTER_NEAREST)[0]
            i = np.arange(n_dst)
            want = np.minimum(i * n_src // n_dst, n_src - 1)
            tie = (i * n_src) % n_dst == 0  # i n_src / n_dst an integer: floating rounding may land just below
            np.testing.assert_array_equal(got[~tie], want[~tie])
            assert np.all((got[tie] == want[tie]) | (got[tie] == want[tie] - 1))
            ties, down = ties + tie.sum(), down + (got[tie] < want[tie]).sum()
    assert 0 < down < ties  # e.g. 6 -> 34 pixels: pixel 17 reads source 2, where the exact rule says 3
    got = cv2.resize(np.arange(6, dtype=np.float32)[None, :], (34, 1), interpolation=cv2.INTER_NEAREST)[0]
    assert got[17] == 2 and 17 * 6 // 34 == 3
    # and it is neither the stepper nor pixel-centred: 4 -> 8 reads 0 0 1 1 2 2 3 3 like the centred rule, but
    # 3 -> 5 reads 0 0 1 1 2 (centred: 0 0 1 2 2; stepper: 0 1 1 2 2)
    got = cv2.resize(np.arange(3, dtype=np.float32)[None, :], (5, 1), interpolation=cv2.INTER_NEAREST)[0]
    assert got.tolist() == [0, 0, 1, 1, 2] and centred(5, 3).tolist() == [0, 0, 1, 2, 2]
    assert np.asarray(st.stretch_indices(5, 3)).tolist() == [0, 1, 1, 2, 2]


def cv2_nearest_exact(n_dst, n_src):
    """A model of OpenCV's INTER_NEAREST_EXACT (bit-exact in 16.16 fixed point), exact integers."""
    x = np.arange(n_dst, dtype=np.int64)
    ifx = ((n_src << 16) + n_dst // 2) // n_dst
    return np.minimum((ifx // 2 - n_src % 2 + x * ifx) >> 16, n_src - 1)


def test_opencv_inter_nearest_exact_is_pixel_centred_but_breaks_some_ties_downwards():
    ties = down = 0
    for n_src in (2, 3, 5, 16, 64):
        line = np.arange(n_src, dtype=np.float32)[None, :]
        for n_dst in (1, 3, 5, 7, 9, 16, 17, 64, 100):
            got = cv2.resize(line, (n_dst, 1), interpolation=cv2.INTER_NEAREST_EXACT)[0].astype(int)
            c = centred(n_dst, n_src)
            tie = ((2 * np.arange(n_dst) + 1) * n_src) % (2 * n_dst) == 0
            np.testing.assert_array_equal(got[~tie], c[~tie], err_msg=str((n_dst, n_src)))
            assert np.all((got[tie] == c[tie]) | (got[tie] == c[tie] - 1))
            ties, down = ties + tie.sum(), down + (got[tie] < c[tie]).sum()
    assert 0 < down < ties
    # 2 -> 5 pixels: the centre of pixel 2 falls exactly on the border of the two source pixels
    two = np.arange(2, dtype=np.float32)[None, :]
    assert cv2.resize(two, (5, 1), interpolation=cv2.INTER_NEAREST_EXACT)[0].tolist() == [0, 0, 0, 1, 1]
    assert centred(5, 2).tolist() == [0, 0, 1, 1, 1]
    # not the same tie rule as Pillow's: 2 -> 7 is [0, 0, 0, 0, 1, 1, 1] in Pillow and centred here
    assert cv2.resize(two, (7, 1), interpolation=cv2.INTER_NEAREST_EXACT)[0].tolist() == centred(7, 2).tolist()
    # what it computes: 16.16 fixed point, step ifx = round(2**16 n_src / n_dst), start ifx // 2 - n_src % 2
    for n_src, n_dst in [(1024, 1300), (1024, 390), (512, 4097), (1000, 129), (7, 1500), (2048, 700)]:
        got = cv2.resize(np.arange(n_src, dtype=np.float32)[None, :], (n_dst, 1), interpolation=cv2.INTER_NEAREST_EXACT)[0]
        np.testing.assert_array_equal(got.astype(np.int64), cv2_nearest_exact(n_dst, n_src), err_msg=str((n_dst, n_src)))
    # which, on long lines, is off the pixel-centred rule by one also next to (not on) the ties
    i = np.arange(1300)
    c, tie = centred(1300, 1024), ((2 * i + 1) * 1024) % 2600 == 0
    off = cv2_nearest_exact(1300, 1024) != c
    assert np.flatnonzero(off & ~tie).tolist() == [1283]  # centre at 1011.003: just past a border, read as 1010
    # on a 2-D image it is separable, like the others: rows and columns follow the same 1-D rule
    grid = (np.arange(5)[:, None] * 16 + np.arange(9)[None, :]).astype(np.float32)
    got = cv2.resize(grid, (4, 11), interpolation=cv2.INTER_NEAREST_EXACT).astype(int)
    rows = cv2.resize(np.arange(5, dtype=np.float32)[:, None], (1, 11), interpolation=cv2.INTER_NEAREST_EXACT)[:, 0]
    cols = cv2.resize(np.arange(9, dtype=np.float32)[None, :], (4, 1), interpolation=cv2.INTER_NEAREST_EXACT)[0]
    np.testing.assert_array_equal(got, rows.astype(int)[:, None] * 16 + cols.astype(int)[None, :])


def test_integer_zoom_replicates_unevenly_and_the_gems_own_zoom_evenly():
    uneven = []
    for n_src in range(2, 12):
        for k in range(2, 7):
            # n_dst = k n_src: pixel-centred replication gives every pixel k copies
            assert np.all(np.bincount(centred(k * n_src, n_src)) == k)
            counts = np.bincount(np.asarray(st.stretch_indices(k * n_src, n_src)), minlength=n_src)
            assert counts.sum() == k * n_src
            if not np.all(counts == k):
                uneven.append((n_src, k))
            # n_dst - 1 = k (n_src - 1): the stepper's own zoom by k; interior pixels k copies, the ends about k/2
            c = np.bincount(np.asarray(st.stretch_indices(k * (n_src - 1) + 1, n_src)))
            assert np.all(c[1:-1] == k) and c[0] == -(-k // 2) and c[-1] == k // 2 + 1
    # doubling happens to come out even; every other factor k >= 3 from n_src >= 3 does not
    assert sorted(uneven) == [(n, k) for n in range(3, 12) for k in range(3, 7)]
    assert np.bincount(np.asarray(st.stretch_indices(9, 3))).tolist() == [2, 4, 3]


# --------------------------------------------------------------------------------------------------------------
# Rectangles, spans and circles


@pytest.mark.parametrize(
    "src_hw, dst_hw, flip",
    [((5, 7), (11, 3), (False, False)), ((6, 4), (2, 9), (True, False)), ((3, 8), (8, 8), (False, True)), ((9, 9), (4, 13), (True, True))],
)
def test_rect_stretch_matches_the_c_reference_model(src_hw, dst_hw, flip):
    (h, w), (oh, ow) = src_hw, dst_hw
    img = np.random.default_rng(h * 100 + w).integers(0, 256, (h, w))
    dst = [[-1] * ow for _ in range(oh)]
    ys1, ys2 = (h - 1, 0) if flip[0] else (0, h - 1)
    xs1, xs2 = (w - 1, 0) if flip[1] else (0, w - 1)
    c_rect_stretch(img.tolist(), xs1, ys1, xs2, ys2, 0, 0, ow - 1, oh - 1, dst)
    got = np.asarray(st.rect_stretch(jnp.asarray(img), (oh, ow), reverse=flip))
    np.testing.assert_array_equal(got, np.array(dst))


def test_rect_stretch_dtypes_channels_jit_and_vmap(x64):
    rng = np.random.default_rng(1)
    imgs = rng.integers(0, 256, (3, 12, 10, 3)).astype(np.uint8)
    f = jax.jit(jax.vmap(lambda im: st.rect_stretch(im, (17, 6))))
    out = np.asarray(f(jnp.asarray(imgs)))
    r, c = np.asarray(st.stretch_indices(17, 12)), np.asarray(st.stretch_indices(6, 10))
    np.testing.assert_array_equal(out, imgs[:, r][:, :, c])
    assert out.dtype == np.uint8 and out.shape == (3, 17, 6, 3)
    for dt in (np.float32, np.float64):
        o = st.rect_stretch(jnp.asarray(imgs[0, ..., 0], dt), (5, 21))
        assert o.dtype == dt
        np.testing.assert_array_equal(np.asarray(o), imgs[0, ..., 0][np.asarray(st.stretch_indices(5, 12))][:, np.asarray(st.stretch_indices(21, 10))])


def test_gather_is_differentiable_in_the_pixel_values(x64):
    img = jnp.asarray(np.random.default_rng(2).normal(size=(6, 5)))
    assert img.dtype == jnp.float64
    f = lambda im: st.rect_stretch(im, (9, 4))
    check_grads(f, (img,), order=1, modes=("fwd", "rev"))
    # the gradient of the sum counts how often each source pixel is read
    g = np.asarray(jax.grad(lambda im: jnp.sum(f(im)))(img))
    rc = np.bincount(np.asarray(st.stretch_indices(9, 6)), minlength=6)
    cc = np.bincount(np.asarray(st.stretch_indices(4, 5)), minlength=5)
    np.testing.assert_array_equal(g, np.outer(rc, cc))


def midpoint_half_widths(r):
    """Half-width per row offset 0..r from the C code's circle loop (reference model)."""
    hw = {}

    def write(x, y, v):
        hw.setdefault(y, set()).add(x)

    c_circle_stretch(0, 0, 0, 0, r, lambda x, y: 0, write)
    return hw


def test_circle_half_widths_match_the_c_circle_loop():
    for r in (2, 3, 4, 5, 8, 13, 21, 50):
        rows = midpoint_half_widths(r)
        assert sorted(rows) == list(range(-r, r + 1))
        want = [max(rows[d]) for d in range(r + 1)]
        for d in range(r + 1):
            assert rows[d] == rows[-d] == set(range(-want[d], want[d] + 1))  # contiguous, symmetric chords
        hw = np.asarray(st.circle_half_widths(r))
        np.testing.assert_array_equal(hw, want)
        d = np.arange(r + 1)
        assert np.all(np.abs(hw**2 + d**2 - r * r) <= r)  # on the circle to within the midpoint rule
        assert np.all(np.diff(hw) <= 0)


@pytest.mark.parametrize("r, w", [(2, 5), (3, 9), (6, 4), (10, 23)])
def test_circle_stretch_matches_the_c_reference_model(r, w):
    img = np.random.default_rng(r).integers(1, 256, (2 * r + 1, w))
    out = np.zeros((2 * r + 1, 2 * r + 1), int)
    written, rows_read = np.zeros_like(out, bool), set()

    def read(x, y):
        rows_read.add(y)
        return img[y, x]

    def write(x, y, v):
        out[y, x], written[y, x] = v, True

    c_circle_stretch(0, w - 1, r, r, r, read, write)
    got, mask = st.circle_stretch(jnp.asarray(img), r)
    np.testing.assert_array_equal(np.asarray(mask), written)
    np.testing.assert_array_equal(np.asarray(got), out)
    # the C code documents the source rectangle as rows 0 .. 2r - 1 and reads row 2r as well
    assert rows_read == set(range(2 * r + 1)) and 2 * r in rows_read


def test_c_circle_stretch_never_returns_for_r_0_and_1_and_ours_does():
    for r in (0, 1):
        with pytest.raises(Hang):
            c_circle_stretch(0, 3, 5, 5, r, lambda x, y: 0, lambda x, y, v: None)
    out0, m0 = st.circle_stretch(jnp.array([[7, 8, 9]]), 0)
    assert np.asarray(out0).tolist() == [[7]] and np.asarray(m0).tolist() == [[True]]
    out1, m1 = st.circle_stretch(jnp.arange(9).reshape(3, 3), 1)
    assert np.asarray(m1).tolist() == [[False, True, False], [True, True, True], [False, True, False]]
    assert np.asarray(out1).tolist() == [[0, 0, 0], [3, 4, 5], [0, 6, 0]]
    # r = 2 and above never meet a one-pixel chord
    for r in range(2, 40):
        assert min(max(v) for v in midpoint_half_widths(r).values()) >= 1


def test_circle_area_and_channels():
    r = 60
    img = np.zeros((2 * r + 1, 40, 3), np.uint8) + np.arange(1, 4, dtype=np.uint8)
    out, mask = st.circle_stretch(jnp.asarray(img), r)
    area = int(np.asarray(mask).sum())
    assert abs(area - np.pi * r * r) < 2 * np.pi * r  # within one boundary ring of the true disc
    m = np.asarray(mask)
    assert np.array_equal(m, m[::-1]) and np.array_equal(m, m[:, ::-1]) and np.array_equal(m, m.T)
    assert np.all(np.asarray(out)[m] == [1, 2, 3]) and np.all(np.asarray(out)[~m] == 0)


def test_span_stretch_onto_a_trapezium_under_jit():
    h, w, out_w = 8, 11, 30
    img = np.random.default_rng(3).integers(0, 99, (h, w))
    left = np.array([10, 9, 8, 7, 6, 5, 4, 3])
    right = np.array([19, 20, 21, 22, 23, 24, 25, 40])  # the last span runs past the edge: clipped
    out, mask = jax.jit(st.span_stretch, static_argnums=3)(jnp.asarray(img), jnp.asarray(left), jnp.asarray(right), out_w)
    out, mask = np.asarray(out), np.asarray(mask)
    for k in range(h):
        n = right[k] - left[k] + 1
        full = img[k][np.asarray(st.stretch_indices(int(n), w))]
        lo, hi = left[k], min(right[k], out_w - 1)
        np.testing.assert_array_equal(out[k, lo : hi + 1], full[: hi - lo + 1])
        assert mask[k].sum() == hi - lo + 1 and not out[k, ~mask[k]].any()
    # an empty span (right < left) writes nothing
    o, m = st.span_stretch(jnp.ones((1, 3)), jnp.array([5]), jnp.array([4]), 8)
    assert not np.asarray(m).any() and not np.asarray(o).any()


def test_bad_inputs_raise_value_error():
    for bad in (0, -3, 2.5, "4", True, None):
        with pytest.raises(ValueError):
            st.stretch_indices(bad, 4)
        with pytest.raises(ValueError):
            st.bresenham_stretch_scan(4, bad)
    assert int(st.stretch_indices(50_000, 50_000)[-1]) == 49_999  # static sizes: 64-bit host arithmetic
    with pytest.raises(ValueError, match="32-bit"):
        st.span_stretch(jnp.zeros((1, 50_000), jnp.uint8), jnp.zeros(1, int), jnp.ones(1, int), 50_000)
    with pytest.raises(ValueError, match="32-bit"):  # a span much longer than the output
        st.span_stretch(jnp.zeros((1, 50_000), jnp.uint8), jnp.array([-10**6]), jnp.array([10**6]), 8)
    with pytest.raises(ValueError):
        st.stretch_line(jnp.float32(1.0), 4)
    with pytest.raises(ValueError):
        st.stretch_line(jnp.zeros((3, 0)), 4)
    with pytest.raises(ValueError):
        st.stretch_line(jnp.zeros(5), 4, axis=2)
    with pytest.raises(ValueError):
        st.rect_stretch(jnp.zeros(5), (3, 3))
    with pytest.raises(ValueError):
        st.rect_stretch(jnp.zeros((4, 4)), (3,))
    with pytest.raises(ValueError):
        st.rect_stretch(jnp.zeros((4, 4)), (0, 3))
    with pytest.raises(ValueError, match="2r \\+ 1"):
        st.circle_stretch(jnp.zeros((6, 4)), 3)  # the C code's documented 2r rows are one short
    for bad_r in (-1, 1.5, False):
        with pytest.raises(ValueError):
            st.circle_half_widths(bad_r)
    with pytest.raises(ValueError):
        st.span_stretch(jnp.zeros((3, 4)), jnp.zeros(2, int), jnp.ones(3, int), 5)
    with pytest.raises(ValueError):
        st.span_stretch(jnp.zeros((3, 4)), jnp.full(3, 0.5), jnp.ones(3, int), 5)


def test_stretch_line_along_an_axis():
    x = jnp.arange(24).reshape(2, 3, 4)
    y = st.stretch_line(x, 7, axis=1)
    np.testing.assert_array_equal(np.asarray(y), np.asarray(x)[:, np.asarray(st.stretch_indices(7, 3))])
    z = st.stretch_line(x, 5, reverse=True)
    np.testing.assert_array_equal(np.asarray(z), np.asarray(x)[..., np.asarray(st.stretch_indices(5, 4, reverse=True))])


def test_sizes_past_int32_raise_instead_of_wrapping_around():
    # the indices are int32: a source longer than 2**31 pixels would wrap around to negative indices
    with pytest.raises(ValueError, match="int32"):
        st.stretch_indices(3, 2**32)
    with pytest.raises(ValueError, match="int32"):
        st.stretch_indices(3, 2**31 + 5, reverse=True)
    assert np.asarray(st.stretch_indices(3, 2**31 - 1)).tolist() == [0, 2**30 - 1, 2**31 - 2]  # the largest that fits


def test_span_ends_past_int32_are_refused_not_truncated():
    # int64 span ends are not silently cast to int32 (2**40 would become 0) before they are checked
    img = jnp.ones((1, 3))
    with pytest.raises(ValueError, match="32-bit"):
        st.span_stretch(img, np.array([0]), np.array([2**40]), 5)
    with pytest.raises(ValueError, match="32-bit"):
        st.span_stretch(img, np.array([-(2**33)]), np.array([2]), 5)
    with pytest.raises(ValueError, match="integer"):
        st.span_stretch(img, np.array([True]), np.array([2]), 5)  # booleans are not column numbers


def test_rect_stretch_arguments_raise_value_error():
    img = jnp.zeros((3, 3))
    for bad in (True, (True,), (True, False, True), "ab"):
        with pytest.raises(ValueError, match="reverse"):
            st.rect_stretch(img, (4, 4), reverse=bad)
    for bad in (4, (4, 4, 4), None):
        with pytest.raises(ValueError, match="out_hw"):
            st.rect_stretch(img, bad)
