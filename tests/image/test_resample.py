"""Tests of gems.image.resample (GG III, I.2): the gem's zoom, its C code, and the modern convention.

References used: a pure-Python transcription of ``filter.c``'s ``zoom`` (scalar loops, float64, the C's
arithmetic statement by statement; it also reports the C's out-of-range reads), the fzoom golden row of the
notes, Pillow ``Image.resize`` (mode "F"), ``jax.image.scale_and_translate``, ``skimage.transform.resize``,
``scipy.ndimage.zoom`` and OpenCV (when installed), dense quadrature of the filters, and closed forms.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from PIL import Image

from gems.image import resample as rs

FILTERS = rs.FILTERS


# ------------------------------------------------------------------------------------------------------------
# A reference model of filter.c (zoom, fzoom v0.20) and filter_rcg.c's rounding, in plain Python.
# ------------------------------------------------------------------------------------------------------------


def c_filter(name, t):
    if name == "hermite":
        t = -t if t < 0 else t
        return (2.0 * t - 3.0) * t * t + 1.0 if t < 1.0 else 0.0
    if name == "box":
        return 1.0 if (t > -0.5 and t <= 0.5) else 0.0
    if name == "triangle":
        t = -t if t < 0 else t
        return 1.0 - t if t < 1.0 else 0.0
    if name == "bell":
        t = -t if t < 0 else t
        if t < 0.5:
            return 0.75 - t * t
        if t < 1.5:
            t = t - 1.5
            return 0.5 * (t * t)
        return 0.0
    if name == "bspline":
        t = -t if t < 0 else t
        if t < 1:
            tt = t * t
            return 0.5 * tt * t - tt + 2.0 / 3.0
        if t < 2:
            t = 2 - t
            return (1.0 / 6.0) * (t * t * t)
        return 0.0
    if name == "lanczos3":

        def sinc(x):
            x *= math.pi
            return math.sin(x) / x if x != 0 else 1.0

        t = -t if t < 0 else t
        return sinc(t) * sinc(t / 3.0) if t < 3.0 else 0.0
    if name == "mitchell":
        B = C = 1.0 / 3.0
        tt = t * t
        t = -t if t < 0 else t
        if t < 1.0:
            t = (12.0 - 9.0 * B - 6.0 * C) * (t * tt) + (-18.0 + 12.0 * B + 6.0 * C) * tt + (6.0 - 2 * B)
            return t / 6.0
        if t < 2.0:
            t = (-1.0 * B - 6.0 * C) * (t * tt) + (6.0 * B + 30.0 * C) * tt + (-12.0 * B - 48.0 * C) * t + (8.0 * B + 24 * C)
            return t / 6.0
        return 0.0
    raise ValueError(name)


def c_contrib(n_src, n_dst, name, fwidth):
    """filter.c's contributor lists: [[(raw pixel index n, weight), ...] per output], and the allocation size."""
    scale = n_dst / n_src
    out = []
    if scale < 1.0:
        width, fscale = fwidth / scale, 1.0 / scale
    else:
        width, fscale = fwidth, 1.0
    alloc = int(width * 2 + 1)
    for i in range(n_dst):
        center = i / scale
        lst = []
        for j in range(math.ceil(center - width), math.floor(center + width) + 1):
            weight = center - j
            weight = c_filter(name, weight / fscale) / fscale if scale < 1.0 else c_filter(name, weight)
            n = -j if j < 0 else ((n_src - j) + n_src - 1 if j >= n_src else j)
            lst.append((n, weight))
        out.append(lst)
    return out, alloc


def c_pass(rows, lists, quantize):
    """One pass over rows (lists of floats); ``None`` entries flag reads outside the buffer (UB in the C)."""
    res = []
    for raster in rows:
        line = []
        for lst in lists:
            acc, vals = 0.0, []
            for n, w in lst:
                if not 0 <= n < len(raster):
                    raise IndexError("filter.c reads outside its row buffer")
                acc += raster[n] * w
                vals.append(raster[n])
            if quantize == "truncate":
                acc = float(int(min(max(acc, 0.0), 255.0)))
            elif quantize == "round":
                if all(v == vals[0] for v in vals):
                    acc = vals[0]
                else:
                    k = int(acc)
                    if abs(acc - k) >= 0.5:
                        k += -1 if acc < 0 else 1
                    acc = float(k)
                acc = min(max(acc, 0.0), 255.0)
            line.append(acc)
        res.append(line)
    return res


