"""Tests of gems.image.colorreduce (GG III, I.4, Bragg's colour reduction filter).

The book rule is checked three ways: against hashes of the compiled rgbvary.c's output (glibc tables), against a
pure-Python model of the C code, and, for its expectation, by exact rationals, an exhaustive sweep of the tables and
Monte Carlo with a negative control (alpha = gems.stats.ALPHA = 1e-3).
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import subprocess
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import ndimage
from scipy import stats as st

from gems.image import colorreduce as cr
from gems.stats import ALPHA

KEY = jax.random.key(4)
TABLES = cr.jitter_tables(KEY)
BALANCED = cr.jitter_tables(KEY, balanced=True)
C_TABLES = cr.c_jitter_tables(1)


# --------------------------------------------------------------------------------------------
# a pure-Python model of rgbvary.c, line by line (unsigned char arithmetic, the jitter macros)


def rgbvary_c_model(img, noise_level, tables, x0=0, y0=0):
    irand, uranx, urany = (list(map(int, np.asarray(t))) for t in tables)
    size = len(irand)
    mask = size - 1
    out = np.array(img, dtype=np.uint8, copy=True)
    h, w, _ = out.shape
    for r in range(h):
        for col in range(w):
            x, y = x0 + col, y0 + r
            rgb = [int(c) for c in out[r, col]]
            if noise_level == 0:
                rgb = [c & 0xF8 for c in rgb]
            else:
                for i in range(3):
                    if rgb[i] < 248:
                        p = rgb[i] % 8
                        ux = uranx[((x + (y << 2)) + irand[(x + i) & mask]) & mask] / size  # a C double
                        q = int(ux * 9.0)
                        if p <= q:
                            rgb[i] = (rgb[i] + 8) & 0xFF  # unsigned char
                        uy = urany[((y + (x << 2)) + irand[(y + i) & mask]) & mask] / size
                        q = 8 * (int(uy * float(2 * noise_level) + 0.5) - noise_level)
                        q += rgb[i]
                        if 0 <= q <= 255:
                            rgb[i] = q
                        rgb[i] &= 0xF8
            out[r, col] = rgb
    return out


def _test_image(h, w, seed=0):
    """Random pixels with the edge values 0, 7, 8, 247, 248, 255 planted in every channel."""
    img = np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)
    img[0, :6] = np.array([0, 7, 8, 247, 248, 255], np.uint8)[:, None]
    return img


# --------------------------------------------------------------------------------------------
# the gem's C code, reproduced


def test_glibc_rand_model_gives_the_known_first_values():
    # the first outputs of glibc's rand() without srand (seed 1), as every glibc program prints them
    assert cr.glibc_rand(5) == [1804289383, 846930886, 1681692777, 1714636915, 1957747793]
    t = cr.c_jitter_tables(1)  # compiled rgbvary.c's jitter_init() printed these entries on glibc
    assert [int(t.uranx[0]), int(t.uranx[1]), int(t.uranx[1023])] == [359, 966, 234]
    assert [int(t.urany[0]), int(t.urany[1023]), int(t.irand[0]), int(t.irand[1023])] == [299, 499, 951, 782]


def test_glibc_rand_takes_the_seed_as_an_unsigned_int():
    # srand(unsigned) stores the seed as an int32 and runs Schrage's method in signed arithmetic; printed by a
    # C program (srand(s); rand() ...) on glibc 2.36. srand(0) is srand(1).
    assert cr.glibc_rand(3, 2147483653) == [902410239, 292943431, 1491539546]
    assert cr.glibc_rand(1, 4294967295) == [254925627]
    assert cr.glibc_rand(4, 0) == cr.glibc_rand(4, 1)
    for bad in (-1, 2**32, 1.5, True):
        with pytest.raises(ValueError, match="seed"):
            cr.glibc_rand(3, bad)


# sha256 of the 40x48x3 uint8 output (row-major, R G B per pixel) of the book's rgbvary.c on the image
# R = (48 y + x) & 255, G = (7 R + 3) & 255, B = 255 - R, at every noise level, with jitter_init()'s tables from
# glibc's rand() without srand (seed 1). How they were made, so that a reader can make them again:
#   1. rgbvary.c from https://github.com/erich666/GraphicsGems, gemsiii/rgbvary.c (commit 3f85c80f5bae), unchanged;
#   2. the driver below (ours): `gcc -O0 -o drv drv.c rgbvary.c && ./drv > out.hex` on a glibc system (made with
#      gcc 12 and glibc 2.36); line n of out.hex is the output at noise level n, as hex;
#   3. sha256 of bytes.fromhex(line). test_digests_are_remade_from_the_c_source does all of this when the
#      environment variable GG3_RGBVARY_C names a copy of rgbvary.c and a C compiler is on the PATH.
C_DRIVER = r"""
#include <stdio.h>
void rgbvary(unsigned char rgb[3], int noise_level, int x, int y);
void jitter_init();
int main(void) {
    jitter_init();
    for (int n = 0; n <= 8; n++) {
        for (int y = 0; y < 40; y++)
            for (int x = 0; x < 48; x++) {
                int r = (48 * y + x) & 255;
                unsigned char rgb[3] = {r, (7 * r + 3) & 255, 255 - r};
                rgbvary(rgb, n, x, y);
                printf("%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
            }
        printf("\n");
    }
    return 0;
}
"""
C_GOLDEN = {
    0: "fea5d52d27e1715706d13f13ec0cc8951b0719f9e9a9f80ed204f4f2054e00ae",
    1: "c33c994dcb3dfcee233f16be9146b56f57148f73fa6610bbbb8c2f603214d519",
    2: "a44a20c5682a99ac5dbcaf390059c585217f91deefa8a05fe715b1637cd6e821",
    3: "e4386468ce1fab1abffff0d9f41fade20a555b985f3642d81afdf1f571f2bce4",
    4: "f8af0037772f87666210c933629746d3ff06451765feeaaa33e98d2cb7cc0095",
    5: "512e9f252d23d94eb8d19edfbbc9134b8c89b65d2ab86c3a67cb6733ca8f0477",
    6: "32a9fb02906a937bd11c765d99b3ede2ce36aa9f7530359805b0efe0bf151647",
    7: "93d7cd97a8a56d5a957ac88215d209cbbe41449d3617fcc0ca4ebe447f277b97",
    8: "8c341076e5b1519ed86b4e7b8c9aba3916566b69b0a7e159531f37cf32f7f61d",
}


def _golden_image():
    y, x = np.mgrid[0:40, 0:48]
    r = (48 * y + x) & 255
    return np.stack([r, (7 * r + 3) & 255, 255 - r], -1).astype(np.uint8)


@pytest.mark.parametrize("noise", sorted(C_GOLDEN))
def test_book_rule_is_bit_exact_with_the_compiled_c_code(noise):
    out = np.asarray(cr.rgbvary(_golden_image(), noise, C_TABLES))
    assert hashlib.sha256(out.tobytes()).hexdigest() == C_GOLDEN[noise]


@pytest.mark.skipif(not os.environ.get("GG3_RGBVARY_C") or not shutil.which("cc"), reason="opt-in: set GG3_RGBVARY_C to a copy of rgbvary.c")
def test_digests_are_remade_from_the_c_source(tmp_path):
    (tmp_path / "drv.c").write_text(C_DRIVER)
    subprocess.run(["cc", "-O0", "-w", "-o", str(tmp_path / "drv"), str(tmp_path / "drv.c"), os.environ["GG3_RGBVARY_C"]], check=True)
    lines = subprocess.run([str(tmp_path / "drv")], check=True, capture_output=True, text=True).stdout.split()
    for n, line in enumerate(lines):
        c_out = np.frombuffer(bytes.fromhex(line), np.uint8).reshape(40, 48, 3)
        assert hashlib.sha256(c_out.tobytes()).hexdigest() == C_GOLDEN[n], n
        np.testing.assert_array_equal(np.asarray(cr.rgbvary(_golden_image(), n, C_TABLES)), c_out, err_msg=f"noise {n}")


def test_book_rule_matches_the_reference_model_for_every_noise_level_and_an_offset():
    img = _test_image(40, 48)
    for n in range(9):
        out = np.asarray(cr.rgbvary(img, n, TABLES, origin=(300, 1017)))
        np.testing.assert_array_equal(out, rgbvary_c_model(img, n, TABLES, 300, 1017), err_msg=f"noise {n}")


def test_book_rule_leaves_values_from_248_unmasked_and_masks_the_rest():
    img = _test_image(40, 48, seed=1)
    v = img.astype(int)
    for n, out in ((0, cr.rgbvary(img, 0, TABLES)), (2, cr.rgbvary(img, 2, TABLES))):
        o = np.asarray(out).astype(int)
        if n == 0:
            np.testing.assert_array_equal(o, v & 0xF8)
        else:
            np.testing.assert_array_equal(o[v >= 248], v[v >= 248])  # 249..255 keep their low bits: not 15-bit
            assert np.all(o[v < 248] % 8 == 0)
            assert np.any(o[v >= 249] % 8 != 0)
    u = np.asarray(cr.rgbvary(img, 2, TABLES, rule="unbiased")).astype(int)
    assert np.all(u % 8 == 0) and u.max() <= 248


def test_jitter_is_keyed_to_the_position_so_tiles_and_frames_agree():
    img = _test_image(40, 48, seed=2)
    for rule in ("book", "unbiased"):
        full = np.asarray(cr.rgbvary(img, 2, TABLES, rule=rule))
        again = np.asarray(cr.rgbvary(img.copy(), 2, TABLES, rule=rule))
        tile = np.asarray(cr.rgbvary(img[16:40, 8:48], 2, TABLES, rule=rule, origin=(8, 16)))
        np.testing.assert_array_equal(full, again)  # the next frame of a still scene: no snow
        np.testing.assert_array_equal(full[16:40, 8:48], tile)
        # but it is not the same perturbation everywhere: a flat grey picks several levels
        flat = np.asarray(cr.rgbvary(np.full((40, 48, 3), 100, np.uint8), 2, TABLES, rule=rule))
        assert len(np.unique(flat)) >= 3


def test_rgbvary_jit_with_traced_origin_and_vmap_over_images():
    imgs = np.stack([_test_image(40, 48, seed=s) for s in range(3)])
    f = jax.jit(lambda im, ox, n: cr.rgbvary(im, n, TABLES, origin=(ox, 5)))
    batched = np.asarray(f(imgs, 7, 2))
    np.testing.assert_array_equal(np.asarray(f(imgs, 7, 0)), imgs & 0xF8)  # a traced noise level 0: the mask path
    vm = np.asarray(jax.vmap(lambda im: cr.rgbvary(im, 2, TABLES, origin=(7, 5)))(imgs))
    for i in range(3):
        ref = np.asarray(cr.rgbvary(imgs[i], 2, TABLES, origin=(7, 5)))
        np.testing.assert_array_equal(batched[i], ref)
        np.testing.assert_array_equal(vm[i], ref)


# --------------------------------------------------------------------------------------------
# the expectation: exact rationals, the exhaustive table sweep, Monte Carlo


def test_book_rule_expectation_is_the_sawtooth_in_exact_rationals():
    # closed form, independent of the module: P(+8) = #{j : floor(9j/1024) >= p}/1024 = (1024 - ceil(1024 p/9))/1024
    want = [Fraction(-p) + 8 * Fraction(1024 - math.ceil(Fraction(1024 * p, 9)), 1024) for p in range(8)]
    for n in (1, 2, 8):
        for v in (72, 96, 120):  # far enough from 0 and 255 that no noise step is rejected
            got = [cr.expected_output(v + p, n) - (v + p) for p in range(8)]
            assert got == want, (n, v)
    assert [round(float(w), 2) for w in want] == [8.0, 6.11, 4.22, 2.33, 0.44, -1.45, -3.34, -5.23]
    assert abs(float(sum(want) / 8) - 1.385) < 1e-3  # the mean bias of the interior: +1.39 levels
    assert want[0] - (want[7] - 8) > 14  # the jump at each band edge
    assert cr.expected_output(0, 2) == 10 and cr.expected_output(0, 0) == 0  # black turns grey unless noise is 0
    assert cr.expected_output(250, 2) == 250  # the pass-through


def test_book_rule_noise_is_zero_mean_only_for_some_levels():
    # the rounded noise k = (int)(j/1024 * 2n + 0.5) over the 1024 table levels: E[k] = n exactly for n = 1, 2, 4, 8
    mean_noise = {n: 8 * (Fraction(sum(int(j / 1024 * (2.0 * n) + 0.5) for j in range(1024)), 1024) - n) for n in range(1, 9)}
    assert mean_noise == {1: 0, 2: 0, 3: Fraction(-1, 64), 4: 0, 5: Fraction(-1, 32), 6: Fraction(-1, 32), 7: Fraction(-3, 64), 8: 0}
    sawtooth = [cr.expected_output(96 + p, 2) - (96 + p) for p in range(8)]
    for n in range(1, 9):
        assert [cr.expected_output(96 + p, n) - (96 + p) for p in range(8)] == [b + mean_noise[n] for b in sawtooth], n


def test_unbiased_rule_expectation_is_the_input_for_every_level_and_noise():
    for n in range(9):
        assert all(cr.expected_output(v, n, "unbiased") == v for v in range(249)), n
        assert all(cr.expected_output(v, n, "unbiased") == 248 for v in range(249, 256)), n


_FLAT = jnp.broadcast_to(jnp.arange(256, dtype=jnp.uint8)[:, None, None, None], (256, 16, 16, 3))


def _exhaustive_tables(size):
    # irand = 0, uranx = urany = identity: (x, y) -> (x + 4y, 4x + y) mod N has determinant -15 (odd), so it
    # is a bijection of the N x N pixels onto all pairs (j_x, j_y): the image mean IS the exact expectation
    ident = jnp.arange(size, dtype=jnp.int32)
    return cr.JitterTables(jnp.zeros(size, jnp.int32), ident, ident)


@pytest.mark.parametrize("rule", ["book", "unbiased"])
def test_expected_output_equals_an_exhaustive_sweep_of_the_jitter_tables(rule):
    size = 16
    tab = _exhaustive_tables(size)
    jx, jy = (np.asarray(a) for a in cr.jitter(np.arange(size)[None, :], np.arange(size)[:, None], 0, tab))
    assert len(set(zip(jx.ravel().tolist(), jy.ravel().tolist()))) == size * size
    imgs = np.asarray(_FLAT)  # every level v, a flat 16 x 16 patch each
    for n in (0, 2, 5):
        sums = np.asarray(cr.rgbvary(imgs, n, tab, rule=rule)).astype(np.int64).sum(axis=(1, 2))  # (256, 3)
        for v in range(256):
            assert all(Fraction(int(s), size * size) == cr.expected_output(v, n, rule, size=size) for s in sums[v]), (n, v)


def test_expected_output_with_the_gems_1024_tables_by_exhaustive_sweep():
    tab = _exhaustive_tables(1024)
    img = np.empty((1024, 1024, 3), np.uint8)
    img[..., :] = np.array([3, 100, 247], np.uint8)
    sums = np.asarray(cr.rgbvary(img, 2, tab)).astype(np.int64).sum(axis=(0, 1))
    assert [Fraction(int(s), 1024**2) for s in sums] == [cr.expected_output(v, 2) for v in (3, 100, 247)]




@jax.jit
def _patch_means(keys):
    """(K, 2, 256): for each key's tables, the mean output of a flat 16x16 patch of every level (book, unbiased)."""

    def one(key):
        t = cr.jitter_tables(key)
        return jnp.stack([jnp.mean(cr.rgbvary(_FLAT, 2, t, rule=r).astype(jnp.float32), axis=(1, 2, 3)) for r in ("book", "unbiased")])

    return jax.vmap(one)(keys)


_MEANS = {}


def _bias_test(unbiased: bool, levels):
    """Per level v: a t-test over 16 independent table draws of the mean of a flat 16x16 patch; Bonferroni."""
    if not _MEANS:
        _MEANS["m"] = np.asarray(_patch_means(jax.random.split(jax.random.key(2024), 16)), np.float64)
    m = _MEANS["m"][:, int(unbiased), levels]  # (16, L)
    diff = m - np.asarray(levels, np.float64)
    sd = diff.std(axis=0, ddof=1)
    deterministic = sd == 0
    t = np.where(deterministic, 0.0, diff.mean(0) / np.where(deterministic, 1.0, sd / 4.0))
    p = np.where(deterministic, np.where(diff.mean(0) == 0, 1.0, 0.0), 2 * st.t.sf(np.abs(t), 15))
    return min(1.0, len(levels) * p.min())


def test_monte_carlo_unbiased_rule_keeps_local_means_and_the_book_rule_does_not():
    levels = list(range(249))
    assert _bias_test(True, levels) >= ALPHA  # E[out | v] = v is not rejected at alpha = 1e-3 (Bonferroni)
    assert _bias_test(False, levels) < ALPHA  # negative control: the same test, same size, rejects the book rule
    assert _bias_test(False, [96]) < ALPHA and _bias_test(False, [103]) < ALPHA  # +8 and -5.23 levels, each alone
    assert _bias_test(True, [96]) >= ALPHA and _bias_test(True, [103]) >= ALPHA


# --------------------------------------------------------------------------------------------
# the competitors


def test_bayer_matrix_and_tile_means_are_exact():
    assert sorted(cr.BAYER8.ravel().tolist()) == list(range(64))
    img = np.broadcast_to(np.arange(256, dtype=np.uint8)[:, None, None, None], (256, 8, 8, 3))
    out = np.asarray(cr.bayer_dither(img)).astype(int)
    assert np.all(out % 8 == 0)
    np.testing.assert_array_equal(out.sum(axis=(1, 2))[:, 0], 64 * np.minimum(np.arange(256), 248))
    # shifting the origin by a whole tile changes nothing, by a pixel it does
    np.testing.assert_array_equal(out, np.asarray(cr.bayer_dither(img, origin=(8, 16))))
    assert not np.array_equal(out, np.asarray(cr.bayer_dither(img, origin=(1, 0))))


def floyd_steinberg_reference(img):
    """Floyd-Steinberg in plain Python integers: the module's documented arithmetic (units of 2**-16 level), loop by loop."""
    unit = 1 << 16
    h, w, c = img.shape
    acc = np.zeros((h, w, c), dtype=np.int64)
    out = np.zeros((h, w, c), dtype=np.uint8)
    for y in range(h):
        for x in range(w):
            for k in range(c):
                t = unit * min(int(img[y, x, k]), 248) + int(acc[y, x, k])
                level = min(max((t + 4 * unit) // (8 * unit), 0), 31)
                out[y, x, k] = 8 * level
                e = t - 8 * unit * level
                a7, a3, a5 = (7 * e) // 16, (3 * e) // 16, (5 * e) // 16
                for dy, dx, share in ((0, 1, a7), (1, -1, a3), (1, 0, a5), (1, 1, e - a7 - a3 - a5)):
                    if 0 <= y + dy < h and 0 <= x + dx < w:
                        acc[y + dy, x + dx, k] += share
    return out


def floyd_steinberg_textbook(img):
    """The textbook algorithm in float64 (Floyd & Steinberg 1976): raster order, nearest of 0, 8, ..., 248 (ties up),
    the error pushed 7/16 right, 3/16 below left, 5/16 below, 1/16 below right. Independent of the module."""
    a = np.minimum(img.astype(np.float64), 248.0)
    h, w, _ = a.shape
    out = np.zeros(a.shape, np.uint8)
    for y in range(h):
        for x in range(w):
            new = np.clip(np.floor(a[y, x] / 8 + 0.5), 0, 31) * 8
            e = a[y, x] - new
            out[y, x] = new
            if x + 1 < w:
                a[y, x + 1] += e * 7 / 16
            if y + 1 < h:
                if x > 0:
                    a[y + 1, x - 1] += e * 3 / 16
                a[y + 1, x] += e * 5 / 16
                if x + 1 < w:
                    a[y + 1, x + 1] += e / 16
    return out


def test_floyd_steinberg_matches_the_reference_loop_and_keeps_the_mean():
    img = _test_image(20, 24, seed=3)
    np.testing.assert_array_equal(np.asarray(cr.floyd_steinberg(img)), floyd_steinberg_reference(img))
    ramp = np.broadcast_to(np.linspace(0, 240, 128).round().astype(np.uint8)[None, :, None], (64, 128, 3))
    out = np.asarray(cr.floyd_steinberg(ramp)).astype(float)
    assert np.all(out % 8 == 0)
    assert abs(out.mean() - ramp.mean()) < 0.1  # error diffusion loses only what falls off the edges
    both = np.asarray(cr.floyd_steinberg(np.stack([img, img[::-1]])))
    np.testing.assert_array_equal(both[1], np.asarray(cr.floyd_steinberg(img[::-1])))


def test_floyd_steinberg_is_the_textbook_algorithm():
    # the fixed point must be fine enough that the weights are really 7/16, 3/16, 5/16, 1/16: an error kept in
    # 1/16 of a level with floored shares disagreed with the float64 algorithm on 15-19 % of the pixels
    smooth = np.stack([*np.meshgrid(np.linspace(20, 230, 40), np.linspace(0, 90, 32)), np.full((32, 40), 127.0)], -1)
    for img in (_test_image(24, 32, seed=7), smooth.round().astype(np.uint8)):
        got, want = np.asarray(cr.floyd_steinberg(img)), floyd_steinberg_textbook(img)
        assert np.mean(got != want) <= 0.005, np.mean(got != want)


def test_local_means_on_a_ramp_rank_the_methods():
    # a slow ramp 40 .. 104 over 256 columns: four columns per level, where truncation shows eight bands
    row = (40 + np.arange(256) / 4).astype(np.uint8)
    ramp = np.ascontiguousarray(np.broadcast_to(row[None, :, None], (64, 256, 3)))
    ref = np.asarray(cr.local_mean(ramp, 3.0), np.float64)
    err = {}
    for name, out in {
        "truncate": cr.truncate15(ramp),
        "book": cr.rgbvary(ramp, 2, TABLES),
        "unbiased": cr.rgbvary(ramp, 2, BALANCED, rule="unbiased"),
        "bayer": cr.bayer_dither(ramp),
        "floyd": cr.floyd_steinberg(ramp),
    }.items():
        d = (np.asarray(cr.local_mean(out, 3.0), np.float64) - ref)[8:-8, 8:-8]
        # bias, and banding: the spread along the ramp of the column means of the local-mean error (the
        # column mean averages the grain away; what is left is structure that follows the level)
        err[name] = (d.mean(), d.mean(axis=0).std())
    # the book rule's bias is +1.39 in expectation; one set of 1024 i.i.d. table entries moves it by ~0.3
    assert abs(err["truncate"][0] + 3.5) < 0.1 and abs(err["book"][0] - 1.39) < 0.5
    for good in ("unbiased", "bayer", "floyd"):
        assert abs(err[good][0]) < 0.2, (good, err[good])
        assert err[good][1] < 0.3 * err["truncate"][1], (good, err)
    assert err["book"][1] > 1.5 * err["truncate"][1]  # the book rule's sawtooth of local means: worse banding


def test_local_mean_is_scipys_gaussian_filter_in_both_precisions(dtype):
    img = np.random.default_rng(5).uniform(0, 255, (2, 24, 20, 3))
    got = np.asarray(cr.local_mean(jnp.asarray(img, dtype), 2.0))
    assert got.dtype == np.dtype(dtype)
    want = ndimage.gaussian_filter(img, (0, 2.0, 2.0, 0))
    np.testing.assert_allclose(got, want, atol=1e-3 if dtype == jnp.float32 else 1e-10)
    gray = np.asarray(cr.local_mean(jnp.asarray(img[0, ..., 0], dtype), 2.0, channel_axis=None))
    np.testing.assert_allclose(gray, ndimage.gaussian_filter(img[0, ..., 0], 2.0), atol=1e-3 if dtype == jnp.float32 else 1e-10)


def test_local_mean_gradient(x64):
    from jax.test_util import check_grads

    img = jnp.asarray(np.random.default_rng(6).uniform(0, 1, (10, 9, 1)))
    check_grads(lambda a: cr.local_mean(a, 1.0), (img,), order=1, modes=("rev",))
    # linear with unit DC gain: the gradient of the sum is all ones
    np.testing.assert_allclose(np.asarray(jax.grad(lambda a: cr.local_mean(a, 1.0).sum())(img)), 1.0, atol=1e-12)


# --------------------------------------------------------------------------------------------
# bad inputs


def test_bad_inputs_raise_clear_errors():
    img = _test_image(8, 8)
    with pytest.raises(ValueError, match="uint8"):
        cr.rgbvary(img.astype(np.int32), 2, TABLES)
    with pytest.raises(ValueError, match="uint8"):
        cr.rgbvary(img.astype(np.float32), 2, TABLES)
    with pytest.raises(ValueError, match=r"\(\.\.\., H, W, 3\)"):
        cr.rgbvary(img[..., :2], 2, TABLES)
    for bad in (9, -1, 2.0, True, "2"):
        with pytest.raises(ValueError, match="noise_level"):
            cr.rgbvary(img, bad, TABLES)
    with pytest.raises(ValueError, match="rule"):
        cr.rgbvary(img, 2, TABLES, rule="fixed")
    with pytest.raises(ValueError, match="power of two"):
        cr.jitter_tables(KEY, size=1000)
    with pytest.raises(ValueError, match="0..1023"):
        cr.rgbvary(img, 2, cr.JitterTables(TABLES.irand, TABLES.uranx + 1, TABLES.urany))
    with pytest.raises(ValueError, match="one length"):
        cr.rgbvary(img, 2, cr.JitterTables(TABLES.irand[:512], TABLES.uranx, TABLES.urany))
    with pytest.raises(ValueError, match="JitterTables"):
        cr.rgbvary(img, 2, TABLES.irand)
    with pytest.raises(ValueError, match="uint8"):
        cr.truncate15(img.astype(np.int16))
    with pytest.raises(ValueError, match="uint8"):
        cr.floyd_steinberg(img.astype(np.float64))
    with pytest.raises(ValueError, match="uint8"):
        cr.bayer_dither([[[1, 2, 3]]])
    for bad_v in (-1, 256, 3.5, True):
        with pytest.raises(ValueError, match="v must"):
            cr.expected_output(bad_v, 2)
    with pytest.raises(ValueError, match="sigma"):
        cr.local_mean(img, 0.0)
    with pytest.raises(ValueError, match="sigma"):
        cr.local_mean(img, float("nan"))
    with pytest.raises(ValueError, match="more than"):
        cr.local_mean(np.zeros((4, 4, 3)), 2.0)
    with pytest.raises(ValueError, match="channel_axis"):
        cr.local_mean(np.zeros((16, 16, 3)), 1.0, channel_axis=0)
    with pytest.raises(ValueError, match="sigma"):
        cr.local_mean(img, True)
    for bad in (5, (1, 2, 3), (1.7, 2), (2**40, 0), (float("nan"), 0), (True, 0)):
        with pytest.raises(ValueError, match="origin"):
            cr.rgbvary(img, 2, TABLES, origin=bad)
        with pytest.raises(ValueError, match="origin"):
            cr.bayer_dither(img, origin=bad)
    with pytest.raises(ValueError, match="origin"):
        jax.jit(lambda o: cr.rgbvary(img, 2, TABLES, origin=(o, 0)))(1.5)  # a traced origin must be an integer
