"""General filtered image rescaling: Schumacher's two-pass zoom (GG III, I.2, pp. 8-16).

An image is resampled one axis at a time. For destination pixel ``i`` of an axis scaled by
``s = n_dst / n_src`` the source position is ``c(i)``; the output is a weighted sum of the source
pixels ``j`` near ``c``:

* magnification (``s >= 1``): ``dst_i = sum_j f(c - j) src_j`` over ``|c - j| <= support``;
* minification (``s < 1``): the filter is stretched by ``1/s`` and divided by the same factor,
  ``dst_i = sum_j s f(s (c - j)) src_j`` over ``|c - j| <= support / s``.

The per-pixel lists of ``(index, weight)`` pairs are the gem's *contributor lists*
(:func:`contributions`); :func:`resample` applies them along one axis and :func:`zoom` applies them to
the rows first (into an intermediate image) and then to the columns, as ``zoom()`` in the gem's
``filter.c`` does.

Two conventions
---------------
``convention="gem"`` reproduces ``filter.c`` (fzoom v0.20) arithmetic: centre ``c = i / s`` (no
half-pixel offset), taps ``ceil(c - width) .. floor(c + width)``, weights **not normalised**, the C's
asymmetric mirror boundary (``j < 0 -> -j``, ``j >= n -> 2n - 1 - j``), rows before columns. The
contributor lists are built in float64 NumPy on the host from the (static) sizes, exactly as the C builds
them, and cast once to the image's dtype.

Matching ``filter.c`` to 1e-6
-----------------------------
The call is ``zoom(img, (h, w), filter)`` with ``filter`` one of ``"hermite"`` (the C's ``filter``, the
default), ``"box"``, ``"triangle"``, ``"bell"``, ``"bspline"``, ``"lanczos3"``, ``"mitchell"`` (B = C = 1/3),
an fzoom letter, or a C function name (``"B_spline_filter"``); ``convention="gem"`` is the default. The C keeps
weights and sums in double; how close we come depends only on the dtype of the passes:

* ``jax.config.update("jax_enable_x64", True)`` (or ``with jax.enable_x64(True):``) and a float64 or integer
  image: float64 passes, within about 1e-13 of the C on 0..255 data (tested at 1e-9 against a transcription);
* float32 and data in [0, 1] (divide by 255, multiply the result back only if you accept float32): within
  about 2e-7 of the C's values / 255;
* float32 and 0..255 data: **not** 1e-6. One float32 ulp at 128..256 is 1.5e-5, so the intermediate image
  alone is off by up to 7.6e-6 and the result by a few 1e-5, however the sums are ordered.

``quantize=None`` (the default) is the C's arithmetic without its ``(Pixel)`` stores; ``quantize="truncate"``
adds them (exact grey levels, reliable in float64 only).

``convention="centered"`` is the modern one (Pillow's ``Image.resize``, ``jax.image.resize``):
pixel centres at half integers, ``c = (i + 1/2) / s - 1/2``, weights normalised to sum 1, taps outside
the image dropped (``boundary="zero"`` then renormalised). The pieces can be mixed through
``center=``, ``normalize=`` and ``boundary=``.

Filters (name, fzoom letter, support, filter.c function)
--------------------------------------------------------
``hermite`` (``h``, 1; the gem's default cubic ``2|t|^3 - 3|t|^2 + 1``), ``box`` (``b``, 0.5; value
1 on ``(-1/2, 1/2]``), ``triangle`` (``t``, 1), ``bell`` (``q``, 1.5; box*box*box), ``bspline``
(``B``, 2; the cubic B-spline), ``lanczos3`` (``l``, 3; ``sinc(t) sinc(t/3)``) and ``mitchell``
(``m``, 2; Mitchell-Netravali with parameters ``B``, ``C``, default 1/3, 1/3). The words (any case,
``-``/``_`` ignored), filter.c's function names (``box_filter``, ``B_spline_filter``, ``filter`` for the
default) and the fzoom letters are accepted (letters are case sensitive: ``b`` box, ``B`` B-spline).

Boundaries
----------
``"gem"``: the C's mirror. The C applies it once, so when the filter reaches more than an image width
outside (support larger than the image) its index is still out of range and ``filter.c`` reads outside
its row buffer (undefined behaviour). We apply the same two reflections until the index is inside,
which is the periodic extension with period ``2n - 1``; wherever the C's single reflection is in range
the two agree. ``"mirror"`` (whole-sample, scipy's ``mirror``, period ``2n - 2``), ``"reflect"``
(half-sample, scipy's ``reflect``, period ``2n``), ``"edge"`` (clamp) and ``"zero"`` (taps outside get
weight 0) are also available.

Quantisation
------------
``quantize=None`` keeps floats (no clamping); ``"truncate"`` stores each pass through the C's
``(Pixel)CLAMP(v, 0, 255)`` (clamp, then truncate toward zero); ``"round"`` is Ray Gardener's
``filter_rcg.c``: round half away from zero, clamp, and an output whose contributing pixels are all
equal is set to that pixel value (the "constant region" fix). Quantised results are exact only in
float64 (truncation turns a last-bit difference into a whole grey level).

Differentiability: everything is differentiable in the image, and for ``mitchell`` in ``B`` and ``C``
(the weights are linear in them; normalisation makes the centred result rational in them). The tap
positions are static (they depend only on the sizes), so the functions jit for fixed shapes, and
batch dimensions may lead the image's ``(H, W)``.

References: Schumacher (1992) GG III, I.2, pp. 8-16 and its C code ``filter.c``; Mitchell & Netravali
(1988), "Reconstruction filters in computer graphics"; Gardener (1999), ``filter_rcg.c``.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, is_concrete

__all__ = [
    "FILTERS",
    "FZOOM_LETTERS",
    "SUPPORT",
    "BOUNDARIES",
    "filter_name",
    "kernel",
    "contributions",
    "weight_matrix",
    "resample",
    "zoom",
]

FILTERS = ("hermite", "box", "triangle", "bell", "bspline", "lanczos3", "mitchell")
"""The gem's filters, by name (``filter.c``'s functions ``filter``, ``box_filter``, ...)."""

FZOOM_LETTERS = {"h": "hermite", "b": "box", "t": "triangle", "q": "bell", "B": "bspline", "l": "lanczos3", "m": "mitchell"}
"""fzoom's ``-f`` option letters and the filters they select."""

