"""2½-D depth of field: blurred layers composited back to front (GG III, I.8, Scofield, pp. 36-38).

The scene is cut into depth layers that do not interpenetrate; each layer is rendered on its own into a
*premultiplied* RGBA image (colour already multiplied by coverage ``alpha``). Each layer is blurred by a
low-pass kernel whose width follows its distance from the focal plane, with the weights renormalised where the
kernel hangs over the image border (no vignetting), and the blurred layers are composited back to front with
Porter and Duff's *over*. A focus pull is a sequence of such frames in which the foreground's blur grows while
the background's shrinks.

Units: depths, focus distance, focal length and pixel pitch in the same length unit (metres in the book);
blur widths (``sigma``) in pixels, blur variances in pixels squared. Images are ``(..., H, W, C)`` arrays with
channels last; RGBA layers have ``C = 4`` with alpha last.

Every function is jit- and vmap-able and differentiable in its floating inputs; ``radius`` (the kernel's
half-width in pixels) is a static Python integer.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from gems import _validate
from gems.safe_math import safe_div

__all__ = [
    "coc_diameter",
    "blur_variance",
    "gaussian_kernel",
    "sampled_gaussian_kernel",
    "exponential_kernel",
    "disc_kernel",
    "blur",
    "premultiply",
    "unpremultiply",
    "over",
    "composite",
    "render_layers",
    "depth_of_field",
    "gather_blur",
    "focus_schedule",
]


# ------------------------------------------------------------------------------------------------
# optics


def coc_diameter(depth, focus_distance, focal_length, f_number):
    """Diameter of the circle of confusion of a thin lens (Potmesil and Chakravarty 1981).

    Parameters
    ----------
    depth : array_like, shape (...)
        Distance ``z > 0`` of the object point from the lens.
    focus_distance : array_like, shape (...)
        Distance ``z_f > f`` of the plane in focus.
    focal_length : array_like, shape (...)
        Focal length ``f > 0``.
    f_number : array_like, shape (...)
        ``N = f / A`` with ``A`` the aperture diameter; ``N > 0``.

    Returns
    -------
    c : jax.Array, shape (...) (the broadcast shape)
        Diameter of the blur disc on the image plane, in the unit of ``focal_length``:
        ``c = A f |z - z_f| / (z (z_f - f))``. Zero at ``z = z_f``; tends to ``A f / z`` as ``z_f -> inf``.

    Notes
    -----
    The lens images the focus plane at ``v_f = f z_f / (z_f - f)`` and the point at ``v = f z / (z - f)``; the
    cone of light of aperture ``A`` converging to ``v`` cuts the image plane ``v_f`` in a disc of diameter
    ``A |v - v_f| / v``, which simplifies to the formula above. Outside ``jit`` bad values raise
    ``ValueError``; under ``jit`` ``z_f <= f`` gives a negative or infinite diameter. The gradient is finite
    everywhere, also in focus (there ``|.|`` has a kink and JAX returns the zero subgradient).
    """
    z, zf, f, n = (_validate.as_float(a, nm) for a, nm in (
        (depth, "depth"), (focus_distance, "focus_distance"), (focal_length, "focal_length"), (f_number, "f_number")))
    _validate.check_values(lambda a: a > 0, z, f"depth must be > 0, got {depth!r}")
    _validate.check_values(lambda a: a > 0, f, f"focal_length must be > 0, got {focal_length!r}")
    _validate.check_values(lambda a: a > 0, n, f"f_number must be > 0, got {f_number!r}")
    if _validate.is_concrete(zf, f):
        if np.any(np.asarray(zf) <= np.asarray(f)):
            raise ValueError(f"focus_distance must exceed focal_length, got {focus_distance!r} <= {focal_length!r}")
    aperture = f / n
    return aperture * f * jnp.abs(z - zf) / (z * (zf - f))


def blur_variance(depth, focus_distance, focal_length, f_number, pixel_pitch):
    """Per-axis variance, in pixels squared, of the blur disc of :func:`coc_diameter`.

    A uniform disc of diameter ``c`` has the per-axis second moment ``c**2 / 16``; with ``c`` measured in
    pixels (``c / pixel_pitch``) this is the variance of the Gaussian that stands in for the disc. It is a smooth
    function of the focus distance even in focus (the square removes the kink of ``|z - z_f|``).
    """
    pitch = _validate.as_float(pixel_pitch, "pixel_pitch")
    _validate.check_values(lambda a: a > 0, pitch, f"pixel_pitch must be > 0, got {pixel_pitch!r}")
    z, zf, f, n = (_validate.as_float(a) for a in (depth, focus_distance, focal_length, f_number))
    if _validate.is_concrete(z, zf, f, n):
        coc_diameter(z, zf, f, n)  # validation only (concrete inputs; traced ones skip the extra work)
    a = f / n
    c = a * f * (z - zf) / (z * (zf - f) * pitch)  # signed: the square is smooth
    return c * c / 16.0


# ------------------------------------------------------------------------------------------------
# kernels


def _check_radius(radius):
    if not isinstance(radius, (int, np.integer)) or isinstance(radius, bool) or radius < 0:
        raise ValueError(f"radius must be a non-negative Python int (static), got {radius!r}")


def _float(x, name):
    x = _validate.as_float(x, name)
    _validate.check_values(lambda a: a >= 0, x, f"{name} must be >= 0, got {np.asarray(x) if _validate.is_concrete(x) else x}")
    return x


def gaussian_kernel(variance, radius: int):
    """The discrete Gaussian (heat) kernel ``T(n; t) = exp(-t) I_n(t)``, 1-D, on ``-radius..radius``.

    Parameters
    ----------
    variance : array_like, shape ()
        ``t >= 0``, the variance in pixels squared (``sigma**2``).
    radius : int
        Half-width; the kernel has ``2 radius + 1`` taps. Take ``radius >= 3 sqrt(t) + 1``.

    Returns
    -------
    k : jax.Array, shape (2 radius + 1,)
        Sums to 1 exactly; its variance is ``t`` up to wrap-around of the far tails; ``t = 0`` gives the unit
        impulse. Use it separably (:func:`blur` with a 1-D kernel).

    Notes
    -----
    It is the solution of the discrete heat equation ``dk/dt = (k[n-1] - 2 k[n] + k[n+1]) / 2`` started from the
    impulse (Lindeberg's scale-space kernel), computed here from its spectrum ``exp(t (cos w - 1))`` by an
    inverse DFT of length ``2 radius + 1`` (so the tails beyond ``radius`` fold back: negligible for the radius
    above). Unlike the sampled Gaussian it stays a smooth function of ``t`` down to ``t = 0``, where its
    derivative is ``(1/2)`` times the second difference of the impulse, not zero: a sub-pixel blur still has a
    gradient, which the focus-recovery problem of the chapter needs. Outside ``jit`` a negative variance raises
    ``ValueError``; under ``jit`` it gives the analytic continuation (a sharpening kernel with negative taps).
    """
    _check_radius(radius)
    t = _float(variance, "variance")
    m = 2 * radius + 1
    dtype = t.dtype
    w = 2 * np.pi * np.arange(m) / m
    n = np.arange(-radius, radius + 1)
    # spectrum exp(t (cos w - 1)) = 1 + expm1(...): the 1 transforms to the impulse exactly, so t = 0 gives
    # the impulse bit for bit (and x * impulse = x), while the derivative at t = 0 is untouched
    dspec = jnp.expm1(t[..., None] * (jnp.asarray(np.cos(w), dtype) - 1.0))  # (..., m)
    basis = jnp.asarray(np.cos(np.outer(w, n)) / m, dtype)  # (m, m): inverse DFT of a real even spectrum
    return jnp.asarray(n == 0, dtype) + dspec @ basis


def sampled_gaussian_kernel(sigma, radius: int):
    """The sampled Gaussian ``exp(-n**2 / (2 sigma**2))`` on ``-radius..radius``, normalised to sum 1 (1-D).

    ``sigma = 0`` gives the unit impulse, with gradient 0 (the one-sided limit). This is the kernel of
    ``scipy.ndimage.gaussian_filter`` (with ``radius = int(truncate * sigma + 0.5)``). Its gradient with respect to
    ``sigma`` vanishes (faster than any power) as ``sigma -> 0``: prefer :func:`gaussian_kernel` for fitting.
    """
    _check_radius(radius)
    s = _float(sigma, "sigma")
    n = jnp.arange(-radius, radius + 1, dtype=s.dtype)
    s2 = (s * s)[..., None]
    pos = s2 > 0
    e = jnp.where(pos, jnp.exp(-(n * n) / (2 * jnp.where(pos, s2, 1.0))), (n == 0).astype(s.dtype))
    return e / jnp.sum(e, axis=-1, keepdims=True)


def _radial(radius, dtype):
    n = jnp.arange(-radius, radius + 1, dtype=dtype)
    return jnp.sqrt(n[:, None] ** 2 + n[None, :] ** 2)


def exponential_kernel(scale, radius: int):
    """The radial exponential ``exp(-r / scale)`` on the ``(2 radius + 1)**2`` grid, normalised (2-D).

    The gem's filter is "similar to an exponential low-pass filter" (GG III, I.8, p. 37). ``scale`` in pixels;
    ``scale = 0`` gives the impulse (gradient 0). Not separable: use it with :func:`blur` as a 2-D kernel.
    """
    _check_radius(radius)
    s = _float(scale, "scale")
    r = _radial(radius, s.dtype)
    pos = s > 0
    e = jnp.where(pos, jnp.exp(-r / jnp.where(pos, s, 1.0)), (r == 0).astype(s.dtype))
    return e / jnp.sum(e)


def disc_kernel(diameter, radius: int):
    """A pillbox of the given diameter (pixels) with a one-pixel linear edge, normalised (2-D).

    Weight ``clip(diameter / 2 - r + 1/2, 0, 1)`` at distance ``r`` from the centre: the geometric-optics point
    spread of a thin lens (a uniform disc), smoothed so that it is continuous (piecewise linear) in ``diameter``.
    ``diameter = 0`` gives the impulse.
    """
    _check_radius(radius)
    d = _float(diameter, "diameter")
    r = _radial(radius, d.dtype)
    e = jnp.clip(d / 2 - r + 0.5, 0.0, 1.0)
    return e / jnp.sum(e)


# ------------------------------------------------------------------------------------------------
# blurring


def _toeplitz(n, k):
    """Convolution matrices: T[..., i, j] = k[..., i - j + r] (zero outside), for kernels k (..., 2r + 1)."""
    r = k.shape[-1] // 2
    d = np.arange(n)[:, None] - np.arange(n)[None, :] + r
    inside = (d >= 0) & (d <= 2 * r)
    return jnp.where(jnp.asarray(inside), k[..., np.clip(d, 0, 2 * r)], 0.0)


def _apply(x, kernel):
    """Zero-padded 'same' convolution of x (B, H, W, C) with a 1-D (separable) or 2-D kernel, as banded matmuls.

    XLA's CPU depthwise convolution is slow; the same sums as dense (banded Toeplitz) matrix products are exact,
    vmap cleanly (a batch of kernels is a batch of matrices) and run at matmul speed.
    """
    h, w = x.shape[1], x.shape[2]
    hi = lax.Precision.HIGHEST
    if kernel.ndim == 1:
        y = jnp.einsum("wv,bhvc->bhwc", _toeplitz(w, kernel), x, precision=hi)
        return jnp.einsum("ih,bhwc->biwc", _toeplitz(h, kernel), y, precision=hi)
    rows = _toeplitz(w, kernel)  # (K, W, W): row a of the kernel along the width
    shifts = _toeplitz(h, jnp.eye(kernel.shape[0], dtype=kernel.dtype))  # (K, H, H): shift by a - r
    y = jnp.einsum("awv,bhvc->abhwc", rows, x, precision=hi)
    return jnp.einsum("aih,abhwc->biwc", shifts, y, precision=hi)


def blur(image, kernel, renormalize: bool = True):
    """Convolve every channel of ``image`` with ``kernel``, treating the outside of the image as unknown.

    Parameters
    ----------
    image : array_like, shape (..., H, W, C)
        Channels last (for RGBA layers: premultiplied colour and alpha, so that colour and coverage are blurred
        together and edges keep their colour).
    kernel : array_like, shape (K,) or (K, K), K odd
        A 1-D kernel is applied separably (rows, then columns); a 2-D one directly. It is a convolution (the
        kernel is flipped), centred on the middle tap.
    renormalize : bool
        True (default): divide by the kernel's weight that falls inside the image, ``(k * I) / (k * 1)``; the
        gem's remedy for vignetting, i.e. *normalised convolution*. A constant image stays constant up to the
        corners. False: zero padding; the border darkens (to 1/2 at edges, 1/4 at corners, for wide kernels).

    Returns
    -------
    jax.Array, shape (..., H, W, C), the dtype of ``image`` (and ``kernel``) promoted.
    """
    x = _validate.as_float(image, "image")
    k = _validate.as_float(kernel, "kernel")
    if x.ndim < 3 or 0 in x.shape[-3:]:
        raise ValueError(f"image must have shape (..., H, W, C) with H, W, C >= 1, got {tuple(x.shape)}")
    if k.ndim not in (1, 2) or any(s % 2 == 0 for s in k.shape) or (k.ndim == 2 and k.shape[0] != k.shape[1]):
        raise ValueError(f"kernel must have shape (K,) or (K, K) with K odd, got {tuple(k.shape)}")
    dtype = jnp.result_type(x.dtype, k.dtype)
    x, k = x.astype(dtype), k.astype(dtype)
    lead, (h, w, c) = x.shape[:-3], x.shape[-3:]
    out = _apply(x.reshape((-1, h, w, c)), k).reshape(x.shape)
    if renormalize:
        weight = _apply(jnp.ones((1, h, w, 1), dtype), k)[0]
        out = safe_div(out, weight)
    return out


# ------------------------------------------------------------------------------------------------
# compositing (Porter and Duff 1984), premultiplied RGBA


def premultiply(rgba):
    """Straight ``(r, g, b, a)`` to premultiplied ``(a r, a g, a b, a)``; shape ``(..., 4)``."""
    x = _validate.as_float(rgba, "rgba")
    _validate.check_trailing_shape(x, (4,), "rgba")
    return jnp.concatenate([x[..., :3] * x[..., 3:], x[..., 3:]], axis=-1)


def unpremultiply(rgba):
    """Premultiplied to straight colour; where alpha is 0 the colour is 0 (finite gradients)."""
    x = _validate.as_float(rgba, "rgba")
    _validate.check_trailing_shape(x, (4,), "rgba")
    return jnp.concatenate([safe_div(x[..., :3], x[..., 3:]), x[..., 3:]], axis=-1)


def over(front, back):
    """Porter-Duff *over* on premultiplied colours: ``front + (1 - alpha_front) back``; shape ``(..., C)``.

    The last channel is alpha. Associative (``a over (b over c) = (a over b) over c``), with the transparent
    pixel as its identity.
    """
    f = _validate.as_float(front, "front")
    b = _validate.as_float(back, "back")
    if f.shape[-1:] != b.shape[-1:]:
        raise ValueError(f"front and back need the same number of channels, got {f.shape} and {b.shape}")
    return f + (1.0 - f[..., -1:]) * b


def composite(layers):
    """Composite ``layers`` (L, ..., C), ordered back to front (index 0 farthest), with *over*."""
    x = _validate.as_float(layers, "layers")
    if x.ndim < 2 or x.shape[0] == 0:
        raise ValueError(f"layers must have shape (L, ..., C) with L >= 1, got {tuple(x.shape)}")
    return functools.reduce(lambda acc, front: over(front, acc), list(x[1:]), x[0])


# ------------------------------------------------------------------------------------------------
# the 2½-D pipeline


def _check_layers(layers, depths):
    x = _validate.as_float(layers, "layers")
    if x.ndim != 4 or x.shape[-1] != 4 or 0 in x.shape[:3]:
        raise ValueError(f"layers must have shape (L, H, W, 4) (premultiplied RGBA, L, H, W >= 1), got {tuple(x.shape)}")
    z = _validate.as_float(depths, "depths")
    if z.shape != x.shape[:1]:
        raise ValueError(f"depths must have shape ({x.shape[0]},), got {tuple(z.shape)}")
    return x, z


def _check_variances(variances, n):
    t = _validate.as_float(variances, "variances")
    if t.shape != (n,):
        raise ValueError(f"variances must have shape ({n},), got {tuple(t.shape)}")
    _validate.check_values(lambda a: a >= 0, t, f"variances must be >= 0 (pixels squared), got {np.asarray(t) if _validate.is_concrete(t) else t}")
    return t


def render_layers(layers, depths, variances, radius: int, renormalize: bool = True):
    """Blur each layer by its own discrete Gaussian and composite them back to front.

    Parameters
    ----------
    layers : array_like, shape (L, H, W, 4)
        Premultiplied RGBA layers, one per depth cluster, in any order.
    depths : array_like, shape (L,)
        A representative depth of each layer; only their order is used (farthest composited first).
    variances : array_like, shape (L,)
        Blur variance of each layer, pixels squared (``sigma**2``; 0 = in focus, returned bit for bit).
    radius : int
        Half-width of the kernels (static).
    renormalize : bool
        Renormalise at the image border (see :func:`blur`).

    Returns
    -------
    jax.Array, shape (H, W, 4): the premultiplied frame.

    Notes
    -----
    Outside ``jit`` a negative variance raises ``ValueError``; under ``jit`` it gives the kernel's analytic
    continuation (a sharpening kernel with negative taps, values may leave ``[0, 1]``), and NaN gives NaN.
    """
    x, z = _check_layers(layers, depths)
    t = _check_variances(variances, z.shape[0])
    kernels = jax.vmap(lambda v: gaussian_kernel(v, radius))(t)
    blurred = jax.vmap(lambda im, k: blur(im, k, renormalize))(x, kernels)  # t = 0: the layer, bit for bit
    return composite(blurred[jnp.argsort(-z)])


def depth_of_field(layers, depths, focus_distance, focal_length, f_number, pixel_pitch, radius: int,
                   renormalize: bool = True):
    """One frame of the 2½-D method with thin-lens blur: :func:`blur_variance` then :func:`render_layers`.

    All lengths in one unit (metres); ``depths`` shape (L,), the rest scalars (or broadcastable to (L,)).
    Differentiable in ``focus_distance``, ``f_number``, ``focal_length`` and the layers.
    """
    _, z = _check_layers(layers, depths)
    t = blur_variance(z, focus_distance, focal_length, f_number, pixel_pitch)
    return render_layers(layers, z, t, radius, renormalize)


def gather_blur(image, labels, variances, radius: int):
    """Single-image post-process: blur a finished frame with the blur of the layer seen at each pixel.

    The alternative to the layered method: ``out[p] = (k_{labels[p]} * image)[p]``, each pixel gathering with its
    own layer's kernel from the *composited* (pinhole) image, which has no colour for what the foreground hides.
    ``image`` (H, W, C), ``labels`` (H, W) of an integer dtype with values in ``[0, L)``, ``variances`` (L,), >= 0.
    Renormalised at the border. Outside ``jit`` labels out of range and negative variances raise ``ValueError``;
    under ``jit`` a label out of range gives NaN at that pixel (JAX's fill value for an out-of-bounds gather).
    """
    im = _validate.as_float(image, "image")
    lab = jnp.asarray(labels)
    tt = jnp.asarray(variances)
    if im.ndim != 3 or 0 in im.shape or lab.shape != im.shape[:2] or tt.ndim != 1 or tt.shape[0] == 0:
        raise ValueError(f"need image (H, W, C), labels (H, W), variances (L,); got {im.shape}, {lab.shape}, {tt.shape}")
    t = _check_variances(variances, tt.shape[0])
    if not jnp.issubdtype(lab.dtype, jnp.integer):
        raise ValueError(f"labels must have an integer dtype, got {lab.dtype}")
    _validate.check_values(lambda a: (a >= 0) & (a < t.shape[0]), lab, f"labels must lie in [0, {t.shape[0]}), got values outside")
    kernels = jax.vmap(lambda v: gaussian_kernel(v, radius))(t)
    versions = jax.vmap(lambda k: blur(im, k))(kernels)  # (L, H, W, C)
    return jnp.take_along_axis(versions, lab[None, :, :, None].astype(jnp.int32), axis=0)[0]


def focus_schedule(n_frames: int, sigma_max, ease: str = "linear"):
    """The gem's change-of-focus schedule: foreground blur rising from 0 to ``sigma_max``, background reversed.

    Returns ``(foreground, background)``, each of shape ``(n_frames,)`` in pixels (blur ``sigma``), with
    ``background = foreground[::-1]`` (GG III, I.8, p. 37). ``ease="smoothstep"`` uses ``3 s**2 - 2 s**3``
    instead of the linear ramp ``s = frame / (n_frames - 1)``.
    """
    if not isinstance(n_frames, (int, np.integer)) or n_frames < 2:
        raise ValueError(f"n_frames must be an int >= 2, got {n_frames!r}")
    if ease not in ("linear", "smoothstep"):
        raise ValueError(f"ease must be 'linear' or 'smoothstep', got {ease!r}")
    s_max = _float(sigma_max, "sigma_max")
    s = jnp.linspace(0.0, 1.0, n_frames, dtype=s_max.dtype)
    if ease == "smoothstep":
        s = s * s * (3.0 - 2.0 * s)
    fg = s_max * s
    return fg, fg[::-1]
