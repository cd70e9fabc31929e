"""Fast bitmap stretching (GG III, I.1, Möller): Bresenham's line stepper as a nearest-neighbour resampler.

A source line of ``n_src`` pixels is stretched onto a destination line of ``n_dst`` pixels by running
Bresenham's first-octant line stepper with the destination as the "x" axis and the source as the "y"
axis: every destination pixel reads one source pixel, and only integer additions and comparisons are
needed. With ``dx = n_dst - 1`` and ``dy = n_src - 1`` (the C code's lines include both end points) the
stepper reads, at destination pixel ``i``,

.. math::  s_i = \\left\\lfloor \\frac{i\\,dy}{dx} + \\frac12 \\right\\rfloor
           = \\left\\lfloor \\frac{2 i\\,dy + dx}{2\\,dx} \\right\\rfloor ,

the source pixel nearest to the evenly spaced position ``i dy / dx``, ties rounded up. End points map to
end points (``s_0 = 0``, ``s_dx = dy``).

This is **not** the pixel-centred nearest neighbour ``floor((i + 1/2) n_src / n_dst)`` of
``jax.image.resize(..., "nearest")``, Pillow's ``Image.NEAREST`` (which rounds some exact ties down) and
OpenCV's ``INTER_NEAREST_EXACT`` (16.16 fixed point: some ties down and, on long lines, some indices next to
ties one off), nor OpenCV's ``INTER_NEAREST`` (``floor(i n_src / n_dst)`` in floating point, some exact ties one
lower): the zoom factor here is ``(n_src - 1) / (n_dst - 1)``. When magnifying the
index differs from the pixel-centred one by at most 1; when minifying by a factor ``f`` it can differ by
about ``(f - 1) / 2``, because the pixel-centred rule skips the first ``floor(f / 2)`` and the last
``ceil(f / 2) - 1`` source pixels, while the stepper always reads both end pixels.

The book's C code loops forever when a destination line has one pixel (``dx = 0``: the error term never
decreases); here ``n_dst = 1`` reads the first source pixel.

Gradients: everything here is integer index arithmetic. The sizes are static Python integers and the
result is not differentiable in them; the resampled images are gathers, linear in the pixel values, so
``jax.grad`` with respect to the image works (each source pixel receives the sum of the cotangents of the
destination pixels that read it).

References: T. Möller, "Fast bitmap stretching", Graphics Gems III, pp. 4-7 (1992).
"""

from __future__ import annotations

import operator

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from gems import _validate

__all__ = [
    "stretch_indices",
    "bresenham_stretch_scan",
    "stretch_line",
    "rect_stretch",
    "span_stretch",
    "circle_half_widths",
    "circle_stretch",
]

_INT32_MAX = 2**31 - 1


def _size(n, name: str) -> int:
    """A static, positive Python integer (a line length in pixels)."""
    if isinstance(n, bool):
        raise ValueError(f"{name} must be a positive integer, got {n!r}")
    try:
        k = operator.index(n)
    except TypeError:
        raise ValueError(f"{name} must be a positive (static) Python integer, got {n!r}") from None
    if k < 1:
        raise ValueError(f"{name} must be a positive integer (a number of pixels), got {k}")
    return k


def _check_no_overflow(n_dst: int, n_src: int) -> None:
    """The traced closed form computes ``2 i dy + dx`` in int32."""
    if 2 * (n_dst - 1) * (n_src - 1) + n_dst > _INT32_MAX:
        raise ValueError(
            f"n_dst = {n_dst} and n_src = {n_src} are too large for 32-bit index arithmetic "
            f"(need 2 (n_dst - 1)(n_src - 1) + n_dst < 2**31)"
        )


def _check_scan_range(n_dst: int, n_src: int) -> None:
    """The error term of the scan lies in [-2 dx, 2 dy] and is held in int32."""
    if max(n_dst, n_src) > 2**29:
        raise ValueError(f"n_dst = {n_dst} and n_src = {n_src} must be at most 2**29 for the int32 error term")


def _check_index_range(n_src: int) -> None:
    """The indices are returned as int32."""
    if n_src - 1 > _INT32_MAX:
        raise ValueError(f"n_src = {n_src} is too large: source indices must fit in int32 (n_src <= 2**31)")