SUPPORT = {"hermite": 1.0, "box": 0.5, "triangle": 1.0, "bell": 1.5, "bspline": 2.0, "lanczos3": 3.0, "mitchell": 2.0}
"""Half-widths of the filters, as ``filter.c`` defines them (``*_support``)."""

BOUNDARIES = ("gem", "mirror", "reflect", "edge", "zero")
CONVENTIONS = {"gem": ("gem", False, "gem"), "centered": ("half", True, "zero")}
QUANTIZE = (None, "truncate", "round")


def filter_name(name: str) -> str:
    """The canonical filter name for a word or an fzoom letter (``ValueError`` if unknown)."""
    if not isinstance(name, str):
        raise ValueError(f"filter must be a name or an fzoom letter, got {name!r}")
    if name in FZOOM_LETTERS:
        return FZOOM_LETTERS[name]
    low = name.lower().replace("-", "").replace("_", "")
    if low.endswith("filter") and low != "filter":  # filter.c's function names: box_filter, B_spline_filter, ...
        low = low[: -len("filter")]
    low = {"bartlett": "triangle", "cubic": "hermite", "filter": "hermite", "default": "hermite", "bsplinecubic": "bspline",
           "cubicbspline": "bspline", "lanczos": "lanczos3", "bilinear": "triangle", "linear": "triangle",
           "quadratic": "bell", "mitchellnetravali": "mitchell"}.get(low, low)
    if low not in SUPPORT:
        raise ValueError(f"unknown filter {name!r}: expected one of {FILTERS} or an fzoom letter {tuple(FZOOM_LETTERS)}")
    return low


# ---------------------------------------------------------------------------------------------------------------
# The filters. `_np_filter` evaluates them in float64 NumPy with the C's formulas (used for the contributor
# lists); `kernel` is the JAX version (plots, gradients in t). Mitchell is split as m0 + B mB + C mC.
# ---------------------------------------------------------------------------------------------------------------


