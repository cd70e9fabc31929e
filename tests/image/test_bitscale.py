"""Table-driven reduction of packed 1-bit images (GG III, I.3; gems.image.bitscale)."""

import hashlib
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gems.image import bitpack as bp
from gems.image import bitscale as bs

RNG = np.random.default_rng(3)


def P(img):
    """Pack with numpy (an independent reference for the layout)."""
    return np.packbits(np.asarray(img, bool), axis=-1)


def U(words, width=None):
    """Unpack uint8, uint16 or uint32 words with numpy."""
    w = np.asarray(words)
    if w.dtype != np.uint8:  # uint16 / uint32 words: their bytes, most significant first
        w = w.astype(">u%d" % w.dtype.itemsize).view(np.uint8).reshape(w.shape[:-1] + (-1,))
    return np.unpackbits(w, axis=-1, count=width).astype(bool)

# SHA-256 of the tables of bitmap.c as distributed with the book's code (erich666/GraphicsGems on GitHub,
# gemsiii/bitmap.c, commit 3f85c80). How to reproduce: for redux_6_of_8, redux_3_of_8 and bit_reverse_byte, parse
# the 256 hex values of the C initialiser in index order and hash them as 256 raw bytes; for redux_7_of_16, run the
# C's BIT() loop (transcribed in test_gem_tables_follow_their_rules_in_the_c_bit_numbering) and hash the 65 536
# entries as little-endian uint16. A digest checks every entry at once but cannot say which one differs, so a few
# literal entries (C_ENTRIES) and the rule-by-rule test below back it up.
C_SHA256 = {
    "6/8": "2e7a31168c351b357afcf1c8411bc1b0e10f9042161969537ba41501cb995e24",
    "3/8": "8af6fa61ea9f41a5771334342d498f487773b4d3354d97a51055b671641f9e19",
    "7/16": "28323476aaf12857743a602f5a1ecbbcc3dc82c60e11a8427c3d5cd20613dc79",
}
C_BIT_REVERSE_SHA256 = "459cb7f92764cf14cedc73ac8441f9632c2f3c921d6548a7f0672d182b2f13f6"
# a few entries read off the C initialisers (row 1 of redux_3_of_8 is 0x00,0x00,0x00,0x01,0x00,0x01,0x01,0x01,...)
C_ENTRIES = {"3/8": {0x03: 1, 0x0C: 2, 0x14: 2, 0x50: 4, 0x55: 7, 0xFF: 7}, "6/8": {0x04: 0, 0x24: 0x10, 0xFF: 63}}


def _sha(a):
    a = np.asarray(a)
    return hashlib.sha256(a.astype("<u2").tobytes() if a.size == 65536 else a.tobytes()).hexdigest()


def test_gem_tables_are_bit_exact_with_bitmap_c():
    for name, digest in C_SHA256.items():
        assert _sha(bs.gem_lut(name)) == digest, name
    for name, entries in C_ENTRIES.items():
        lut = np.asarray(bs.gem_lut(name))
        assert {i: int(lut[i]) for i in entries} == entries
    assert _sha(bp.reverse_bits(np.arange(256, dtype=np.uint8))) == C_BIT_REVERSE_SHA256


def test_gem_tables_follow_their_rules_in_the_c_bit_numbering():
    # independent formulas, bit b_0 = LSB = rightmost pixel, output bit o_0 = LSB
    i = np.arange(256)
    b = [(i >> s) & 1 for s in range(8)]
    r68 = b[0] | b[1] << 1 | b[3] << 2 | b[4] << 3 | b[5] << 4 | b[7] << 5
    o0 = 3 * b[0] + 2 * b[1] + 2 * b[2] + b[3] >= 4
    o1 = b[2] + 2 * b[3] + 2 * b[4] + b[5] >= 3
    o2 = b[4] + 2 * b[5] + 3 * b[6] + 2 * b[7] >= 4
    np.testing.assert_array_equal(np.asarray(bs.gem_lut("6/8")), r68)
    np.testing.assert_array_equal(np.asarray(bs.gem_lut("3/8")), o0 | o1 << 1 | o2 << 2)
    j = np.arange(65536)
    B = [(j >> s) & 1 for s in range(16)]
    r716 = B[14] << 6 | B[12] << 5 | B[10] << 4 | (B[8] | B[7]) << 3 | B[5] << 2 | B[3] << 1 | (B[1] | B[0])
    np.testing.assert_array_equal(np.asarray(bs.gem_lut("7/16")), r716)