def _closed_form(i, dx, dy):
    """Round-half-up ``i dy / dx`` with int32 ops (``dx``, ``dy`` may be traced); ``dx == 0`` reads index 0."""
    safe = jnp.maximum(dx, 1)
    return jnp.where(dx > 0, (2 * i * dy + dx) // (2 * safe), 0).astype(jnp.int32)


def _closed_form_np(i, dx, dy):
    """The same in NumPy int64, for static sizes (computed once, at trace time)."""
    i, dx, dy = (np.asarray(a, np.int64) for a in (i, dx, dy))
    return np.where(dx > 0, (2 * i * dy + dx) // (2 * np.maximum(dx, 1)), 0)


def stretch_indices(n_dst: int, n_src: int, reverse: bool = False) -> jax.Array:
    """Source index read by each destination pixel: the stepper's closed form.

    Parameters
    ----------
    n_dst, n_src : int
        Lengths of the destination and source lines in pixels (static, >= 1). The lines include both end
        points, so the stepper's ``dx = n_dst - 1`` and ``dy = n_src - 1``.
    reverse : bool
        Walk the source from its last pixel to its first (the C code's ``y1 > y2``, ``sy = -1``).

    Returns
    -------
    int32 array, shape (n_dst,)
        ``s_i = floor((2 i dy + dx) / (2 dx))``, or ``dy - s_i`` when ``reverse``. Non-decreasing (non-increasing
        if reversed), ``s_0 = 0`` and ``s_{n_dst-1} = n_src - 1``. For ``n_dst = 1`` it is ``[0]``
        (``[n_src - 1]`` reversed), where the book's C code never returns.

    Raises
    ------
    ValueError
        If a size is not a positive integer, or ``n_src > 2**31`` (the indices would not fit in int32).

    Notes
    -----
    Equal to :func:`bresenham_stretch_scan` (the error-term loop) for every size; see the chapter I.1 for the
    derivation from the loop's invariant ``e_i = 2 (i dy - s_i dx) + 2 dy - dx`` (GG III, I.1, pp. 5-6).
    Reversing the source is not the same as reversing the output: at ties (``(2 i dy + dx) mod 2 dx = 0``)
    round-half-up breaks the mirror symmetry by one pixel.

    The sizes are static, so the indices are computed once in NumPy (64-bit integers, no overflow) and enter
    a jitted computation as a constant.
    """
    n_dst, n_src = _size(n_dst, "n_dst"), _size(n_src, "n_src")
    _check_index_range(n_src)
    dx, dy = n_dst - 1, n_src - 1
    s = _closed_form_np(np.arange(n_dst), dx, dy)
    return jnp.asarray(dy - s if reverse else s, jnp.int32)


def bresenham_stretch_scan(n_dst: int, n_src: int, reverse: bool = False) -> jax.Array:
    """Source index read by each destination pixel, by the gem's error-term loop (``lax.scan``).

    The literal stepper of GG III, I.1, p. 6 (with the C code's ``d <= dx``, so ``n_dst`` pixels): the carry is
    the source coordinate and the error term ``e``, started at ``2 dy - dx``; per destination pixel it emits
    the source coordinate, then ``while e >= 0: src += sy; e -= 2 dx`` (a ``lax.while_loop``), then
    ``e += 2 dy``. Only additions, subtractions and comparisons occur inside the loop.

    Parameters and return value as :func:`stretch_indices` (the two agree exactly). ``n_dst = 1`` is handled
    before the loop (the C code's loop never ends there: ``e`` stays ``2 dy >= 0``).
    """
    n_dst, n_src = _size(n_dst, "n_dst"), _size(n_src, "n_src")
    _check_scan_range(n_dst, n_src)
    dx, dy = n_dst - 1, n_src - 1
    if dx == 0:  # the guard the C code lacks
        return jnp.full((1,), dy if reverse else 0, jnp.int32)
    return _stepper(jnp.int32(dx), jnp.int32(dy), n_dst, reverse)


def _stepper(dx, dy, length: int, reverse: bool = False) -> jax.Array:
    """The error-term loop for ``length`` destination pixels; ``dx``, ``dy`` may be traced (tests vmap it).

    ``dx = 0`` emits the start pixel ``length`` times instead of looping forever.
    """
    dx, dy = jnp.asarray(dx, jnp.int32), jnp.asarray(dy, jnp.int32)
    start, step = (dy, -1) if reverse else (jnp.zeros_like(dy), 1)
    dx2, dy2 = dx << 1, dy << 1  # shifts, as in the C code
    moving = dx > 0

    def one_pixel(carry, _):
        src, e = carry

        def advance(state):
            s, err = state
            return s + step, err - dx2

        src_next, e = lax.while_loop(lambda state: (state[1] >= 0) & moving, advance, (src, e))
        return (src_next, e + dy2), src

    _, idx = lax.scan(one_pixel, (start, (dy << 1) - dx), None, length=length)
    return idx


def stretch_line(src_row, n_dst: int, reverse: bool = False, axis: int = -1) -> jax.Array:
    """Stretch a line of pixels to ``n_dst`` pixels along ``axis`` (nearest neighbour, end points to end points).

    Parameters
    ----------
    src_row : array, shape (..., n_src, ...)
        Pixels of any dtype; ``axis`` is the line's axis, the other axes are carried along.
    n_dst : int
        Destination length (static, >= 1).
    reverse : bool
        Read the source backwards (mirror while stretching).
    axis : int
        The axis to stretch.

    Returns
    -------
    array, the shape of ``src_row`` with ``n_dst`` on ``axis``, same dtype
        ``take(src_row, stretch_indices(n_dst, n_src, reverse), axis)``.
    """
    src_row = jnp.asarray(src_row)
    if src_row.ndim == 0:
        raise ValueError("src_row must have at least one axis (a line of pixels), got a scalar")
    ax = axis % src_row.ndim if -src_row.ndim <= axis < src_row.ndim else None
    if ax is None:
        raise ValueError(f"axis {axis} is out of range for an array of shape {src_row.shape}")
    n_src = src_row.shape[ax]
    if n_src == 0:
        raise ValueError(f"the source line is empty (shape {src_row.shape}, axis {axis})")
    return jnp.take(src_row, stretch_indices(n_dst, n_src, reverse), axis=ax)


def _check_image(img, name: str = "img") -> jax.Array:
    img = jnp.asarray(img)
    if img.ndim < 2:
        raise ValueError(f"{name} must have shape (H, W) or (H, W, ...), got {img.shape}")
    if img.shape[0] == 0 or img.shape[1] == 0:
        raise ValueError(f"{name} is empty: shape {img.shape}")
    return img


def rect_stretch(img, out_hw: tuple[int, int], reverse: tuple[bool, bool] = (False, False)) -> jax.Array:
    """Stretch a whole image to ``out_hw`` (the C code's ``RectStretch``), separably.

    Parameters
    ----------
    img : array, shape (H, W) or (H, W, C...)
        Rows first, columns second; trailing axes (channels) are carried along. Any dtype. For a batch use
        ``jax.vmap``.
    out_hw : (int, int)
        Destination height and width (static, >= 1).
    reverse : (bool, bool)
        Flip rows and/or columns while stretching (the C code's reversed rectangle corners).

    Raises
    ------
    ValueError
        If ``img`` has fewer than two axes or is empty, ``out_hw`` is not a pair of positive integers, or
        ``reverse`` is not a pair of booleans.

    Returns
    -------
    array, shape (out_h, out_w, C...), dtype of ``img``
        ``out[i, j] = img[r_i, c_j]`` with ``r = stretch_indices(out_h, H)``, ``c = stretch_indices(out_w, W)``.

    Notes
    -----
    The C code runs the stepper over destination rows and calls ``Stretch`` for each; the result is the
    same outer product of index maps, done here as two gathers. It hangs when the destination has one row or
    one column; this version does not.
    """
    img = _check_image(img)
    if not isinstance(out_hw, (tuple, list)) or len(out_hw) != 2:
        raise ValueError(f"out_hw must be a pair (height, width), got {out_hw!r}")
    if not isinstance(reverse, (tuple, list)) or len(reverse) != 2 or not all(isinstance(f, (bool, np.bool_)) for f in reverse):
        raise ValueError(f"reverse must be a pair of booleans (rows, columns), got {reverse!r}")
    out_h, out_w = _size(out_hw[0], "out_hw[0]"), _size(out_hw[1], "out_hw[1]")
    rows = stretch_indices(out_h, img.shape[0], bool(reverse[0]))
    cols = stretch_indices(out_w, img.shape[1], bool(reverse[1]))
    return jnp.take(jnp.take(img, rows, axis=0), cols, axis=1)


def span_stretch(img, left, right, out_w: int):
    """Stretch each row ``k`` of ``img`` onto the destination span ``left[k] .. right[k]`` (inclusive).

    The building block of the gem's non-rectangular targets: circles (:func:`circle_stretch`), ellipses,
    trapezia (GG III, I.1, p. 7). Row ``k`` of the output gets its whole source row ``img[k]`` stretched onto
    ``right[k] - left[k] + 1`` pixels with the same stepper.

    Parameters
    ----------
    img : array, shape (H, W) or (H, W, C...)
        Source rows.
    left, right : int arrays, shape (H,)
        First and last destination column of each row (may be traced). A row with ``right < left`` is empty.
    out_w : int
        Width of the destination image (static).

    Returns
    -------
    out : array, shape (H, out_w, C...), dtype of ``img``
        The stretched rows; zero outside the spans.
    mask : bool array, shape (H, out_w)
        True on the spans (clipped to ``0 .. out_w - 1``).

    Raises
    ------
    ValueError
        Outside ``jit``: bad shapes, non-integer or boolean span ends, ends outside the int32 range, or a span so
        long that ``2 (right - left)(W - 1)`` overflows int32. Under ``jit`` only shapes and dtypes are checked.

    Notes
    -----
    Under ``jit`` the span ends are not checked; spans reaching outside ``0 .. out_w - 1`` are clipped (the
    pixels outside are dropped, the stretch itself is that of the full span). The indices are computed in int32:
    outside ``jit`` ``2 (out_w - 1)(W - 1) + out_w < 2**31`` is checked, and a span longer than ``out_w`` must
    keep ``2 (right - left)(W - 1) < 2**31`` as well (it would wrap around otherwise).
    """
    img = _check_image(img)
    out_w = _size(out_w, "out_w")
    h, w = img.shape[:2]
    ends = []
    for name, a in (("left", left), ("right", right)):
        if not isinstance(a, jax.Array):
            a = np.asarray(a)  # host values keep their 64 bits until they are checked
        if a.shape != (h,):
            raise ValueError(f"{name} must have shape ({h},), one entry per row of img, got {a.shape}")
        if a.dtype == bool:
            raise ValueError(f"{name} must hold integer column numbers, got booleans")
        _validate.check_integer(a, name)
        if _validate.is_concrete(a):
            v = np.asarray(a)
            if v.size and (np.min(v) < -_INT32_MAX or np.max(v) > _INT32_MAX):
                raise ValueError(f"{name} must fit in 32-bit integers, got values in [{np.min(v)}, {np.max(v)}]")
        ends.append(a)
    left, right = ends
    _check_no_overflow(out_w, w)
    if _validate.is_concrete(left, right):
        _check_no_overflow(int(np.max(np.asarray(right, np.int64) - np.asarray(left, np.int64))) + 1, w)
    left, right = jnp.asarray(left).astype(jnp.int32), jnp.asarray(right).astype(jnp.int32)
    j = jnp.arange(out_w, dtype=jnp.int32)[None, :]
    dx = (right - left)[:, None]
    mask = (j >= left[:, None]) & (j <= right[:, None])
    i = jnp.clip(j - left[:, None], 0, jnp.maximum(dx, 0))
    cols = _closed_form(i, jnp.maximum(dx, 0), w - 1)  # (H, out_w)
    out = jnp.take_along_axis(img, cols.reshape(cols.shape + (1,) * (img.ndim - 2)), axis=1)
    zero = jnp.zeros((), img.dtype)
    return jnp.where(mask.reshape(mask.shape + (1,) * (img.ndim - 2)), out, zero), mask


def circle_half_widths(r: int) -> jax.Array:
    """Half-widths of the horizontal chords of the midpoint (Bresenham) circle of radius ``r``.

    The circle algorithm of the C code's ``CircleStretch``: ``p = 3 - 2r``, ``x = 0``, ``y = r``; while
    ``x < y``: chord rows ``+-x`` get half-width ``y``; if ``p < 0`` then ``p += 4x + 6``, else rows ``+-y`` get
    half-width ``x``, ``p += 4(x - y) + 10`` and ``y -= 1``; then ``x += 1``; finally, if ``x == y``, rows ``+-y``
    get half-width ``x``. ``r`` is static, so the loop (about ``0.71 r`` steps of integer additions) runs once,
    on the host, and the result is a constant of the traced computation.

    Parameters
    ----------
    r : int
        Radius in pixels (static, >= 0).

    Returns
    -------
    int32 array, shape (r + 1,)
        ``h[d]`` is the half-width of the chord at vertical offset ``+-d``: the row spans ``xc - h[d] .. xc + h[d]``.
        ``h[0] = r``, non-increasing; every row ``0 .. r`` gets exactly one chord.
    """
    return jnp.asarray(_half_widths_np(_radius(r)), jnp.int32)


def _radius(r) -> int:
    if isinstance(r, bool):
        raise ValueError(f"r must be a non-negative integer, got {r!r}")
    try:
        r = operator.index(r)
    except TypeError:
        raise ValueError(f"r must be a non-negative (static) Python integer, got {r!r}") from None
    if r < 0:
        raise ValueError(f"r must be a non-negative integer, got {r}")
    return r


def _half_widths_np(r: int) -> np.ndarray:
    hw = np.full(r + 1, -1, np.int64)
    p, x, y = 3 - 2 * r, 0, r
    while x < y:
        hw[x] = y
        if p < 0:
            p += 4 * x + 6
        else:
            hw[y] = x
            p += 4 * (x - y) + 10
            y -= 1
        x += 1
    if x == y:
        hw[y] = x
    return hw


def circle_stretch(img, r: int):
    """Wrap an image onto a filled midpoint circle of radius ``r`` (the C code's ``CircleStretch``, repaired).

    Source row ``k`` (``0 <= k <= 2r``) is stretched, end points to end points, onto the chord of destination
    row ``k`` of the circle centred at ``(r, r)``.

    Parameters
    ----------
    img : array, shape (2r + 1, W) or (2r + 1, W, C...)
        The source rectangle. The circle has ``2r + 1`` rows, so it needs ``2r + 1`` source rows (the C code
        documents ``2r`` and reads one more); to wrap an image of another height, ``rect_stretch`` it first.
    r : int
        Radius in pixels (static, >= 0). ``r = 0`` gives one pixel (the C code never returns for r = 0 or 1).

    Returns
    -------
    out : array, shape (2r + 1, 2r + 1, C...), dtype of ``img``
        The circle, zero outside it.
    mask : bool array, shape (2r + 1, 2r + 1)
        The circle's pixels.
    """
    img = _check_image(img)
    r = _radius(r)
    if img.shape[0] != 2 * r + 1:
        raise ValueError(
            f"img must have 2r + 1 = {2 * r + 1} rows for radius {r}, got {img.shape[0]} "
            "(rect_stretch it to that height first)"
        )
    hw = _half_widths_np(r)
    half = np.concatenate([hw[:0:-1], hw])[:, None]  # rows -r .. r
    j = np.arange(2 * r + 1)[None, :]
    mask = np.abs(j - r) <= half
    cols = _closed_form_np(np.clip(j - (r - half), 0, 2 * half), 2 * half, img.shape[1] - 1)
    extra = (1,) * (img.ndim - 2)
    out = jnp.take_along_axis(img, jnp.asarray(cols.reshape(cols.shape + extra), jnp.int32), axis=1)
    return jnp.where(jnp.asarray(mask.reshape(mask.shape + extra)), out, jnp.zeros((), img.dtype)), jnp.asarray(mask)