def _mitchell_parts(t, xp=np):
    """The three parts of the Mitchell-Netravali cubic: k(t; B, C) = m0(t) + B mB(t) + C mC(t)."""
    a = xp.abs(t)
    a2, a3 = a * a, a * a * a
    inner, outer = a < 1.0, (a >= 1.0) & (a < 2.0)
    zero = xp.zeros_like(a)
    m0 = xp.where(inner, (12.0 * a3 - 18.0 * a2 + 6.0) / 6.0, zero)
    mb = xp.where(inner, (-9.0 * a3 + 12.0 * a2 - 2.0) / 6.0, xp.where(outer, (-a3 + 6.0 * a2 - 12.0 * a + 8.0) / 6.0, zero))
    mc = xp.where(inner, (-6.0 * a3 + 6.0 * a2) / 6.0, xp.where(outer, (-6.0 * a3 + 30.0 * a2 - 48.0 * a + 24.0) / 6.0, zero))
    return m0, mb, mc


def _np_filter(name: str, t: np.ndarray) -> np.ndarray:
    """float64 values of the fixed filters, with the arithmetic of ``filter.c``."""
    t = np.asarray(t, np.float64)
    a = np.abs(t)
    with np.errstate(invalid="ignore", divide="ignore"):
        if name == "hermite":
            return np.where(a < 1.0, (2.0 * a - 3.0) * a * a + 1.0, 0.0)
        if name == "box":
            return np.where((t > -0.5) & (t <= 0.5), 1.0, 0.0)
        if name == "triangle":
            return np.where(a < 1.0, 1.0 - a, 0.0)
        if name == "bell":
            u = a - 1.5
            return np.where(a < 0.5, 0.75 - a * a, np.where(a < 1.5, 0.5 * (u * u), 0.0))
        if name == "bspline":
            tt, u = a * a, 2 - a
            return np.where(a < 1, 0.5 * tt * a - tt + 2.0 / 3.0, np.where(a < 2, (1.0 / 6.0) * (u * u * u), 0.0))
        if name == "lanczos3":

            def sinc(x):
                x = x * np.pi
                return np.where(x != 0, np.sin(x) / np.where(x != 0, x, 1.0), 1.0)

            return np.where(a < 3.0, sinc(a) * sinc(a / 3.0), 0.0)
    raise ValueError(name)  # pragma: no cover


def kernel(name: str, t, B=1.0 / 3.0, C=1.0 / 3.0) -> jax.Array:
    """The filter ``name`` evaluated at offsets ``t`` (any shape), in JAX.

    Parameters
    ----------
    name : str
        A filter name or fzoom letter (see :data:`FILTERS`, :data:`FZOOM_LETTERS`).
    t : array_like
        Offsets in source pixels.
    B, C : float or array
        Mitchell-Netravali parameters (``mitchell`` only; differentiable).

    Returns
    -------
    jax.Array, the shape of ``t``. The box is 1 on ``(-1/2, 1/2]``, as in the C.
    """
    name = filter_name(name)
    t = as_float(t, "t")
    if name == "mitchell":
        return _kernel_jit(name, t, jnp.asarray(B, t.dtype), jnp.asarray(C, t.dtype))
    return _kernel_jit(name, t, None, None)


@functools.partial(jax.jit, static_argnums=0)
def _kernel_jit(name, t, B, C):
    """One compiled kernel per (filter, shape, dtype): eager evaluation compiled every jnp operation apart."""
    a = jnp.abs(t)
    if name == "hermite":
        return jnp.where(a < 1, (2 * a - 3) * a * a + 1, 0.0)
    if name == "box":
        return jnp.where((t > -0.5) & (t <= 0.5), 1.0, 0.0).astype(t.dtype)
    if name == "triangle":
        return jnp.where(a < 1, 1 - a, 0.0)
    if name == "bell":
        return jnp.where(a < 0.5, 0.75 - a * a, jnp.where(a < 1.5, 0.5 * (a - 1.5) ** 2, 0.0))
    if name == "bspline":
        return jnp.where(a < 1, 0.5 * a**3 - a * a + 2 / 3, jnp.where(a < 2, (2 - a) ** 3 / 6, 0.0))
    if name == "lanczos3":
        return jnp.where(a < 3, jnp.sinc(t) * jnp.sinc(t / 3), 0.0)
    m0, mb, mc = _mitchell_parts(t, jnp)
    return m0 + B * mb + C * mc


# ---------------------------------------------------------------------------------------------------------------
# Contributor lists.
# ---------------------------------------------------------------------------------------------------------------