def c_zoom(src, out_hw, name, quantize=None):
    src = [list(map(float, r)) for r in np.asarray(src)]
    h_src, w_src = len(src), len(src[0])
    h, w = out_hw
    xl, _ = c_contrib(w_src, w, name, rs.SUPPORT[name])
    tmp = c_pass(src, xl, quantize)  # rows first
    yl, _ = c_contrib(h_src, h, name, rs.SUPPORT[name])
    cols = [[tmp[r][k] for r in range(h_src)] for k in range(w)]
    out = c_pass(cols, yl, quantize)
    return np.array(out).T


def images():
    """Three test images: a ramp, integer noise and a checkerboard, all non-square."""
    rng = np.random.default_rng(2)
    ramp = np.tile(np.linspace(0, 255, 12), (9, 1))  # 9 x 12
    noise = np.floor(rng.uniform(0, 256, (11, 10)))  # 11 x 10
    yy, xx = np.mgrid[0:10, 0:13]
    checker = 255.0 * ((yy // 2 + xx // 3) % 2)  # 10 x 13
    return [ramp, noise, checker]


def out_sizes(h, w):
    """Magnification, minification, mixed and a non-square mix, all non-integer factors (support <= image)."""
    return [(2 * h + 1, 3 * w - 2), (round(0.7 * h), round(0.65 * w)), (h + 5, round(0.6 * w)), (round(0.6 * h), 2 * w + 1)]


SIZES = {img.shape: out_sizes(*img.shape) for img in images()}


# ------------------------------------------------------------------------------------------------------------
# The gem's convention against the C.
# ------------------------------------------------------------------------------------------------------------


def test_fzoom_golden_row():
    """`fzoom -x 12 -y 4 -f t` of an 8 x 4 ramp prints 0 21 42 64 85 106 128 149 170 192 213 224 (notes)."""
    with jax.enable_x64(True):
        ramp = np.tile(np.arange(0, 256, 32), (4, 1))
        got = np.asarray(rs.zoom(ramp, (4, 12), "t", quantize="truncate"))
        ref = c_zoom(ramp, (4, 12), "triangle", "truncate")
    golden = [0, 21, 42, 64, 85, 106, 128, 149, 170, 192, 213, 224]
    assert got[0].tolist() == golden and ref[0].tolist() == golden
    assert np.all(got == got[0])


def test_gem_convention_matches_filter_c():
    """3 images x 7 filters x 4 output sizes (magnification, minification, mixed, non-square) to 1e-9."""
    with jax.enable_x64(True):
        worst = 0.0
        for img in images():
            for out_hw in SIZES[img.shape]:
                for name in FILTERS:
                    got = np.asarray(rs.zoom(img, out_hw, name))
                    ref = c_zoom(img, out_hw, name)
                    worst = max(worst, float(np.max(np.abs(got - ref))))
    assert worst < 1e-9, worst


def test_float32_matches_filter_c_to_1e6_on_unit_range_data():
    """The docstring's recipe without x64: float32 data in [0, 1] is within 1e-6 of the C's doubles / 255,
    while 0..255 data in float32 is not (one ulp at 128..256 is 1.5e-5)."""
    img = images()[1]
    worst = worst255 = 0.0
    for out_hw in SIZES[img.shape]:
        for name in FILTERS:
            ref = c_zoom(img, out_hw, name)
            got = np.asarray(rs.zoom((img / 255).astype(np.float32), out_hw, name), np.float64)
            worst = max(worst, float(np.max(np.abs(got - ref / 255))))
            g255 = np.asarray(rs.zoom(img.astype(np.float32), out_hw, name), np.float64)
            worst255 = max(worst255, float(np.max(np.abs(g255 - ref))))
    assert worst < 1e-6, worst
    assert 1e-6 < worst255 < 2e-4, worst255


def test_quantized_passes_match_filter_c_and_filter_rcg():
    """Truncation (filter.c) and rounding with the constant-region rule (filter_rcg.c), pass by pass."""
    with jax.enable_x64(True):
        for k, img in enumerate(images()):
            for out_hw in SIZES[img.shape][k % 2 :: 2][:1]:  # magnification, minification, magnification
                for name in ("lanczos3", "mitchell") if k else FILTERS:
                    for q in ("truncate", "round"):
                        got = np.asarray(rs.zoom(img, out_hw, name, quantize=q))
                        np.testing.assert_array_equal(got, c_zoom(img, out_hw, name, q))


def test_quantization_modes_differ_as_documented():
    """Truncation loses half a level on average per pass; rounding does not; float mode is unclamped."""
    with jax.enable_x64(True):
        img = images()[1]
        f = np.asarray(rs.zoom(img, (16, 9), "lanczos3"))
        t = np.asarray(rs.zoom(img, (16, 9), "lanczos3", quantize="truncate"))
        r = np.asarray(rs.zoom(img, (16, 9), "lanczos3", quantize="round"))
    assert f.min() < 0 or f.max() > 255  # Lanczos rings outside 0..255 and float mode keeps it
    assert t.min() >= 0 and t.max() <= 255 and np.all(t == np.floor(t))
    assert np.mean(f.clip(0, 255) - t) > 0.4 and abs(np.mean(f.clip(0, 255) - r)) < 0.2


def test_contributions_equal_the_c_lists():
    """Each list holds the C's taps ceil(c - width)..floor(c + width) with the C's weights, then zero pads."""
    with jax.enable_x64(True):
        for n_src, n_dst in [(7, 3), (5, 12), (10, 7), (3, 3)]:
            for name in FILTERS:
                idx, w = rs.contributions(n_src, n_dst, name)
                w = np.asarray(w)
                lists, _ = c_contrib(n_src, n_dst, name, rs.SUPPORT[name])
                for i, lst in enumerate(lists):
                    raw = np.array([n for n, _ in lst])
                    inside = (raw >= 0) & (raw < n_src)  # elsewhere the C reads outside (see the mirror test)
                    np.testing.assert_array_equal(idx[i, : len(lst)][inside], raw[inside])
                    np.testing.assert_allclose(w[i, : len(lst)], [v for _, v in lst], rtol=0, atol=1e-13)
                    assert np.all(w[i, len(lst) :] == 0)


def test_c_allocates_too_few_contributors_sometimes():
    """filter.c allocates (int)(2 width + 1) entries; rounding can give one tap more (a heap overflow)."""
    _, alloc = c_contrib(186, 4, "hermite", 1.0)
    lists, _ = c_contrib(186, 4, "hermite", 1.0)
    assert alloc == 93 and max(len(lst) for lst in lists) == 94
    idx, w = rs.contributions(186, 4, "hermite")
    assert idx.shape[1] == 94  # ours sizes the lists from the actual tap count


def test_book_bounds_add_only_zero_weight_taps():
    """The printed floor(c - width)..ceiling(c + width) differs from the C's ceil/floor by zero-weight taps."""
    with jax.enable_x64(True):
        for n_src, n_dst in [(7, 3), (5, 12), (10, 7), (9, 4)]:
            for name in FILTERS:
                lists, _ = c_contrib(n_src, n_dst, name, rs.SUPPORT[name])
                scale = n_dst / n_src
                width = rs.SUPPORT[name] / min(scale, 1.0)
                for i, lst in enumerate(lists):
                    c = i / scale
                    taps = [j for j in range(math.floor(c - width), math.ceil(c + width) + 1)]
                    extra = [j for j in taps if not math.ceil(c - width) <= j <= math.floor(c + width)]
                    for j in extra:
                        assert c_filter(name, (c - j) * min(scale, 1.0)) == 0.0


def test_mirror_fix_for_support_larger_than_the_image():
    """The C's single reflection leaves the image when the support exceeds it; we fold with period 2n - 1."""
    lists, _ = c_contrib(2, 1, "lanczos3", 3.0)  # 2 -> 1: width 6, taps -6..6
    raw = [n for n, _ in lists[0]]
    assert min(raw) < 0 or max(raw) >= 2  # the C indexes outside its 2-pixel buffer (undefined behaviour)
    with pytest.raises(IndexError):
        c_zoom(np.ones((2, 2)), (1, 1), "lanczos3")
    for n in (1, 2, 3, 5):
        j = np.arange(-40, 40)
        ours = rs._fold(j, n, "gem")
        it = j.copy()  # the C's two reflections, applied until inside
        for _ in range(100):
            it = np.where(it < 0, -it, np.where(it >= n, 2 * n - 1 - it, it))
        np.testing.assert_array_equal(ours, it)
        once = np.where(j < 0, -j, np.where(j >= n, 2 * n - 1 - j, j))
        inside = (once >= 0) & (once < n)
        np.testing.assert_array_equal(ours[inside], once[inside])
    with jax.enable_x64(True):  # a constant stays a constant wherever the support reaches (partition-of-unity filter, s = 1/2)
        out = np.asarray(rs.zoom(np.full((2, 3), 7.0), (1, 1), "bspline"))
    assert np.allclose(out, 7.0) and out.shape == (1, 1)


def test_other_boundaries_match_numpy_pad():
    """mirror = numpy 'reflect', reflect = numpy 'symmetric', edge = numpy 'edge', also far outside."""
    j = np.arange(-30, 35)
    for n in (1, 2, 4, 7):
        base = np.arange(n)
        for ours, mode in (("mirror", "reflect"), ("reflect", "symmetric"), ("edge", "edge")):
            if n == 1 and mode == "reflect":
                mode = "edge"
            padded = np.pad(base, 40, mode=mode)
            np.testing.assert_array_equal(rs._fold(j, n, ours), padded[j + 40])


# ------------------------------------------------------------------------------------------------------------
# Properties of the filters and of the gem's claims.
# ------------------------------------------------------------------------------------------------------------


def test_unit_area_partition_of_unity_and_lanczos_exception():
    t = np.linspace(-4, 4, 800001)
    dt = t[1] - t[0]
    u = np.linspace(0, 1, 101)[:, None] + np.arange(-5, 6)[None, :]
    for name in FILTERS:
        f = np.asarray(rs._np_filter(name, t)) if name != "mitchell" else sum(
            p * c for p, c in zip(rs._mitchell_parts(t), (1, 1 / 3, 1 / 3)))
        area = np.sum(f) * dt
        pu = rs._np_filter(name, u).sum(1) if name != "mitchell" else sum(
            p * c for p, c in zip(rs._mitchell_parts(u), (1, 1 / 3, 1 / 3))).sum(1)
        if name == "lanczos3":
            assert abs(area - 0.99706) < 5e-5
            assert 0.9942 < pu.min() < 0.9944 and abs(pu.max() - 1) < 1e-12
        else:
            assert abs(area - 1) < 2e-5, name
            np.testing.assert_allclose(pu, 1, atol=1e-12)


def test_triangle_bell_bspline_are_repeated_box_convolutions():
    h = 1e-3
    t = np.arange(-3, 3 + h / 2, h)
    box = rs._np_filter("box", t)
    conv = box
    for name in ("triangle", "bell", "bspline"):
        conv = np.convolve(conv, box, mode="same") * h
        assert np.max(np.abs(conv - rs._np_filter(name, t))) < 5e-3, name


def test_dc_ripple_of_unnormalised_minification():
    """Constant image, s = 0.7: box 0.7..1.4, triangle ~0.91..1.12, B-spline 0.9960..1.0045 (on the grid); s = 1/2 exact."""
    with jax.enable_x64(True):
        def gain(name, n_src, n_dst):
            _, w = rs.contributions(n_src, n_dst, name)
            return np.asarray(w).sum(1)[3:-3]

        box, tri, bsp = (gain(n, 100, 70) for n in ("box", "triangle", "bspline"))
        assert np.isclose(box.min(), 0.7) and np.isclose(box.max(), 1.4)
        assert 0.90 < tri.min() < 0.92 and 1.11 < tri.max() < 1.13
        assert 0.995 < bsp.min() < 0.996 and 1.004 < bsp.max() < 1.005
        for name in ("box", "triangle", "bell", "bspline", "hermite", "mitchell"):
            np.testing.assert_allclose(gain(name, 100, 50), 1, atol=1e-12)
            _, wn = rs.contributions(100, 70, name, normalize=True)
            np.testing.assert_allclose(np.asarray(wn).sum(1), 1, atol=1e-12)


def test_scale_one_identity_and_bspline_blur():
    with jax.enable_x64(True):
        x = np.random.default_rng(0).uniform(0, 1, (6, 9))
        for name in ("hermite", "triangle", "lanczos3", "box"):
            np.testing.assert_allclose(np.asarray(rs.zoom(x, (6, 9), name)), x, atol=1e-13)
        _, w = rs.contributions(9, 9, "bspline")
        np.testing.assert_allclose(np.sort(np.asarray(w)[4])[-3:], [1 / 6, 1 / 6, 2 / 3], atol=1e-15)


def test_separable_passes_equal_the_matrix_product_and_are_linear():
    with jax.enable_x64(True):
        rng = np.random.default_rng(1)
        a, b = rng.normal(size=(2, 7, 10))
        for conv in ("gem", "centered"):
            wy = np.asarray(rs.weight_matrix(7, 12, "mitchell", convention=conv))
            wx = np.asarray(rs.weight_matrix(10, 4, "mitchell", convention=conv))
            z = np.asarray(rs.zoom(a, (12, 4), "mitchell", convention=conv))
            np.testing.assert_allclose(z, wy @ a @ wx.T, atol=1e-12)
            z2 = np.asarray(rs.zoom(2 * a - 3 * b, (12, 4), "mitchell", convention=conv))
            zb = np.asarray(rs.zoom(b, (12, 4), "mitchell", convention=conv))
            np.testing.assert_allclose(z2, 2 * z - 3 * zb, atol=1e-12)


def test_two_pass_cost_is_sum_not_product():
    """Count multiply-adds: rows then columns cost H W' Kx + H' W' Ky; direct 2-D costs H' W' Kx Ky."""
    H, W, h, w = 256, 300, 180, 410
    for name in FILTERS:
        _, wx = rs.contributions(W, w, name)
        _, wy = rs.contributions(H, h, name)
        kx, ky = wx.shape[1], wy.shape[1]
        sep, direct = H * w * kx + h * w * ky, h * w * kx * ky
        assert sep <= (H / h) * h * w * (kx + ky)  # O(image size x (fw + fh))
        if name == "box":  # 1-2 taps per axis: the product is no larger than the sum, the claim needs fw fh > fw + fh
            assert kx * ky <= kx + ky
        else:
            assert sep < direct, name


def test_sinusoid_attenuation_follows_the_filter_spectrum():
    """Magnifying cos(2 pi nu x) by an integer factor keeps its frequency; the B-spline damps it by
    ~sinc^4 summed over aliases (its samples), measured at the input grid."""
    with jax.enable_x64(True):
        n, nu = 64, 1 / 8
        x = np.cos(2 * np.pi * nu * np.arange(n))[None, :]
        y = np.asarray(rs.resample(x, n, filter="bspline", boundary="reflect", center="half"))[0]
        gain = 2 / 3 + 2 * (1 / 6) * np.cos(2 * np.pi * nu)  # the sampled kernel's DTFT at nu
        np.testing.assert_allclose(y[8:-8], gain * x[0, 8:-8], atol=1e-12)


# ------------------------------------------------------------------------------------------------------------
# The centred, normalised convention against the peers.
# ------------------------------------------------------------------------------------------------------------

PIL_FILTERS = {"box": Image.Resampling.BOX, "triangle": Image.Resampling.BILINEAR, "lanczos3": Image.Resampling.LANCZOS}


def _pil(img, out_hw, filt):
    return np.asarray(Image.fromarray(img.astype(np.float32), mode="F").resize(out_hw[::-1], filt), np.float64)


def test_centered_matches_pillow():
    rng = np.random.default_rng(3)
    img = rng.uniform(0, 1, (40, 52)).astype(np.float32)
    for out_hw in [(57, 73), (23, 31), (40, 26)]:  # up, down (non-integer), mixed
        for name, filt in list(PIL_FILTERS.items()) + [("mitchell", Image.Resampling.BICUBIC)]:
            kw = dict(B=0.0, C=0.5) if name == "mitchell" else {}
            if name == "box" and out_hw != (40, 26):
                continue  # Pillow breaks box ties the other way (x - c in (-1/2, 1/2] vs c - x); see below
            got = np.asarray(rs.zoom(img, out_hw, name, convention="centered", **kw))
            np.testing.assert_allclose(got, _pil(img, out_hw, filt), atol=2e-5, err_msg=f"{name} {out_hw}")


def test_box_tie_rule_differs_from_pillow():
    """At a tie the C's box (1 on (-1/2, 1/2] of c - x) takes the left pixel, Pillow's (of x - c) the right."""
    row = np.array([[0.0, 10.0, 20.0]], np.float32)  # 3 -> 2: c = 1.5 i + 1/4, ties at c - j = +-3/4
    ours = np.asarray(rs.zoom(row, (1, 2), "box", convention="centered"))
    np.testing.assert_allclose(ours, [[0.0, 15.0]], atol=1e-6)
    np.testing.assert_allclose(_pil(row, (1, 2), Image.Resampling.BOX), [[5.0, 20.0]], atol=1e-6)
    up = np.asarray(rs.zoom(row, (1, 9), "box", convention="centered"))  # integer factors have no ties
    np.testing.assert_allclose(up, _pil(row, (1, 9), Image.Resampling.BOX), atol=1e-6)


JAX_METHODS = {"triangle": "triangle", "lanczos3": "lanczos3", "mitchell": "cubic"}


def test_centered_matches_jax_image_scale_and_translate():
    rng = np.random.default_rng(4)
    img = jnp.asarray(rng.uniform(0, 1, (36, 50)), jnp.float32)
    for out_hw in [(50, 71), (20, 29)]:
        for name, method in JAX_METHODS.items():
            kw = dict(B=0.0, C=0.5) if name == "mitchell" else {}
            ref = jax.image.resize(img, out_hw, method, antialias=True)
            got = rs.zoom(img, out_hw, name, convention="centered", **kw)
            np.testing.assert_allclose(np.asarray(got), np.asarray(ref), atol=3e-5, err_msg=f"{name} {out_hw}")


def test_gem_grid_is_jax_translation_half_one_minus_s():
    """The gem's centres i/s are jax's with translation (1 - s)/2; with normalisation the interiors agree,
    while unnormalised minification (the gem) differs from jax by the DC ripple."""
    rng = np.random.default_rng(5)
    img = jnp.asarray(rng.uniform(0, 1, (30, 40)), jnp.float32)
    for out_hw in [(21, 28)]:  # minification, where jax widens the kernel as the gem does
        s = np.array(out_hw) / np.array(img.shape)
        ref = jax.image.scale_and_translate(img, out_hw, (0, 1), jnp.asarray(s, jnp.float32),
                                            jnp.asarray(0.5 * (1 - s), jnp.float32), "triangle", antialias=True)
        got = rs.zoom(img, out_hw, "triangle", normalize=True, boundary="zero")
        m = 5
        np.testing.assert_allclose(np.asarray(got)[m:-m, m:-m], np.asarray(ref)[m:-m, m:-m], atol=3e-5)
    raw = np.asarray(rs.zoom(jnp.ones((30, 40)), (21, 28), "triangle"))[5:-5, 5:-5]
    assert raw.max() - raw.min() > 0.1  # the gem's unnormalised minification: not what jax computes


def test_skimage_resize_linear_is_triangle_with_edge_boundary():
    from skimage.transform import resize

    rng = np.random.default_rng(6)
    img = rng.uniform(0, 1, (20, 27))
    out = (47, 61)
    ref = resize(img, out, order=1, mode="edge", anti_aliasing=False)
    got = np.asarray(rs.zoom(img.astype(np.float32), out, "triangle", center="half", boundary="edge", normalize=True))
    np.testing.assert_allclose(got, ref, atol=2e-6)
    # skimage's minification is a Gaussian prefilter then interpolation: a different filter altogether
    down = resize(img, (9, 13), order=1, mode="edge", anti_aliasing=True)
    ours = np.asarray(rs.zoom(img.astype(np.float32), (9, 13), "triangle", convention="centered"))
    assert np.max(np.abs(down - ours)) > 1e-2


def test_scipy_zoom_without_prefilter_is_the_bspline_filter():
    from scipy import ndimage

    rng = np.random.default_rng(7)
    img = rng.uniform(0, 1, (16, 21))
    ref = ndimage.zoom(img, (40 / 16, 50 / 21), order=3, prefilter=False, grid_mode=True, mode="mirror")
    got = np.asarray(rs.zoom(img.astype(np.float32), ref.shape, "bspline", center="half", boundary="mirror"))
    np.testing.assert_allclose(got, ref, atol=2e-6)


def test_opencv_linear_and_cubic_magnification():
    """Enlarging, cv2's INTER_LINEAR / INTER_CUBIC are our centred triangle / Mitchell (0, 3/4) with a clamped
    border on every pixel; INTER_AREA is the centred box at a factor 1/2 and not at 0.6 (pixel-overlap weights)."""
    cv2 = pytest.importorskip("cv2")
    rng = np.random.default_rng(8)
    img = rng.uniform(0, 1, (20, 26)).astype(np.float32)
    for flag, name, kw in ((cv2.INTER_LINEAR, "triangle", {}), (cv2.INTER_CUBIC, "mitchell", dict(B=0.0, C=0.75))):
        ref = cv2.resize(img, (61, 43), interpolation=flag)
        got = np.asarray(rs.zoom(img, (43, 61), name, center="half", boundary="edge", normalize=True, **kw))
        np.testing.assert_allclose(got, ref, atol=2e-6)
    np.testing.assert_allclose(np.asarray(rs.zoom(img, (10, 13), "box", convention="centered")),
                               cv2.resize(img, (13, 10), interpolation=cv2.INTER_AREA), atol=1e-6)
    odd = cv2.resize(img, (16, 12), interpolation=cv2.INTER_AREA)
    assert np.max(np.abs(np.asarray(rs.zoom(img, (12, 16), "box", convention="centered")) - odd)) > 1e-2


# ------------------------------------------------------------------------------------------------------------
# JAX: jit, vmap, dtypes, gradients, bad inputs.
# ------------------------------------------------------------------------------------------------------------


def test_jit_vmap_and_float32():
    rng = np.random.default_rng(9)
    batch = jnp.asarray(rng.uniform(0, 1, (3, 12, 10)), jnp.float32)
    f = jax.jit(lambda x, b, c: rs.zoom(x, (7, 15), "mitchell", B=b, C=c))
    one = jax.vmap(lambda x: rs.zoom(x, (7, 15), "mitchell"))(batch)
    many = f(batch, 1 / 3, 1 / 3)
    assert many.dtype == jnp.float32 and many.shape == (3, 7, 15)
    np.testing.assert_allclose(np.asarray(one), np.asarray(many), atol=1e-6)
    np.testing.assert_allclose(np.asarray(rs.zoom(batch[1], (7, 15), "m")), np.asarray(many[1]), atol=1e-6)


def test_gradients_in_image_and_mitchell_parameters():
    with jax.enable_x64(True):
        rng = np.random.default_rng(10)
        img = jnp.asarray(rng.uniform(0, 1, (6, 7)))
        f = jax.jit(lambda x, b, c: rs.zoom(x, (4, 10), "mitchell", B=b, C=c))
        check_grads(f, (img, 1 / 3, 1 / 3), order=1, modes=("rev",))
        g = jax.jit(lambda b, c: rs.zoom(img, (4, 10), "mitchell", convention="centered", B=b, C=c))
        check_grads(g, (0.0, 0.5), order=2, modes=("rev",))  # Catmull-Rom, a structured point
        # the weights are linear in (B, C) in the gem's convention, so two passes give a quadratic
        g2 = jax.jit(jax.grad(jax.grad(lambda b: jnp.sum(rs.zoom(img, (4, 10), "mitchell", B=b, C=0.2)))))
        assert abs(float(g2(0.1)) - float(g2(0.9))) < 1e-10 and abs(float(g2(0.5))) > 1e-6


def test_bad_inputs_raise():
    img = np.zeros((4, 5))
    for bad in [dict(shape=(0, 3)), dict(shape=(3, -1)), dict(shape=(2.5, 3)), dict(shape=(3,))]:
        with pytest.raises(ValueError):
            rs.zoom(img, **bad)
    with pytest.raises(ValueError):
        rs.zoom(img, (3, 3), "gaussian")
    with pytest.raises(ValueError):
        rs.zoom(img, (3, 3), "box", B=0.5)
    with pytest.raises(ValueError):
        rs.zoom(img, (3, 3), convention="pillow")
    with pytest.raises(ValueError):
        rs.zoom(img, (3, 3), quantize="floor")
    with pytest.raises(ValueError):
        rs.zoom(img, (3, 3), boundary="wrap")
    with pytest.raises(ValueError):
        rs.zoom(np.zeros(5), (3, 3))
    with pytest.raises(ValueError):
        rs.zoom(np.full((4, 5), np.nan), (3, 3))
    with pytest.raises(ValueError):
        rs.contributions(0, 3)


def test_filter_names_words_and_letters():
    for letter, word in rs.FZOOM_LETTERS.items():
        assert rs.filter_name(letter) == word and rs.filter_name(word) == word
    assert rs.filter_name("B") == "bspline" and rs.filter_name("b") == "box"
    t = jnp.linspace(-3.5, 3.5, 141)
    for name in FILTERS:
        ref = rs._np_filter(name, np.asarray(t, np.float64)) if name != "mitchell" else sum(
            p * c for p, c in zip(rs._mitchell_parts(np.asarray(t, np.float64)), (1, 1 / 3, 1 / 3)))
        np.testing.assert_allclose(np.asarray(rs.kernel(name, t)), ref, atol=2e-6)


def test_single_pixel_and_tiny_images():
    with jax.enable_x64(True):
        for name in FILTERS:
            out = np.asarray(rs.zoom(np.array([[5.0]]), (3, 4), name, convention="centered"))
            np.testing.assert_allclose(out, 5.0, atol=1e-12)
            out = np.asarray(rs.zoom(np.full((3, 2), 2.0), (1, 1), name, convention="centered"))
            np.testing.assert_allclose(out, 2.0, atol=1e-12)


def test_box_magnification_is_replication_shifted_by_half_a_block():
    """p. 16: the box 'is equivalent to direct replication'; with centres i/s the blocks are shifted: the first
    source pixel gets (s + 1)/2 copies, the others s each (odd s), and the centred convention replicates exactly."""
    with jax.enable_x64(True):
        x = np.arange(1.0, 6.0)[None, :]
        gem = np.asarray(rs.zoom(x, (1, 15), "box"))[0]
        centred = np.asarray(rs.zoom(x, (1, 15), "box", convention="centered"))[0]
    assert gem.tolist() == [1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5, 5, 5, 5]
    np.testing.assert_array_equal(centred, np.repeat(x[0], 3))


def test_mitchell_parameters_can_be_fitted_by_gradient():
    """A few gradient steps on (B, C) lower the error of a down-then-up rescale from the published 1/3, 1/3."""
    with jax.enable_x64(True):
        _fit_check()


def _fit_check():
    yy, xx = np.mgrid[0:32, 0:32] - 16.0
    imgs = jnp.asarray(np.stack([0.5 + 0.5 * np.cos(np.pi * (xx**2 + yy**2) / 64), (xx > 0.3 * yy) * 1.0]))

    def loss(p):
        small = rs.zoom(imgs, (19, 19), "mitchell", convention="centered", B=p[0], C=p[1])
        back = rs.zoom(small, (32, 32), "mitchell", convention="centered", B=p[0], C=p[1])
        return jnp.mean((back - imgs)[:, 4:-4, 4:-4] ** 2)

    vg = jax.jit(jax.value_and_grad(loss))
    p = jnp.array([1 / 3, 1 / 3])
    l0, _ = vg(p)
    for _ in range(30):
        _, g = vg(p)
        p = p - 2.0 * g / (jnp.linalg.norm(g) + 1e-12) * 0.02
    l1, _ = vg(p)
    assert float(l1) < 0.9 * float(l0) and float(p[0]) < 1 / 3


def test_gather_path_equals_dense_path(monkeypatch):
    """Large axes use a gather of the K contributors instead of a dense matrix; both give the same image."""
    with jax.enable_x64(True):
        img = np.random.default_rng(11).uniform(0, 1, (9, 12))
        dense = np.asarray(rs.zoom(img, (14, 7), "lanczos3"))
        monkeypatch.setattr(rs, "_DENSE_LIMIT", 0)
        gathered = np.asarray(rs.zoom(img, (14, 7), "lanczos3"))
    np.testing.assert_allclose(gathered, dense, atol=1e-12)


def test_bad_values_found_after_the_cast_and_bad_axes_and_parameters():
    """Review fixes: a finite float64 image that overflows float32 becomes inf (silent NaN output before);
    an out-of-range axis was wrapped modulo ndim; B, C must be finite scalars."""
    big = np.full((4, 5), 1e39)  # finite in float64, inf in float32
    with pytest.raises(ValueError), np.errstate(over="ignore"):  # (numpy warns of the overflow in the cast)
        rs.zoom(big.astype(np.float64), (3, 3))  # default dtype float32 here (no x64)
    with pytest.raises(ValueError):
        rs.resample(np.zeros((4, 5)), 3, axis=2)
    with pytest.raises(ValueError):
        rs.resample(np.zeros((4, 5)), 3, axis=-3)
    assert rs.resample(np.zeros((4, 5)), 3, axis=-2).shape == (3, 5)
    for bad in (float("nan"), np.array([0.1, 0.2])):
        with pytest.raises(ValueError):
            rs.zoom(np.zeros((4, 5)), (3, 3), "mitchell", B=bad)


def test_filter_c_function_names_are_accepted():
    """A caller transcribing filter.c may pass its function names; each selects the same filter."""
    names = {"filter": "hermite", "box_filter": "box", "triangle_filter": "triangle", "bell_filter": "bell",
             "B_spline_filter": "bspline", "Lanczos3_filter": "lanczos3", "Mitchell_filter": "mitchell",
             "B-spline": "bspline", "Lanczos3": "lanczos3", "Mitchell": "mitchell"}
    for given, want in names.items():
        assert rs.filter_name(given) == want, given
