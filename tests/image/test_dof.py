"""Tests for gems.image.dof (GG III, I.8, Scofield: 2½-D depth of field).

References: thin-lens optics by paraxial ray tracing (independent of the closed form), ``scipy.special.ive``
(the discrete Gaussian), ``scipy.ndimage`` (convolve, gaussian_filter), a dense brute-force convolution, and a
z-buffer for sharp layers.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy import ndimage, special

from gems.image import dof

F, N_STOP, PITCH = 0.05, 1.4, 1e-4  # 50 mm f/1.4, 0.1 mm pixels
S = 32  # image size of every test scene
R = 8  # kernel radius of every test scene


def disc_alpha(s=S, cy=15.0, cx=13.0, rad=8.0):
    yy, xx = np.mgrid[:s, :s]
    return np.clip(rad - np.hypot(yy - cy, xx - cx) + 0.5, 0.0, 1.0)


def scene(s=S):
    """Two premultiplied layers: an opaque textured background (4 m) and a coloured disc (1 m)."""
    rng = np.random.default_rng(0)
    bg = np.concatenate([ndimage.uniform_filter(rng.random((s, s, 3)), (3, 3, 1)), np.ones((s, s, 1))], -1)
    a = disc_alpha(s)[..., None]
    fg = np.concatenate([np.array([0.9, 0.3, 0.1]) * a, a], -1)
    return np.stack([bg, fg]), np.array([4.0, 1.0])


LAYERS, DEPTHS = scene()
blur_j = jax.jit(dof.blur, static_argnums=2)
frame = jax.jit(lambda zf, lay: dof.depth_of_field(lay, jnp.asarray(DEPTHS, lay.dtype), zf, F, N_STOP, PITCH, R))


# ------------------------------------------------------------------------------------------------
# optics


def test_coc_matches_paraxial_ray_tracing(x64):
    # Trace the marginal ray from an axial point at depth z through the rim of the aperture (height A/2):
    # slope before the lens u = h / z, after the thin lens u' = u - h / f; it reaches the image plane of the
    # focus distance at height y = h - u' v_f ... in the convention where the ray travels towards +v.
    z = np.array([0.5, 1.0, 2.0, 3.0, 7.0, 40.0])[:, None]
    zf = np.array([0.8, 3.0, 10.0])[None, :]
    a = F / N_STOP
    h = a / 2
    v_f = 1.0 / (1.0 / F - 1.0 / zf)  # Gauss: 1/z + 1/v = 1/f
    slope_in = h / z
    slope_out = slope_in - h / F
    y = h + slope_out * v_f
    c_ray = 2 * np.abs(y)
    c = np.asarray(dof.coc_diameter(z, zf, F, N_STOP))
    np.testing.assert_allclose(c, c_ray, rtol=1e-12, atol=1e-15)
    # limits: zero in focus, A f / z for a focus at infinity
    assert float(dof.coc_diameter(3.0, 3.0, F, N_STOP)) == 0.0
    np.testing.assert_allclose(float(dof.coc_diameter(2.0, 1e12, F, N_STOP)), a * F / 2.0, rtol=1e-9)
    # the variance is (c / pitch)^2 / 16, the second moment of a uniform disc of diameter c
    np.testing.assert_allclose(np.asarray(dof.blur_variance(z, zf, F, N_STOP, PITCH)), (c / PITCH) ** 2 / 16, rtol=1e-12)


def test_disc_second_moment_is_c_squared_over_16(x64):
    # brute force: a fine grid over a disc of diameter c
    c = 2.0
    g = (np.arange(1000) + 0.5) / 1000 * c - c / 2
    xx, yy = np.meshgrid(g, g)
    inside = xx**2 + yy**2 <= (c / 2) ** 2
    assert abs(np.mean(xx[inside] ** 2) - c * c / 16) < 3e-4


def test_gradients_in_focus_are_finite(x64):
    gc = jax.grad(lambda zf: dof.coc_diameter(2.0, zf, F, N_STOP))
    assert np.isfinite(float(gc(2.0)))
    gv = jax.grad(lambda zf: dof.blur_variance(2.0, zf, F, N_STOP, PITCH))
    assert float(gv(2.0)) == 0.0  # the minimum of a smooth function
    # one call checks a depth in focus (2 m, the kink of |z - z_f| squared away) and one out of focus (1 m)
    both = lambda zf, n: dof.blur_variance(jnp.array([2.0, 1.0]), zf, F, n, PITCH)
    check_grads(both, (2.0, 2.0), order=2, modes=["fwd", "rev"])


# ------------------------------------------------------------------------------------------------
# kernels


def test_heat_kernel_is_exp_minus_t_bessel_i(x64):
    n = np.arange(-12, 13)
    for t in (0.05, 0.5, 2.0, 9.0):
        k = np.asarray(dof.gaussian_kernel(t, 12))
        exact = special.ive(n, t)
        tail = 1.0 - exact.sum()  # the mass beyond the radius, which the length-25 DFT folds back
        assert np.abs(k - exact).max() <= tail + 1e-15
        assert abs(k.sum() - 1) < 1e-14
        assert abs(np.sum(n * n * k) - t) <= 2 * 13**2 * tail + 1e-12
    k0 = np.asarray(dof.gaussian_kernel(0.0, 4))
    assert np.array_equal(k0, (np.arange(-4, 5) == 0).astype(float))  # the impulse, bit for bit
    # d/dt at t = 0 is half the second difference of the impulse: (1/2, -1, 1/2) in the middle
    d0 = np.asarray(jax.jacfwd(lambda t: dof.gaussian_kernel(t, 4))(0.0))
    np.testing.assert_allclose(d0, [0, 0, 0, 0.5, -1, 0.5, 0, 0, 0], atol=1e-14)
    # (jitted: the finite differences step to t < 0, where the kernel continues analytically)
    check_grads(jax.jit(lambda t: dof.gaussian_kernel(t, 4)), (0.0,), order=2, modes=["fwd", "rev"])


def test_sampled_gaussian_is_scipys_and_its_gradient_vanishes_at_zero(x64):
    x = np.random.default_rng(1).random((S, S, 3))
    for sigma in (0.7, 2.0):
        radius = int(4.0 * sigma + 0.5)
        ref = ndimage.gaussian_filter(x, (sigma, sigma, 0), mode="constant", truncate=4.0)
        k = np.pad(np.asarray(dof.sampled_gaussian_kernel(sigma, radius)), 8 - radius)  # zero taps: one shape
        ours = np.asarray(blur_j(x, k, False))
        np.testing.assert_allclose(ours, ref, atol=1e-13)
        ones = ndimage.gaussian_filter(np.ones((S, S)), sigma, mode="constant", truncate=4.0)
        np.testing.assert_allclose(np.asarray(blur_j(x, k, True)), ref / ones[..., None], atol=1e-13)
    g = np.asarray(jax.jacfwd(lambda s: dof.sampled_gaussian_kernel(s, 3))(0.0))
    assert np.all(g == 0)  # finite, and zero: a sub-pixel blur gives the fit no gradient
    assert np.array_equal(np.asarray(dof.sampled_gaussian_kernel(0.0, 3)), (np.arange(-3, 4) == 0).astype(float))


def test_2d_kernels_match_scipy_convolve_and_brute_force(x64):
    rng = np.random.default_rng(2)
    x = rng.random((S, S, 2))
    ones = np.ones((S, S))
    for k in (np.asarray(dof.exponential_kernel(1.5, 4)), np.asarray(dof.disc_kernel(5.0, 3)), rng.random((5, 5))):
        ref = np.stack([ndimage.convolve(x[..., c], k, mode="constant") for c in range(2)], -1)
        kp = np.pad(k, 4 - k.shape[0] // 2)  # zero taps around: the same sums, and one compiled shape (9, 9)
        np.testing.assert_allclose(np.asarray(blur_j(x, kp, False)), ref, atol=1e-12)
        w = ndimage.convolve(ones, k, mode="constant")
        np.testing.assert_allclose(np.asarray(blur_j(x, kp, True)), ref / w[..., None], atol=1e-12)
    # a dense brute-force convolution (no library) with an asymmetric kernel, on a small image
    k = rng.random((3, 3))
    xs = x[:7, :9, :1]
    brute = np.zeros_like(xs)
    for i in range(7):
        for j in range(9):
            for a in range(3):
                for b in range(3):
                    ii, jj = i - (a - 1), j - (b - 1)
                    if 0 <= ii < 7 and 0 <= jj < 9:
                        brute[i, j] += k[a, b] * xs[ii, jj]
    np.testing.assert_allclose(np.asarray(dof.blur(xs, k, renormalize=False)), brute, atol=1e-13)
    # the kernels are normalised and radially symmetric; the disc's area grows with its diameter
    for k in (dof.exponential_kernel(2.0, 5), dof.disc_kernel(6.0, 5)):
        k = np.asarray(k)
        assert abs(k.sum() - 1) < 1e-14 and np.allclose(k, k.T) and np.allclose(k, k[::-1])


def test_renormalised_blur_keeps_constants_and_zero_padding_vignettes():
    img = jnp.full((S, S, 4), 0.7, jnp.float32)
    k = dof.gaussian_kernel(400.0, 3 * S)  # much wider than the image
    good = np.asarray(dof.blur(img, k))
    assert np.abs(good - 0.7).max() < 1e-6  # corners too
    bad = np.asarray(dof.blur(img, dof.gaussian_kernel(16.0, 12), renormalize=False))
    assert abs(bad[S // 2, S // 2, 0] - 0.7) < 1e-5  # the interior is untouched
    # for a wide kernel the corner keeps about a quarter, the middle of an edge about a half
    # (wide compared with a pixel, narrow compared with the image): the centre tap is 1 / (sigma sqrt(2 pi))
    k = dof.gaussian_kernel(64.0, 30)
    wide = np.asarray(dof.blur(jnp.ones((64, 64, 1)), k, renormalize=False))
    half = 0.5 + float(k[30]) / 2  # the share of a 1-D kernel on one side, centre tap included
    assert abs(wide[0, 0, 0] - half**2) < 1e-5 and abs(wide[0, 32, 0] - half) < 1e-5 and abs(wide[32, 32, 0] - 1) < 1e-5
    assert 0.25 < wide[0, 0, 0] < 0.28 and 0.5 < wide[0, 32, 0] < 0.53
    assert bad[0, 0, 0] < 0.7 * 0.35


def test_premultiplied_blur_keeps_edges_straight_blur_darkens():
    # A white disc over a white background must stay white whatever the blur.
    a = jnp.asarray(disc_alpha(), jnp.float32)[..., None]
    straight = jnp.concatenate([jnp.ones((S, S, 3)) * (a > 0), a], -1)  # colour 0 where alpha = 0
    k = dof.gaussian_kernel(4.0, R)
    white = jnp.ones((S, S, 4))
    good = dof.over(dof.blur(dof.premultiply(straight), k), white)
    assert np.abs(np.asarray(good) - 1).max() < 1e-6
    rgb_b, a_b = dof.blur(straight[..., :3], k), dof.blur(straight[..., 3:], k)
    bad = dof.over(jnp.concatenate([rgb_b * a_b, a_b], -1), white)  # blurred straight colour, then premultiplied
    assert float(bad[..., 0].min()) < 0.85  # negative control: a dark ring


def test_alpha_matte_is_antialiased_a_binary_matte_is_not():
    # The gem's point about the opacity mask (p. 37): a matte with fractional coverage composites to the
    # area-sampled (box-filtered) picture exactly; a binary (in/out) matte leaves staircase errors at the edge.
    sub = 8  # brute force: 8 x 8 samples per pixel of a red disc over a per-pixel grey background
    ys = (np.arange(S * sub) + 0.5) / sub
    inside = np.hypot(ys[:, None] - 15.3, ys[None, :] - 13.7) <= 9.2  # (S sub, S sub)
    coverage = inside.reshape(S, sub, S, sub).mean((1, 3))
    grey = np.random.default_rng(5).random((S, S))
    red = np.array([1.0, 0.0, 0.0])
    back = np.concatenate([grey[..., None] * np.ones(3), np.ones((S, S, 1))], -1)
    fine = np.where(inside[..., None], red, np.repeat(np.repeat(grey, sub, 0), sub, 1)[..., None] * np.ones(3))
    exact = fine.reshape(S, sub, S, sub, 3).mean((1, 3))  # the anti-aliased picture
    for mask, ok in ((coverage, True), ((coverage >= 0.5).astype(float), False)):
        front = np.concatenate([red * mask[..., None], mask[..., None]], -1)
        err = np.abs(np.asarray(dof.over(front, back), np.float64)[..., :3] - exact).max()
        assert (err < 1e-6) if ok else (err > 0.2), (ok, err)


def test_over_is_associative_with_identity_and_limits():
    rng = np.random.default_rng(3)
    a, b, c = (dof.premultiply(rng.random((50, 4))) for _ in range(3))
    np.testing.assert_allclose(np.asarray(dof.over(a, dof.over(b, c))), np.asarray(dof.over(dof.over(a, b), c)), atol=1e-6)
    clear = jnp.zeros((50, 4))
    np.testing.assert_array_equal(np.asarray(dof.over(clear, b)), np.asarray(b))
    np.testing.assert_array_equal(np.asarray(dof.over(b, clear)), np.asarray(b))
    opaque = a.at[:, 3].set(1.0)
    np.testing.assert_array_equal(np.asarray(dof.over(opaque, b)), np.asarray(opaque))
    out = np.asarray(dof.over(a, b))
    assert np.all(out[:, 3] <= 1) and np.all(out[:, :3] <= out[:, 3:] + 1e-7)  # still premultiplied


def test_sharp_layers_give_the_z_buffered_picture_bit_for_bit():
    rng = np.random.default_rng(4)
    masks = rng.random((3, S, S)) < 0.5
    masks[0] = True  # an opaque back layer
    cols = rng.random((3, S, S, 3))
    layers = np.concatenate([cols * masks[..., None], masks[..., None]], -1).astype(np.float32)
    depths = np.array([9.0, 5.0, 2.0])
    zbuf = np.where(masks[2][..., None], layers[2], np.where(masks[1][..., None], layers[1], layers[0]))
    for perm in ([0, 1, 2], [2, 0, 1]):  # the input order does not matter, only the depths
        out = dof.render_layers(layers[perm], depths[perm], jnp.zeros(3), R)
        np.testing.assert_array_equal(np.asarray(out), zbuf)


def test_layered_blur_has_no_halo_but_the_single_image_gather_does():
    # In-focus disc (1 m) over a blurred background (4 m): the disc's colour must not leak out of the disc.
    lay = LAYERS.astype(np.float32)
    lay[0, ..., 0] = 0.0  # a background without red: any red outside the disc is a leak
    t = np.asarray(dof.blur_variance(DEPTHS, 1.0, F, N_STOP, PITCH))
    assert t[1] == 0 and t[0] > 4
    layered = np.asarray(dof.render_layers(lay, DEPTHS, t, R))
    sharp = np.asarray(dof.composite(lay))
    labels = (lay[1, ..., 3] > 0).astype(np.int32)  # the layer seen at each pixel
    gathered = np.asarray(dof.gather_blur(sharp, labels, t, R))
    outside = disc_alpha() == 0
    assert layered[outside, 0].max() == 0.0
    assert gathered[outside, 0].max() > 0.2  # negative control: a halo of the disc's colour


def test_blurred_foreground_reveals_the_layer_behind():
    # Focus on the background: the foreground's blurred rim shows background colour where the sharp picture had
    # only foreground; the single-image gather cannot (it never saw what the disc hides).
    lay = LAYERS.astype(np.float32)
    hidden = disc_alpha() == 1  # wholly covered by the disc
    lay[0, ..., :3] = np.where(hidden[..., None], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0])  # blue only behind the disc
    lay[1, ..., 2] = 0.0  # and none in the disc
    t = np.asarray(dof.blur_variance(DEPTHS, 4.0, F, N_STOP, PITCH))
    assert t[0] == 0 and t[1] > 4
    layered = np.asarray(dof.render_layers(lay, DEPTHS, t, R))
    sharp = np.asarray(dof.composite(lay))
    assert sharp[..., 2].max() == 0  # the pinhole picture has no blue at all
    gathered = np.asarray(dof.gather_blur(sharp, (disc_alpha() > 0).astype(np.int32), t, R))
    rim = (disc_alpha() == 1) & (ndimage.distance_transform_edt(disc_alpha() == 1) <= 2)
    assert layered[rim, 2].min() > 0.15  # blue shows through inside the disc's blurred silhouette
    assert gathered[..., 2].max() == 0  # negative control: what the pinhole picture lost stays lost


# ------------------------------------------------------------------------------------------------
# the change of focus


def test_schedule_is_reversed_and_the_middle_frame_blurs_both():
    fg, bg = dof.focus_schedule(9, 3.0)
    np.testing.assert_array_equal(np.asarray(bg), np.asarray(fg)[::-1])
    assert float(fg[0]) == 0 and float(fg[-1]) == 3 and float(bg[0]) == 3 and float(bg[-1]) == 0
    assert float(fg[4]) > 0 and float(bg[4]) > 0
    fs, bs = dof.focus_schedule(9, 3.0, ease="smoothstep")
    assert np.all(np.diff(np.asarray(fs)) >= 0) and float(fs[4]) == 1.5
    np.testing.assert_array_equal(np.asarray(bs), np.asarray(fs)[::-1])


def test_thin_lens_schedule_is_reversed_in_dioptres_not_in_distance(x64):
    z1, z2 = 1.0, 4.0
    s = np.linspace(0, 1, 11)
    # focus moving uniformly in dioptres from 1/z1 to 1/z2
    zf = 1 / (1 / z1 + (1 / z2 - 1 / z1) * s)
    c1, c2 = (np.asarray(dof.coc_diameter(z, zf, F, N_STOP)) for z in (z1, z2))
    rel = np.abs(c1 - c2[::-1]).max() / c1.max()
    bound = F * (1 / z1 - 1 / z2) / (1 - F / z1)  # the factor z_f / (z_f - f) differs by at most this
    assert rel <= bound + 1e-12 and rel < 0.04
    # focus moving uniformly in distance: far from reversed
    zf = z1 + (z2 - z1) * s
    c1, c2 = (np.asarray(dof.coc_diameter(z, zf, F, N_STOP)) for z in (z1, z2))
    assert np.abs(c1 - c2[::-1]).max() / c1.max() > 0.5


# ------------------------------------------------------------------------------------------------
# jit, vmap, dtypes, gradients


def test_jit_vmap_and_dtypes(dtype):
    lay = jnp.asarray(LAYERS, dtype)
    zfs = jnp.asarray([1.0, 2.0, 4.0], dtype)
    many = jax.vmap(lambda z: frame(z, lay))(zfs)
    assert many.dtype == dtype and many.shape == (3, S, S, 4)
    one = frame(2.0, lay)  # the same jitted frame without vmap
    np.testing.assert_allclose(np.asarray(many[1]), np.asarray(one), atol=1e-5 if dtype == jnp.float32 else 1e-12)
    assert np.asarray(many[..., 3]).max() <= 1 + 1e-6


def test_check_grads_of_a_frame_in_and_out_of_focus(x64):
    lay = jnp.asarray(LAYERS[:, 8:18, 8:18])  # a corner of the disc over the background
    small = lambda zf, n: jnp.sum(dof.depth_of_field(lay, jnp.asarray(DEPTHS), zf, F, n, PITCH, 4) ** 2)
    small = jax.jit(small)
    for zf in (1.0, 2.5):  # 1.0: the foreground exactly in focus (variance 0)
        check_grads(small, (zf, N_STOP), order=1, modes=["fwd", "rev"])
        assert np.isfinite(float(jax.grad(small)(zf, N_STOP)))


def test_focus_distance_is_recovered_by_gauss_newton():
    lay = jnp.asarray(LAYERS, jnp.float32)
    target = frame(3.0, lay)
    img = lambda d: frame(1.0 / d, lay)

    @jax.jit
    def step(d):
        r = img(d) - target
        jac = jax.jvp(img, (d,), (jnp.ones_like(d),))[1]
        return d - jnp.sum(jac * r) / jnp.sum(jac * jac)

    d = jnp.float32(1 / 1.5)
    for _ in range(8):
        d = step(d)
    assert abs(1 / float(d) - 3.0) < 2e-3


def test_bad_inputs():
    with pytest.raises(ValueError, match="variance"):
        dof.gaussian_kernel(-1.0, 3)
    with pytest.raises(ValueError, match="radius"):
        dof.gaussian_kernel(1.0, 2.5)
    with pytest.raises(ValueError, match="kernel"):
        dof.blur(jnp.ones((8, 8, 4)), jnp.ones(4))
    with pytest.raises(ValueError, match="image"):
        dof.blur(jnp.ones((8, 8)), jnp.ones(3))
    with pytest.raises(ValueError, match="layers"):
        dof.render_layers(jnp.ones((2, 8, 8, 3)), jnp.array([1.0, 2.0]), jnp.zeros(2), 2)
    with pytest.raises(ValueError, match="depths"):
        dof.render_layers(jnp.ones((2, 8, 8, 4)), jnp.array([1.0]), jnp.zeros(1), 2)
    with pytest.raises(ValueError, match="focus_distance"):
        dof.coc_diameter(1.0, 0.04, F, N_STOP)
    with pytest.raises(ValueError, match="depth"):
        dof.coc_diameter(-1.0, 2.0, F, N_STOP)
    with pytest.raises(ValueError, match="pixel_pitch"):
        dof.blur_variance(1.0, 2.0, F, N_STOP, 0.0)
    with pytest.raises(ValueError, match="rgba"):
        dof.premultiply(jnp.ones((4, 3)))
    with pytest.raises(ValueError, match="n_frames"):
        dof.focus_schedule(1, 2.0)
    with pytest.raises(ValueError, match="sigma_max"):
        dof.focus_schedule(5, -2.0)


def test_bad_layer_inputs_raise_instead_of_silent_garbage():
    # (review) a negative variance used to sharpen silently, out-of-range labels gave NaN or were clamped,
    # empty images and empty layer stacks raised ZeroDivisionError / IndexError
    lay = jnp.zeros((2, 8, 8, 4))
    with pytest.raises(ValueError, match="variances"):
        dof.render_layers(lay, jnp.array([2.0, 1.0]), jnp.array([-1.0, 0.0]), 2)
    with pytest.raises(ValueError, match="variances"):
        dof.gather_blur(jnp.ones((8, 8, 3)), jnp.zeros((8, 8), jnp.int32), jnp.array([-1.0, 1.0]), 2)
    for bad in (jnp.full((8, 8), 2), jnp.full((8, 8), -1)):
        with pytest.raises(ValueError, match="labels"):
            dof.gather_blur(jnp.ones((8, 8, 3)), bad, jnp.array([0.0, 1.0]), 2)
    with pytest.raises(ValueError, match="labels"):
        dof.gather_blur(jnp.ones((8, 8, 3)), jnp.full((8, 8), 0.7), jnp.array([0.0, 1.0]), 2)
    with pytest.raises(ValueError, match="image"):
        dof.blur(jnp.ones((0, 8, 4)), jnp.ones(3))
    with pytest.raises(ValueError, match="layers"):
        dof.render_layers(jnp.zeros((0, 8, 8, 4)), jnp.zeros(0), jnp.zeros(0), 2)
    with pytest.raises(ValueError, match="layers"):
        dof.composite(jnp.zeros((0, 8, 8, 4)))
    # under jit the values cannot be seen: a negative variance gives the documented sharpening continuation
    out = jax.jit(lambda t: dof.render_layers(lay, jnp.array([2.0, 1.0]), t, 2))(jnp.array([-0.1, 0.0]))
    assert out.shape == (8, 8, 4)