def _fold(j: np.ndarray, n: int, boundary: str) -> np.ndarray:
    """Source indices for (possibly out-of-range) taps ``j`` under a boundary rule."""
    if boundary == "gem":  # j<0 -> -j ; j>=n -> 2n-1-j ; repeated: period 2n-1
        p = 2 * n - 1
        m = np.mod(j, p)
        return np.where(m < n, m, p - m)
    if boundary == "mirror":  # whole-sample symmetric: -j, 2n-2-j
        if n == 1:
            return np.zeros_like(j)
        p = 2 * n - 2
        m = np.mod(j, p)
        return np.where(m < n, m, p - m)
    if boundary == "reflect":  # half-sample symmetric: -1-j, 2n-1-j
        p = 2 * n
        m = np.mod(j, p)
        return np.where(m < n, m, p - 1 - m)
    return np.clip(j, 0, n - 1)  # edge, zero


@functools.lru_cache(maxsize=256)
def _taps(n_src: int, n_dst: int, support: float, center: str):
    """Tap positions (float64, exactly as filter.c computes them): taps j, arguments t, validity, fscale."""
    scale = float(n_dst) / float(n_src)
    if scale < 1.0:
        width, fscale = support / scale, 1.0 / scale
    else:
        width, fscale = support, 1.0
    i = np.arange(n_dst, dtype=np.float64)
    c = i / scale if center == "gem" else (i + 0.5) / scale - 0.5
    left, right = np.ceil(c - width), np.floor(c + width)
    k = int(np.max(right - left)) + 1
    j = left[:, None] + np.arange(k)[None, :]
    valid = j <= right[:, None]
    t = (c[:, None] - j) / fscale  # the C: weight = center - j; filter(weight / fscale) / fscale
    return j.astype(np.int64), t, valid, fscale


def _check_sizes(n_src, n_dst):
    for name, n in (("n_src", n_src), ("n_dst", n_dst)):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"{name} must be a positive integer, got {n!r}")


def _resolve(convention, center, normalize, boundary):
    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {tuple(CONVENTIONS)}, got {convention!r}")
    c0, n0, b0 = CONVENTIONS[convention]
    center = c0 if center is None else center
    normalize = n0 if normalize is None else bool(normalize)
    boundary = b0 if boundary is None else boundary
    if center not in ("gem", "half"):
        raise ValueError(f"center must be 'gem' (c = i/s) or 'half' (c = (i + 1/2)/s - 1/2), got {center!r}")
    if boundary not in BOUNDARIES:
        raise ValueError(f"boundary must be one of {BOUNDARIES}, got {boundary!r}")
    return center, normalize, boundary


def _params(name, B, C):
    if name != "mitchell":
        if B is not None or C is not None:
            raise ValueError(f"B and C are parameters of the mitchell filter, not of {name!r}")
        return None
    B, C = (1.0 / 3.0 if B is None else B), (1.0 / 3.0 if C is None else C)
    for label, v in (("B", B), ("C", C)):
        if np.ndim(v) != 0:
            raise ValueError(f"{label} must be a scalar, got shape {np.shape(v)}")
        if is_concrete(v) and not np.isfinite(float(v)):
            raise ValueError(f"{label} must be finite, got {v!r}")
    return B, C


def _np_mitchell(t, B, C):
    """filter.c's Mitchell_filter with its operation order, for concrete B and C (float64)."""
    tt = t * t
    a = np.abs(t)
    inner = ((12.0 - 9.0 * B - 6.0 * C) * (a * tt) + (-18.0 + 12.0 * B + 6.0 * C) * tt + (6.0 - 2 * B)) / 6.0
    outer = ((-1.0 * B - 6.0 * C) * (a * tt) + (6.0 * B + 30.0 * C) * tt + (-12.0 * B - 48.0 * C) * a + (8.0 * B + 24 * C)) / 6.0
    return np.where(a < 1.0, inner, np.where(a < 2.0, outer, 0.0))


def _contrib(n_src, n_dst, name, center, normalize, boundary, params, dtype):
    """(idx, w): idx (n_dst, K) int32 NumPy; w (n_dst, K) float64 NumPy when every parameter is concrete,
    else a JAX array of ``dtype`` (traced Mitchell B, C). Pads have weight 0 and repeat the first index."""
    j, t, valid, fscale = _taps(n_src, n_dst, SUPPORT[name], center)
    idx = _fold(j, n_src, boundary)
    inside = valid & (j >= 0) & (j < n_src) if boundary == "zero" else valid
    idx = np.where(valid, idx, idx[:, :1]).astype(np.int32)  # pads repeat the first tap (harmless for "round")
    if params is None or is_concrete(*params):
        f = _np_filter(name, t) if params is None else _np_mitchell(t, float(params[0]), float(params[1]))
        w = np.where(inside, f / fscale, 0.0)
        return idx, (w / np.sum(w, axis=1, keepdims=True) if normalize else w)
    parts = [jnp.asarray(np.where(inside, p / fscale, 0.0), dtype) for p in _mitchell_parts(t)]
    w = parts[0] + jnp.asarray(params[0], dtype) * parts[1] + jnp.asarray(params[1], dtype) * parts[2]
    return idx, (w / jnp.sum(w, axis=1, keepdims=True) if normalize else w)