def test_make_lut_against_a_brute_force_rational_reference():
    w = RNG.random((5, 8)) * (RNG.random((5, 8)) < 0.6) + np.eye(5, 8) * 0.1
    t = 0.37
    lut = np.asarray(bs.make_lut(w, t))
    for i in range(256):
        px = [(i >> (7 - p)) & 1 for p in range(8)]
        ref = 0
        for j in range(5):
            s = sum(Fraction(float(w[j, p])) * px[p] for p in range(8))
            ref = ref << 1 | int(s >= Fraction(t) * sum(Fraction(float(x)) for x in w[j]))
        assert lut[i] == ref, i


def test_inversion_is_free_and_commutes_with_scaling():
    # the gem's example: with the inverted 5/8 table, 00000000b maps to 11111b (the text prints 7 zeros)
    assert int(bs.make_lut(bs.subsample_weights(5), invert=True)[0]) == 0b11111
    img = RNG.random((24, 101)) < 0.3
    p = P(img)
    for name in ("3/8", "6/8", "7/16"):
        k, n = bs._K_N[name]
        wo = -(-101 * k // n)
        plain = U(bs.scale_bitmap(p, 101, bs.gem_lut(name), k), wo)
        inv = U(bs.scale_bitmap(p, 101, bs.gem_lut(name, invert=True), k), wo)
        np.testing.assert_array_equal(inv, ~plain)


@pytest.mark.parametrize("dtype", [jnp.uint8, jnp.uint32])
def test_reversed_table_read_right_to_left_mirrors_the_reduction(dtype):
    img = RNG.random((8, 128)) < 0.5
    for name in ("3/8", "6/8"):
        k = bs._K_N[name][0]
        out = bs.scale_bitmap(bp.pack_bits(img, dtype), 128, bs.gem_lut(name), k)
        # the gem's trick: bytes right to left (a different storage order) through the bit-reversed table
        rtl = (P(img))[:, ::-1]
        mir = bs.scale_bitmap(rtl, 128, bs.gem_lut(name, reverse=True), k)
        np.testing.assert_array_equal(U(mir, 16 * k), U(out, 16 * k)[:, ::-1])


@pytest.mark.parametrize("k", range(1, 9))
def test_scan_accumulator_equals_the_vectorised_path_with_the_flush(k):
    w = 101  # a 5-pixel partial byte, and k * 13 bits: a tail left in the accumulator unless 8 | k
    img = RNG.random((6, w)) < 0.5
    p = P(img)
    for lut in (bs.make_lut(bs.subsample_weights(k)), bs.make_lut(RNG.integers(0, 3, (k, 8)) + 1, 0.5)):
        vec = U(bs.scale_bitmap(p, w, lut, k, out_width=13 * k))
        scan = U(bs.scale_rows_scan(p, lut, k))
        np.testing.assert_array_equal(scan[:, : 13 * k], vec[:, : 13 * k])
        assert not scan[:, 13 * k :].any()


def test_scan_accumulator_for_the_16_bit_table():
    img = RNG.random((4, 160)) < 0.5
    u = bp.pack_bits(img, jnp.uint16)
    out = bs.scale_bitmap(P(img), 160, bs.gem_lut("7/16"), 7)  # 70 pixels
    scan = bs.scale_rows_scan(u, bs.gem_lut("7/16"), 7)  # 5 words: 4 emitted, the 5th is the flush of 6 bits
    assert scan.shape == (4, 5)
    np.testing.assert_array_equal(U(scan, 70), U(out, 70))


def test_uint32_words_give_the_same_reduction():
    img = RNG.random((16, 77)) < 0.5
    for name in ("3/8", "7/16"):
        k, n = bs._K_N[name]
        a = bs.scale_bitmap(P(img), 77, bs.gem_lut(name), k, bs.GEM_ROWS[name])
        b = bs.scale_bitmap(bp.pack_bits(img, jnp.uint32), 77, bs.gem_lut(name), k, bs.GEM_ROWS[name])
        assert b.dtype == jnp.uint32
        wo = -(-77 * k // n)
        np.testing.assert_array_equal(U(a, wo), U(b, wo))


def test_subsampling_equals_numpy_indexing_and_rows_are_the_gems():
    img = RNG.random((32, 96)) < 0.5
    assert list(bs.kept_rows(16, bs.GEM_ROWS["6/8"])) == [0, 1, 3, 4, 5, 7, 8, 9, 11, 12, 13, 15]
    assert list(bs.kept_rows(8, bs.GEM_ROWS["3/8"])) == [1, 4, 7]
    assert list(bs.kept_rows(16, bs.GEM_ROWS["7/16"])) == [1, 3, 5, 8, 10, 12, 14]
    for name in ("6/8", "3/8"):
        k = bs._K_N[name][0]
        keep = np.nonzero(bs.gem_weights(name).any(axis=0))[0]
        cols = (np.arange(96) // 8 * 8)[:, None] + keep[None, :]
        ref = img[bs.kept_rows(32, bs.GEM_ROWS[name])][:, np.unique(cols)]
        out = bs.scale_bitmap(P(img), 96, bs.gem_lut(name), k, bs.GEM_ROWS[name])
        if name == "6/8":  # pure subsampling: the same as fancy indexing with numpy
            np.testing.assert_array_equal(U(out, 72), ref)
        assert out.shape == (len(bs.kept_rows(32, bs.GEM_ROWS[name])), -(-96 * k // 64))


def test_c_model_agrees_where_the_c_code_is_right_and_loses_the_tails():
    img = RNG.random((16, 256)) < 0.5
    src = (P(img))
    for name in ("6/8", "3/8", "7/16"):
        k = bs._K_N[name][0]
        ours = np.asarray(bs.scale_bitmap(src, 256, bs.gem_lut(name), k, bs.GEM_ROWS[name]))
        np.testing.assert_array_equal(bs.c_model_scale(src, 256, name), ours)
        # the errata's uninitialised bitbuf: whatever it held never reaches the output
        np.testing.assert_array_equal(bs.c_model_scale(src, 256, name, bitbuf0=0x5A5A_F00D_1234_FFFF), ours)
    # 200 pixels = 25 bytes: 6/8 gives 150 bits, the C writes 18 bytes and drops 6 bits; 3/8 gives 75 bits,
    # the C writes 9 bytes and drops 3; and 101 pixels: the C reads 12 bytes and ignores the 5 tail pixels
    for width, name, lost_bits in ((200, "6/8", 6), (200, "3/8", 3)):
        k = bs._K_N[name][0]
        black = np.ones((8, width), bool)
        ours = U(bs.scale_bitmap(P(black), width, bs.gem_lut(name), k, bs.GEM_ROWS[name]))
        c = U(bs.c_model_scale((P(black)), width, name))
        wo = width * k // 8
        assert ours[:, :wo].all() and not ours[:, wo:].any()
        assert c[:, : wo - lost_bits].all() and not c[:, wo - lost_bits :].any()
    black = np.ones((8, 101), bool)
    c = U(bs.c_model_scale((P(black)), 101, "6/8"))
    ours = U(bs.scale_bitmap(P(black), 101, bs.gem_lut("6/8"), 6, bs.GEM_ROWS["6/8"]))
    assert c.sum(axis=1).max() == 72 and ours.sum(axis=1).min() == 76  # 12 bytes x 6, against ceil(101 * 6 / 8)


def test_c_model_7_of_16_cast_precedence_and_byte_order():
    black = np.ones((16, 256), bool)
    src = (P(black))
    right = bs.c_model_scale(src, 256, "7/16")
    assert right.shape == (7, 14) and (right == 0xFF).all()
    bug = bs.c_model_scale(src, 256, "7/16", cast_bug=True).reshape(7, 7, 2)
    wrong = (bug != 0xFF).any(axis=-1)
    assert (wrong.sum(axis=1) == 6).all()  # 6 of the 7 output words of every row are wrong
    assert not wrong[:, 6].any()  # only the word written with bits == 16 (no shift) survives
    img = RNG.random((16, 256)) < 0.5
    src = (P(img))
    ours = np.asarray(bs.scale_bitmap(src, 256, bs.gem_lut("7/16"), 7, bs.GEM_ROWS["7/16"]))
    assert not np.array_equal(bs.c_model_scale(src, 256, "7/16", little_endian=True), ours)
    # on a little-endian machine the C is right only for input and output swapped byte by byte
    sw = src.reshape(16, -1, 2)[..., ::-1].reshape(16, -1)
    le = bs.c_model_scale(sw, 256, "7/16", little_endian=True)
    np.testing.assert_array_equal(le.reshape(7, -1, 2)[..., ::-1].reshape(7, -1), ours)


@pytest.mark.parametrize("dtype", [jnp.uint8, jnp.uint32])
@pytest.mark.parametrize("width", [64, 77])
def test_rotate180_is_numpy_rot90_twice_and_the_c_loses_the_tail(dtype, width):
    img = RNG.random((9, width)) < 0.5
    r = bs.rotate180(bp.pack_bits(img, dtype), width)
    np.testing.assert_array_equal(U(r, width), np.rot90(img, 2))
    c = U(bs.c_model_rotate180((P(img)), width), width)
    if width % 8 == 0:
        np.testing.assert_array_equal(c, np.rot90(img, 2))
    else:  # only whole bytes are moved, and they land misaligned by the tail
        assert not np.array_equal(c, np.rot90(img, 2))
        assert not c[:, width // 8 * 8 :].any()


def test_table_sizes_of_the_text():
    # the C stores the 16-bit table as unsigned shorts: 65 536 x 2 bytes = 128 KiB, against 256 bytes; seven
    # output bits fit a byte, so ours takes half of that
    assert 65536 * np.dtype(np.uint16).itemsize == 128 * 1024 and bs.gem_lut("3/8").nbytes == 256
    assert bs.gem_lut("7/16").nbytes == 64 * 1024
    assert [float(Fraction(k, 8)) for k in range(7, 1, -1)] == [0.875, 0.75, 0.625, 0.5, 0.375, 0.25]


def _page():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(2.56, 0.8), dpi=200)
    fig.text(0.02, 0.95, "Facsimile at 200 dpi: the\nquick brown fox jumps over\nthe lazy dog. 0123456789\nThin lines: |||| //// ---",
             fontsize=9, va="top", family="DejaVu Sans")
    fig.canvas.draw()
    a = np.asarray(fig.canvas.buffer_rgba())[..., 0]
    plt.close(fig)
    return a < 128


def test_filtered_table_breaks_fewer_strokes_but_darkens_and_erases_1px_lines():
    from skimage import measure

    img = _page()
    h, w = img.shape
    p = P(img)
    sub = U(bs.scale_bitmap(p, w, bs.make_lut(bs.subsample_weights(3)), 3, bs.GEM_ROWS["3/8"]), w * 3 // 8)
    fil = U(bs.scale_bitmap(p, w, bs.gem_lut("3/8"), 3, bs.GEM_ROWS["3/8"]), w * 3 // 8)
    comps = lambda x: measure.label(x, connectivity=2).max()
    assert comps(fil) < comps(sub)  # fewer glyphs broken into pieces
    assert fil.mean() > sub.mean() > 0  # ties go to black: the filtered page is darker
    # every 1-pixel vertical line vanishes through the 3/8 table (no pixel carries half the weight)
    lines = np.zeros((8, 64), bool)
    lines[:, 8:16] = np.eye(8, dtype=bool)  # one line per offset within a byte, one per row
    out = U(bs.scale_bitmap(P(lines), 64, bs.gem_lut("3/8"), 3))
    assert not out.any()
    out = U(bs.scale_bitmap(P(lines), 64, bs.make_lut(bs.subsample_weights(3)), 3))
    assert out.any(axis=1).sum() == 3


def test_jit_and_vmap():
    img = jnp.asarray(RNG.random((3, 16, 64)) < 0.5)
    f = jax.jit(lambda x: bs.scale_bitmap(bp.pack_bits(x), 64, bs.gem_lut("3/8"), 3, bs.GEM_ROWS["3/8"]))
    batched = np.asarray(jax.vmap(f)(img))
    for i in range(3):
        np.testing.assert_array_equal(batched[i], np.asarray(f(img[i])))
    assert batched.shape == (3, 6, 3)


def test_bad_input():
    p = bp.pack_bits(np.zeros((4, 16), bool))
    lut = bs.gem_lut("3/8")
    with pytest.raises(ValueError, match="k must be"):
        bs.scale_bitmap(p, 16, lut, 9)
    with pytest.raises(ValueError, match="k must be"):
        bs.subsample_weights(0)
    with pytest.raises(ValueError, match="lut must have shape"):
        bs.scale_bitmap(p, 16, lut[:100], 3)
    with pytest.raises(ValueError, match="width"):
        bs.scale_bitmap(p, 17, lut, 3)
    with pytest.raises(ValueError, match="uint8 or uint32"):
        bs.scale_bitmap(p.astype(jnp.uint16), 16, lut, 3)
    with pytest.raises(ValueError, match="uint8, uint16 or uint32"):
        bs.scale_bitmap(p.astype(jnp.int32), 16, lut, 3)
    with pytest.raises(ValueError, match="non-negative"):
        bs.make_lut(-np.ones((3, 8)))
    with pytest.raises(ValueError, match="n = 8 or 16"):
        bs.make_lut(np.ones((3, 9)))
    with pytest.raises(ValueError, match="shape"):
        bs.make_lut(np.ones(8))
    with pytest.raises(ValueError, match="threshold"):
        bs.make_lut(np.ones((3, 8)), threshold=0.0)
    with pytest.raises(ValueError, match="rows"):
        bs.scale_bitmap(p, 16, lut, 3, rows=(4, (5,)))
    with pytest.raises(ValueError, match="name"):
        bs.gem_weights("5/8")
    with pytest.raises(ValueError, match="units"):
        bs.scale_rows_scan(p.astype(jnp.uint16), lut, 3)
    # a table whose entries are wider than k bits: silent garbage before, a clear error now (both paths)
    with pytest.raises(ValueError, match="k-bit"):
        bs.scale_bitmap(p, 16, lut, 2)
    with pytest.raises(ValueError, match="k-bit"):
        bs.scale_rows_scan(p, lut, 2)
    with pytest.raises(ValueError, match="integers"):
        bs.scale_bitmap(p, 16, lut.astype(jnp.float32), 3)


def test_empty_images_give_empty_results():
    p = bp.pack_bits(np.ones((0, 16), bool))
    out = bs.scale_bitmap(p, 16, bs.gem_lut("3/8"), 3, bs.GEM_ROWS["3/8"])
    assert out.shape == (0, 1) and out.dtype == jnp.uint8
    assert bs.scale_bitmap(p, 16, bs.gem_lut("6/8"), 6).shape == (0, 2)
    assert bs.rotate180(p, 16).shape == (0, 2)
