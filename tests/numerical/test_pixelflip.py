"""Tests for gems.numerical.pixelflip (Paeth, GG III II.6): exhaustive over every value of each pixel depth."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from skimage import color

from gems.numerical import pixelflip as pf

ALL16 = np.arange(2**16, dtype=np.uint32)


def exhaustive_displacement(const, depths):
    """Min |(p ^ C) - p| / (2^d - 1) over every d-bit p, for each depth, by brute force in NumPy (one array)."""
    out = []
    for d in depths:
        p = ALL16[: 2**d].astype(np.int64)
        q = (p ^ const) & (2**d - 1)
        out.append(np.abs(q - p).min() / (2**d - 1))
    return np.array(out)


def test_printed_decimal_and_hex_constants_agree():
    assert (133, 8750469, 34181) == (0x85, 0x858585, 0x8585) == (pf.BWPIXFLIP, pf.PIXELFLIP, pf.PIXELFLIP2)


@pytest.mark.parametrize("const", [pf.BWPIXFLIP, pf.PIXELFLIP, pf.PIXELFLIP2, pf.CORRECTED_RGB, 1, 0xFFFFFFFF])
def test_involution_and_no_fixed_point_for_every_uint8_and_uint16_value(const):
    for dt in (np.uint8, np.uint16):
        x = ALL16[: 2 ** (8 * np.dtype(dt).itemsize)].astype(dt)
        y = np.asarray(pf.pixelflip(x, const))
        assert y.dtype == dt
        np.testing.assert_array_equal(np.asarray(pf.pixelflip(y, const)), x)
        assert (y != x).all()  # every one of these constants has a bit inside 8 bits
        assert len(np.unique(y)) == len(x)  # a permutation


def test_uint32_random_and_packed_rgb_roundtrip():
    rng = np.random.default_rng(1)
    x = rng.integers(0, 2**32, size=10_000, dtype=np.uint64).astype(np.uint32)
    y = np.asarray(pf.pixelflip(x))
    np.testing.assert_array_equal(y, x ^ np.uint32(0x858585))
    np.testing.assert_array_equal(np.asarray(pf.pixelflip(y)), x)
    img = rng.integers(0, 256, size=(4, 5, 3), dtype=np.uint8)
    packed = np.asarray(pf.pack_rgb(img))
    np.testing.assert_array_equal(packed, img[..., 0] | img[..., 1].astype(np.uint32) << 8 | img[..., 2].astype(np.uint32) << 16)
    np.testing.assert_array_equal(np.asarray(pf.unpack_rgb(packed)), img)
    # on packed RGB, 0x858585 is 0x85 on each channel and 0x8585 leaves blue alone
    np.testing.assert_array_equal(np.asarray(pf.unpack_rgb(pf.pixelflip(packed))), img ^ np.uint8(0x85))
    flipped2 = np.asarray(pf.unpack_rgb(pf.pixelflip2(packed)))
    np.testing.assert_array_equal(flipped2[..., :2], img[..., :2] ^ np.uint8(0x85))
    np.testing.assert_array_equal(flipped2[..., 2], img[..., 2])


def test_top_bits_covered_printed_vs_corrected():
    assert pf.top_bits_covered(0x85) == (1, 3, 8)  # not 1, 4, 8 as the text says
    assert pf.top_bits_covered(0x89) == (1, 4, 8)
    assert pf.top_bits_covered(0x858585) == (1, 3, 8, 9, 11, 16, 17, 19, 24)  # no 12
    assert 12 in pf.top_bits_covered(0x898989)
    assert pf.top_bits_covered(0x898989) == (1, 4, 8, 9, 12, 16, 17, 20, 24)
    assert pf.top_bits_covered(0x8585) == (1, 3, 8, 9, 11, 16)


def test_min_displacement_closed_form_is_exhaustive_for_depths_1_to_16():
    depths = np.arange(1, 17)
    for const in (0x85, 0x89, 0x8585, 0x858585, 0x898989, 0x8410, 0xFFFF, 1):
        np.testing.assert_allclose(pf.min_displacement(const, depths), exhaustive_displacement(const, depths), rtol=1e-12)


def test_the_four_bit_failure_of_0x85_and_its_correction():
    d85 = pf.min_displacement(0x85, [1, 3, 4, 8])
    d89 = pf.min_displacement(0x89, [1, 4, 8])
    np.testing.assert_allclose(d85, [1.0, 3 / 7, 3 / 15, 123 / 255])
    assert d85[2] < 0.25  # a 4-bit pixel moves by as little as 3 levels of 15
    assert (d89 > 0.45).all()
    # 0x89 is not just a fix that fits the text: of all 255 byte constants it alone has the largest worst move
    worst = {c: pf.min_displacement(c, [1, 4, 8]).min() for c in range(1, 256)}
    assert [c for c, v in worst.items() if v == max(worst.values())] == [0x89] and worst[0x89] == 7 / 15
    # the 'bit 12' consequence: on a 12-bit pixel the printed triple moves some pixels by 635 of 4095 levels
    assert round(pf.min_displacement(pf.PIXELFLIP, 12) * 4095) == 635
    assert round(pf.min_displacement(pf.CORRECTED_RGB, 12) * 4095) == 1655
    # the top bit is necessary for a displacement of half the range, and alone it is exactly half
    for d in range(1, 17):
        for const in range(1, 2**d, max(1, 2**d // 97)):
            if const < 2 ** (d - 1):
                assert pf.min_displacement(const, d) < 0.5
        assert pf.min_displacement(2 ** (d - 1), d) == 2 ** (d - 1) / (2**d - 1)


def test_pixelflip2_colour_pairs_on_the_cube_corners():
    names = {(1, 0, 0): "red", (0, 1, 0): "green", (0, 0, 1): "blue", (1, 1, 1): "white", (0, 1, 1): "cyan",
             (1, 0, 1): "magenta", (1, 1, 0): "yellow", (0, 0, 0): "black"}
    corners = np.array(list(names), np.uint8) * 255
    sub = lambda img: tuple(map(tuple, (np.asarray(img) >= 128).astype(int)))  # which subcube
    f2 = sub(pf.unpack_rgb(pf.pixelflip2(pf.pack_rgb(corners))))
    pairs = {names[c]: names[f] for c, f in zip(names, f2)}
    assert pairs == {"red": "green", "green": "red", "blue": "white", "white": "blue", "cyan": "magenta",
                     "magenta": "cyan", "yellow": "black", "black": "yellow"}
    f1 = sub(pf.unpack_rgb(pf.pixelflip(pf.pack_rgb(corners))))
    assert all(tuple(1 - np.array(c)) == f for c, f in zip(names, f1))  # the opposite subcube


def test_full_complement_maps_127_to_128_and_frac_fixed_points():
    x = np.arange(256, dtype=np.uint8)
    comp = np.asarray(pf.pixelflip(x, 0xFF))
    assert comp[127] == 128 and np.abs(comp.astype(int) - x).min() == 1
    p = jnp.array([0.15, 0.65, 0.5, 0.0, 0.25], jnp.float32)
    fr = np.asarray(pf.flip_unit(p, "frac", 0.3))
    np.testing.assert_allclose(fr[:2], [0.15, 0.65], atol=1e-6)  # c/2 and (c + 1)/2 are fixed
    np.testing.assert_allclose(np.asarray(pf.flip_unit(p, "complement"))[2], 0.5)
    xt = np.asarray(pf.flip_unit(p, "xor_top"))
    np.testing.assert_allclose(xt, [0.65, 0.15, 0.0, 0.5, 0.75], atol=1e-6)
    # xor_top on a k-bit grid is exactly p ^ 2^(k-1)
    q = np.arange(256)
    np.testing.assert_array_equal(np.asarray(pf.flip_unit(q / 256.0, "xor_top")) * 256, q ^ 128)


@pytest.mark.parametrize("mode", ["xor_top", "complement", "frac"])
def test_flip_unit_dtypes_jit_vmap_and_grads(mode, dtype):
    p = jnp.linspace(0.05, 0.95, 7, dtype=dtype) + 0.01  # away from the jumps at 1/2 and c
    f = jax.jit(jax.vmap(lambda v: pf.flip_unit(v, mode, 0.3)))
    y = f(p)
    assert y.dtype == dtype
    np.testing.assert_allclose(np.asarray(f(y)), np.asarray(p), atol=1e-6)  # an involution
    check_grads(lambda v: pf.flip_unit(v, mode, 0.3), (p[:3],), order=1, modes=["fwd", "rev"])


def test_ciede2000_grey_ramp_xor_top_beats_complement():
    x = np.arange(256, dtype=np.uint8)
    lab = lambda v: color.rgb2lab(np.repeat(v[:, None], 3, axis=1).astype(float)[None] / 255.0)[0]
    de = lambda y: color.deltaE_ciede2000(lab(x), lab(y))
    d_xor = de(np.asarray(pf.bwpixflip(x)))
    d_top = de(x ^ np.uint8(0x80))
    d_comp = de(np.asarray(pf.pixelflip(x, 0xFF)))
    assert d_comp.min() < 1.0  # mid-grey pairs are indistinguishable (a JND is about 1)
    assert d_xor.min() > 30 and d_top.min() > 30  # every xor-top pair is far apart
    # a random palette of colours: the gem's constant never gives a near pair, the complement does
    rng = np.random.default_rng(2)
    pal = rng.integers(0, 256, size=(4000, 3), dtype=np.uint8)
    pal[0] = [128, 128, 128]  # mid-grey: the complement gives 127, a barely visible change
    lab3 = lambda im: color.rgb2lab(im[None].astype(float) / 255.0)[0]
    flip = np.asarray(pf.unpack_rgb(pf.pixelflip(pf.pack_rgb(pal))))
    assert color.deltaE_ciede2000(lab3(pal), lab3(flip)).min() > 10
    assert color.deltaE_ciede2000(lab3(pal), lab3(255 - pal)).min() < 1.0


def test_bad_inputs():
    with pytest.raises(ValueError, match="unsigned integer"):
        pf.pixelflip(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="unsigned integer"):
        pf.pixelflip(np.zeros(3, np.int32))
    with pytest.raises(ValueError, match="const"):
        pf.pixelflip(np.zeros(3, np.uint8), -1)
    with pytest.raises(ValueError, match="const"):
        pf.pixelflip(np.zeros(3, np.uint8), 2**32)
    with pytest.raises(ValueError, match="bits"):
        pf.min_displacement(0x85, 0)
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        pf.pack_rgb(np.zeros((2, 4), np.uint8))
    with pytest.raises(ValueError, match="uint32"):
        pf.unpack_rgb(np.zeros(2, np.uint8))
    with pytest.raises(ValueError, match="mode"):
        pf.flip_unit(0.5, "mirror")


def test_every_24_bit_packed_pixel_for_both_rgb_macros():
    """All 2^24 packed RGB pixels: involution, no fixed pixel, per-channel moves, in one fused jitted call.

    The pixels are generated inside the jit (no 64 MB transfer) and the three constants share one compilation;
    run eagerly, the same checks cost about three times the CPU time.
    """
    consts = (pf.PIXELFLIP, pf.PIXELFLIP2, pf.CORRECTED_RGB)

    @jax.jit
    def check():
        x = jnp.arange(2**24, dtype=jnp.uint32)
        out = []
        for const in consts:
            f = pf.pixelflip(x, const)
            d = jnp.abs(pf.unpack_rgb(f).astype(jnp.int16) - pf.unpack_rgb(x).astype(jnp.int16)).min(axis=0)
            out.append((jnp.all(pf.pixelflip(f, const) == x), jnp.all(f != x), d))
        return out

    for (inv, moved, d), moves in zip(check(), ([123, 123, 123], [123, 123, 0], [119, 119, 119])):
        assert bool(inv) and bool(moved)
        assert np.asarray(d).tolist() == moves


def test_no_constant_serves_depths_1_to_8_with_a_quarter_and_newman_sproull_fixed_levels():
    best = {c: pf.min_displacement(c, np.arange(1, 9)).min() for c in range(1, 256)}
    top = max(best.values())
    assert abs(top - 43 / 255) < 1e-12 and top < 0.25  # 0x55 and 0xd5: 43 of 255 levels at depth 8
    assert sorted(c for c, v in best.items() if v == top) == [0x55, 0xD5]
    # already depths 1 to 4 cannot all get a quarter (the exercise's proof)
    assert max(pf.min_displacement(c, np.arange(1, 5)).min() for c in range(1, 16)) < 0.25
    p = np.arange(256)
    assert np.flatnonzero((76 - p) % 256 == p).tolist() == [38, 166]


def test_bad_values_refused_outside_jit_and_documented_inside():
    # uint64 pixels were silently truncated to uint32 (x64 off): refuse them before any conversion
    with pytest.raises(ValueError, match="unsigned integer"):
        pf.pixelflip(np.array([2**32 + 5], np.uint64))
    with pytest.raises(ValueError, match="static"):  # the constant is a Python int, not a traced value
        jax.jit(lambda x, c: pf.pixelflip(x, c))(jnp.arange(3, dtype=jnp.uint32), 5)
    # intensities outside the unit interval are not an intensity: xor_top(1.7) = 1.2 is not an involution
    for bad in ([0.2, 1.7], [-0.3], [0.0, 1.0]):
        with pytest.raises(ValueError, match=r"\[0, 1\)"):
            pf.flip_unit(jnp.array(bad), "xor_top")
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        pf.flip_unit(np.array([0, 200], np.uint8), "complement")  # 8-bit levels, not intensities
    with pytest.raises(ValueError, match="c must"):
        pf.flip_unit(jnp.array([0.2]), "frac", 1.5)
    with pytest.raises(ValueError, match="max_bits"):
        pf.top_bits_covered(0x85, 0)
    # inside jit values cannot be seen: the documented results, NaN propagating
    y = jax.jit(lambda p: pf.flip_unit(p, "xor_top"))(jnp.array([1.7, jnp.nan]))
    np.testing.assert_allclose(np.asarray(y)[0], 1.2, atol=1e-6)
    assert np.isnan(np.asarray(y)[1])
    assert np.asarray(pf.flip_unit(jnp.array([1.0]), "complement")).tolist() == [0.0]  # complement takes [0, 1]


def test_docstring_theorem_top_bit_is_necessary_not_sufficient():
    """Holding the top bit is necessary for a move near half the range, not sufficient: 0xFF moves 127 by 1."""
    assert 8 in pf.top_bits_covered(0xFF) and pf.min_displacement(0xFF, 8) == 1 / 255
    for d in range(2, 11):
        c = np.arange(1, 2**d)
        best_without = max(pf.min_displacement(int(k), d) for k in c[c < 2 ** (d - 1)])
        assert best_without <= 2 ** (d - 2) / (2**d - 1)  # without the top bit: at most about a quarter
        half = [int(k) for k in c if pf.min_displacement(int(k), d) >= 0.5]
        assert half == [2 ** (d - 1)]  # only the top bit alone reaches half the range