def contributions(
    n_src: int,
    n_dst: int,
    filter: str = "hermite",
    *,
    convention: str = "gem",
    center: str | None = None,
    normalize: bool | None = None,
    boundary: str | None = None,
    B=None,
    C=None,
    dtype=None,
):
    """The contributor lists of one axis: for each destination pixel, its source indices and weights.

    Parameters
    ----------
    n_src, n_dst : int
        Source and destination sizes of the axis (positive).
    filter : str
        Filter name or fzoom letter.
    convention : {"gem", "centered"}
        Presets for ``center``, ``normalize`` and ``boundary`` (see the module docstring).
    center : {"gem", "half"}, optional
        ``"gem"``: ``c = i / s``; ``"half"``: ``c = (i + 1/2) / s - 1/2``.
    normalize : bool, optional
        Divide each list's weights by their sum.
    boundary : {"gem", "mirror", "reflect", "edge", "zero"}, optional
    B, C : float or array, optional
        Mitchell-Netravali parameters (``mitchell`` only, default 1/3 each).
    dtype : optional
        Dtype of the weights (default: JAX's default float).

    Returns
    -------
    idx : numpy.ndarray, int32, shape (n_dst, K)
        Source indices, already folded into ``[0, n_src)``.
    w : jax.Array, shape (n_dst, K)
        Weights; ``K`` is the longest list, shorter ones are padded with weight 0.
        In the gem's convention ``w[i]`` are exactly ``filter.c``'s ``contrib[i].p[k].weight``.
    """
    _check_sizes(n_src, n_dst)
    name = filter_name(filter)
    center, normalize, boundary = _resolve(convention, center, normalize, boundary)
    dtype = jnp.result_type(float) if dtype is None else dtype
    idx, w = _contrib(n_src, n_dst, name, center, normalize, boundary, _params(name, B, C), dtype)
    return idx, jnp.asarray(w, dtype)


def weight_matrix(n_src: int, n_dst: int, filter: str = "hermite", **kwargs) -> jax.Array:
    """The dense ``(n_dst, n_src)`` matrix ``W`` of one axis (``dst = W @ src``); arguments as :func:`contributions`."""
    idx, w = contributions(n_src, n_dst, filter, **kwargs)
    rows = np.broadcast_to(np.arange(n_dst)[:, None], idx.shape)
    return jnp.zeros((n_dst, n_src), w.dtype).at[rows, idx].add(w)


# ---------------------------------------------------------------------------------------------------------------
# Applying the lists.
# ---------------------------------------------------------------------------------------------------------------


def _round_half_away(v):
    return jnp.where(v < 0, -jnp.floor(-v + 0.5), jnp.floor(v + 0.5))


def _apply_last(x, idx, w, quantize, n_src):
    """Weighted sums along the last axis (``n_src`` long) with the lists ``idx``, ``w``.

    Quantised passes accumulate the taps left to right from 0, in the C's order, with every product
    rounded before it is added (an optimisation barrier keeps XLA from fusing them into FMAs): truncation
    would turn a differently rounded sum into another grey level. Float passes use a dense matrix product
    for axes up to 2M weights and a gather-and-sum above (the same values up to rounding)."""
    n_dst = idx.shape[0]
    if quantize is not None:
        return _quantized_pass(x, jnp.asarray(idx), jnp.asarray(w, x.dtype), quantize)
    if n_dst * n_src <= _DENSE_LIMIT:
        rows = np.broadcast_to(np.arange(n_dst)[:, None], idx.shape)
        if isinstance(w, np.ndarray):
            mat = np.zeros((n_dst, n_src))
            np.add.at(mat, (rows, idx), w)
            mat = jnp.asarray(mat.T, x.dtype)
        else:
            mat = jnp.zeros((n_dst, n_src), w.dtype).at[rows, idx].add(w).T
        return jnp.matmul(x, mat, precision=jax.lax.Precision.HIGHEST)
    return jnp.sum(x[..., idx] * jnp.asarray(w, x.dtype), axis=-1)


_DENSE_LIMIT = 2**21  # dense matrix up to 2M entries (8 MB in float32): XLA:CPU matmul beats its gather by ~10x


@jax.jit
def _products(x, idx, w):
    return x[..., idx] * w  # (..., n_dst, K)


@functools.partial(jax.jit, static_argnums=3)
def _accumulate(prods, x, idx, quantize):
    acc = jnp.zeros(prods.shape[:-1], prods.dtype)
    for k in range(prods.shape[-1]):
        acc = acc + prods[..., k]
    if quantize == "truncate":
        return jnp.floor(jnp.clip(acc, 0.0, 255.0))
    first = x[..., idx[:, 0]]
    same = jnp.all(x[..., idx] == first[..., None], axis=-1)
    return jnp.clip(jnp.where(same, first, _round_half_away(acc)), 0.0, 255.0)


def _quantized_pass(x, idx, w, quantize):
    """A quantised pass with the C's arithmetic: every product rounded on its own (the products are computed
    by a separate compiled call, so XLA cannot contract them into FMAs with the sums), then summed left to
    right from 0. Under an enclosing ``jit`` the two calls are inlined and may be contracted again."""
    return _accumulate(_products(x, idx, w), x, idx, quantize)


def _check_common(filter, convention, center, normalize, boundary, quantize, B, C):
    name = filter_name(filter)
    resolved = _resolve(convention, center, normalize, boundary)
    if quantize not in QUANTIZE:
        raise ValueError(f"quantize must be None, 'truncate' or 'round', got {quantize!r}")
    params = _params(name, B, C)
    return name, resolved, params


def _image(image, name="image"):
    arr = as_float(image, name)
    if is_concrete(arr) and arr.size and not np.all(np.isfinite(np.asarray(arr))):
        raise ValueError(f"{name} must be finite in {arr.dtype} (NaN, inf, or a value too large for the dtype)")
    return arr


def resample(
    x,
    n_dst: int,
    axis: int = -1,
    filter: str = "hermite",
    *,
    convention: str = "gem",
    center: str | None = None,
    normalize: bool | None = None,
    boundary: str | None = None,
    quantize: str | None = None,
    B=None,
    C=None,
) -> jax.Array:
    """Rescale ``x`` along one axis to ``n_dst`` samples (one pass of the gem's zoom).

    Parameters
    ----------
    x : array_like, any shape
        The signal; integer inputs are converted to the default float.
    n_dst : int
        Output length along ``axis``.
    axis : int
        The axis to rescale.
    filter, convention, center, normalize, boundary, B, C
        As in :func:`contributions`.
    quantize : {None, "truncate", "round"}
        Quantise the pass's result to 0..255 (see the module docstring).

    Returns
    -------
    jax.Array, the shape of ``x`` with ``n_dst`` along ``axis``.
    """
    x = _image(x, "x")
    if x.ndim == 0:
        raise ValueError("x must have at least one axis")
    name, (center, normalize, boundary), params = _check_common(filter, convention, center, normalize, boundary, quantize, B, C)
    if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)) or not -x.ndim <= axis < x.ndim:
        raise ValueError(f"axis must be an integer in [-{x.ndim}, {x.ndim}), got {axis!r}")
    axis = int(axis) % x.ndim
    _check_sizes(int(x.shape[axis]), n_dst)
    return _resample_core(x, params, n_dst, axis, name, center, normalize, boundary, quantize)


def _resample_core(x, params, n_dst, axis, name, center, normalize, boundary, quantize):
    idx, w = _contrib(int(x.shape[axis]), n_dst, name, center, normalize, boundary, params, x.dtype)
    y = _apply_last(jnp.moveaxis(x, axis, -1), idx, w, quantize, int(x.shape[axis]))
    return jnp.moveaxis(y, -1, axis)


def zoom(
    image,
    shape: tuple[int, int],
    filter: str = "hermite",
    *,
    convention: str = "gem",
    center: str | None = None,
    normalize: bool | None = None,
    boundary: str | None = None,
    quantize: str | None = None,
    B=None,
    C=None,
) -> jax.Array:
    """Rescale an image to ``shape = (height, width)``: rows first, then columns (``filter.c``'s ``zoom``).

    Parameters
    ----------
    image : array_like, shape (..., H, W)
        Greyscale image(s), leading batch axes allowed (for colour, move the channel axis first). Values are
        used as they are (0..255 to compare with fzoom, any range otherwise).
    shape : (int, int)
        Output height and width (positive).
    filter : str
        ``hermite`` (the gem's default), ``box``, ``triangle``, ``bell``, ``bspline``, ``lanczos3``, ``mitchell``
        or an fzoom letter ``h b t q B l m``.
    convention : {"gem", "centered"}
        ``"gem"``: centre ``i/s``, unnormalised weights, the C's mirror, as ``filter.c``;
        ``"centered"``: half-pixel centres, normalised weights, taps outside dropped (Pillow, ``jax.image``).
    center, normalize, boundary : optional
        Override the convention's pieces (see :func:`contributions`).
    quantize : {None, "truncate", "round"}
        ``None``: floats, no clamping. ``"truncate"``: each pass through ``(Pixel)CLAMP(v, 0, 255)`` as
        ``filter.c``; ``"round"``: as ``filter_rcg.c``.
    B, C : float or array, optional
        Mitchell-Netravali parameters (``mitchell`` only, default 1/3; differentiable).

    Returns
    -------
    jax.Array, shape (..., height, width), the image's float dtype.

    Notes
    -----
    Precision: the weights are float64 on the host, cast to the image's dtype. To agree with ``filter.c``
    to 1e-6, enable x64 (float64 passes, about 1e-13) or use float32 data scaled to [0, 1] (about 2e-7);
    float32 on 0..255 data is within a few 1e-5 only (see the module docstring).

    Cost: ``H W' K_x + H' W' K_y`` multiply-adds, with ``K`` about ``2 support / min(s, 1) + 1`` taps per
    output pixel, against ``H' W' K_x K_y`` for the direct 2-D filter (GG III, I.2, p. 8). Under ``jit`` the
    sizes and options must be static; bad image values are not checked there: a NaN or inf pixel makes the
    whole output row and column it feeds NaN (the float passes are products with a dense banded matrix,
    whose zeros times inf are NaN). Outside ``jit`` non-finite values (also after the cast to float32)
    raise ``ValueError``.

    Example
    -------
    >>> ramp = np.tile(np.arange(0, 256, 32), (4, 1))
    >>> np.asarray(zoom(ramp, (4, 12), "t", quantize="truncate"))[0].astype(int).tolist()  # fzoom -x 12 -y 4 -f t
    [0, 21, 42, 64, 85, 106, 128, 149, 170, 192, 213, 224]
    >>> with jax.enable_x64(True):                          # the C's doubles, without the 8-bit stores
    ...     out = zoom(np.asarray(img, np.float64), (37, 53), "lanczos3")
    """
    image = _image(image)
    if image.ndim < 2:
        raise ValueError(f"image must have shape (..., H, W), got {tuple(image.shape)}")
    try:
        h, w = (int(v) for v in shape)
    except (TypeError, ValueError) as err:
        raise ValueError(f"shape must be (height, width), got {shape!r}") from err
    if any(not isinstance(v, (int, np.integer)) or isinstance(v, bool) for v in tuple(shape)):
        raise ValueError(f"shape must hold integers, got {shape!r}")
    name, (center, normalize, boundary), params = _check_common(filter, convention, center, normalize, boundary, quantize, B, C)
    _check_sizes(int(image.shape[-1]), w)
    _check_sizes(int(image.shape[-2]), h)
    return _zoom_core(image, params, (h, w), name, center, normalize, boundary, quantize)


def _zoom_core(image, params, shape, name, center, normalize, boundary, quantize):
    h, w = shape
    ix, wx = _contrib(int(image.shape[-1]), w, name, center, normalize, boundary, params, image.dtype)
    iy, wy = _contrib(int(image.shape[-2]), h, name, center, normalize, boundary, params, image.dtype)
    tmp = _apply_last(image, ix, wx, quantize, int(image.shape[-1]))  # rows: src -> tmp (W -> w)
    out = _apply_last(jnp.swapaxes(tmp, -1, -2), iy, wy, quantize, int(image.shape[-2]))  # columns: tmp -> dst
    return jnp.swapaxes(out, -1, -2)


def support_of(filter: str) -> float:
    """Half-width of a filter, as ``filter.c`` defines it."""
    return SUPPORT[filter_name(filter)]
