"""The outline of a union of filled regions by raster fill and one erosion pass (GG III, I.9, Furman, pp. 39-42).

Furman's boundary generator draws every region *filled* into one frame (overlaps simply overwrite), then keeps
only the filled pixels that have a pixel outside the union among their four edge neighbours:

    B = F & ~(F[x-1] & F[x+1] & F[y-1] & F[y+1])

What remains is the envelope of the union, for circles a chain of arcs, the "scallops". In the gem's span filling
the cost is the total filled area (overlaps written again) plus one pass over the frame, where intersecting arcs
analytically compares every circle with every other one (``O(n^2)``). This module's :func:`fill_circles` trades
that for vectorisation: one predicate per circle over the whole frame, ``O(n H W)`` work in one fused pass.

Frames are indexed ``frame[y, x]`` (row ``y``, column ``x``), as the book's ``frame[y * 64 + x]``; circles are given
by integer centres ``(x, y)`` and radii.

Functions

* :func:`midpoint_half_widths` -- the span half-width of each row of a circle drawn by the gem's midpoint
  algorithm with second-order differences (``d = 1 - r``, ``dE = 3``, ``dSE = 5 - 2r``), a ``lax.scan``.
* :func:`fill_circles` -- the union of filled circles, ``method="midpoint"`` (the gem's spans, correctly
  clipped) or ``"disk"`` (``(X - xc)^2 + (Y - yc)^2 <= r^2``); ``vmap`` over circles, ``any`` to combine.
* :func:`erode4_boundary` -- the erosion pass on a Boolean frame; ``border="open"`` (the frame's edge counts as
  filled, the book's code) or ``"closed"`` (as background: the envelope is closed where it is clipped).
* :func:`erode_frame` -- the same on a byte frame with a fill and an erosion value (each neighbour compared for
  equality, not the book's sum test).
* :func:`scallops` -- fill then erode.
* :func:`envelope_arcs` -- the exact arcs of the union's boundary (host-side, ``O(n^2)`` pair tests), the analytic
  method the gem compares against, and :func:`distance_to_envelope`.
* :func:`scallops_c` -- a plain-Python model of the book's ``scallops8.c`` with its three defects (inverted x
  clipping in ``raster_fill``, a one-byte overflow in ``erode``, ``val4`` wrapping in an ``unsigned char``).

All raster functions are integer/Boolean-exact and jit-able; gradients do not apply (the outputs are masks:
a discrete, topological computation).

References: Furman (1992), "A fast boundary generator for composited regions", GG III, I.9, pp. 39-42, and its
``scallops8.c``; Foley, van Dam, Feiner & Hughes (1990), the midpoint circle algorithm.
"""

from __future__ import annotations

import math
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import is_concrete

__all__ = [
    "midpoint_half_widths",
    "fill_circles",
    "erode4_boundary",
    "erode_frame",
    "scallops",
    "envelope_arcs",
    "distance_to_envelope",
    "fill_circle_c",
    "erode_c",
    "scallops_c",
]


# --------------------------------------------------------------------------------------------
# checks


def _shape(shape) -> tuple[int, int]:
    try:
        h, w = shape
    except (TypeError, ValueError) as err:
        raise ValueError(f"shape must be a pair (H, W) of positive ints, got {shape!r}") from err
    if not all(isinstance(s, (int, np.integer)) and not isinstance(s, bool) for s in (h, w)) or h < 1 or w < 1:
        raise ValueError(f"shape must be a pair (H, W) of positive ints, got {shape!r}")
    return int(h), int(w)


def _circles(centers, radii, integer: bool):
    c = jnp.asarray(centers)
    r = jnp.asarray(radii)
    if c.ndim != 2 or c.shape[1] != 2:
        raise ValueError(f"centers must have shape (n, 2) as (x, y), got {tuple(c.shape)}")
    if r.shape != (c.shape[0],):
        raise ValueError(f"radii must have shape ({c.shape[0]},) like centers, got {tuple(r.shape)}")
    if integer:
        for name, a in (("centers", c), ("radii", r)):
            if not jnp.issubdtype(a.dtype, jnp.integer):
                if is_concrete(a) and np.all(np.asarray(a) == np.round(np.asarray(a))):
                    continue
                raise ValueError(f"{name} must be integers for the midpoint fill, got dtype {a.dtype}")
        c, r = c.astype(jnp.int32), r.astype(jnp.int32)
    finite = lambda a: bool(np.all(np.isfinite(np.asarray(a))))  # noqa: E731
    if not integer and is_concrete(c, r) and not (finite(c) and finite(r)):
        raise ValueError("centers and radii must be finite (no NaN or inf)")
    if is_concrete(r) and r.size and np.asarray(r).min() < 0:
        raise ValueError(f"radii must be >= 0, got min {np.asarray(r).min()}")
    return c, r


def _border(border) -> bool:
    if border not in ("open", "closed"):
        raise ValueError(f"border must be 'open' (edge counts as filled, the book's code) or 'closed', got {border!r}")
    return border == "open"


# --------------------------------------------------------------------------------------------
# filling


def midpoint_half_widths(r, r_max: int) -> jax.Array:
    """Half-widths of the spans the gem's midpoint fill draws (GG III, I.9, p. 40), indexed by ``|row - yc|``.

    Parameters
    ----------
    r : int scalar
        The radius in pixels, ``0 <= r <= r_max``. May be traced (``jit``, ``vmap`` over radii).
    r_max : int
        Static bound on ``r``: the length of the table and of the ``lax.scan`` is ``r_max + 1``.

    Returns
    -------
    int32[r_max + 1]
        Entry ``k`` is the half-width ``w`` of the span on rows ``yc +- k`` (the span covers ``xc - w .. xc + w``),
        ``-1`` for ``k > r``.

    Notes
    -----
    The midpoint circle algorithm with second-order differences (Foley et al. 1990), as in ``fill_circle`` of
    ``scallops8.c``: ``x = 0, y = r, d = 1 - r, dE = 3, dSE = 5 - 2r``; while ``y >= x``: if ``d < 0``,
    ``d += dE, dSE += 2`` and spans of half-width ``y`` on rows ``yc +- x``; else ``d += dSE, dSE += 4``, spans of
    half-width ``y`` on rows ``yc +- x`` and ``x`` on rows ``yc +- y``, then ``y -= 1``; then ``dE += 2, x += 1``.
    Each row keeps its widest span. Outside ``jit`` a radius outside ``0 .. r_max`` raises ``ValueError``; under
    ``jit`` a negative radius gives all ``-1`` (no span) and a radius above ``r_max`` a truncated, wrong table
    (the loop stops after ``r_max + 1`` steps).
    """
    if not isinstance(r_max, (int, np.integer)) or isinstance(r_max, bool) or r_max < 0:
        raise ValueError(f"r_max must be a non-negative int, got {r_max!r}")
    if is_concrete(r):
        rv = np.asarray(r)
        if rv.shape != () or not np.issubdtype(rv.dtype, np.integer) and rv != np.round(rv):
            raise ValueError(f"r must be an integer scalar, got {r!r}")
        if not 0 <= int(rv) <= r_max:
            raise ValueError(f"r must satisfy 0 <= r <= r_max = {r_max}, got {int(rv)}")
    return _half_widths(jnp.asarray(r).astype(jnp.int32), int(r_max))


@partial(jax.jit, static_argnames=("r_max",))
def _half_widths(r, r_max):
    r = jnp.asarray(r, jnp.int32)

    def step(carry, x):
        y, d, de, dse = carry
        active = y >= x
        se = d >= 0
        d2 = jnp.where(se, d + dse, d + de)
        dse2 = jnp.where(se, dse + 4, dse + 2)
        new = (jnp.where(active & se, y - 1, y), jnp.where(active, d2, d), jnp.where(active, de + 2, de),
               jnp.where(active, dse2, dse))
        return new, (active, se, y)

    xs = jnp.arange(r_max + 1, dtype=jnp.int32)
    _, (active, se, ys) = jax.lax.scan(step, (r, 1 - r, jnp.int32(3), 5 - 2 * r), xs)
    hw = jnp.full(r_max + 1, -1, jnp.int32)
    hw = hw.at[jnp.where(active, xs, r_max + 1)].max(ys, mode="drop")
    hw = hw.at[jnp.where(active & se, ys, r_max + 1)].max(xs, mode="drop")
    return hw


@partial(jax.jit, static_argnames=("shape", "r_max", "method"))
def _fill_jit(centers, radii, shape, r_max, method):
    h, w = shape
    Y, X = jnp.mgrid[0:h, 0:w]

    def one(c, r):
        dx, dy = X - c[0], Y - c[1]
        if method == "disk":
            return dx * dx + dy * dy <= r * r
        hw = _half_widths(r, r_max)
        k = jnp.abs(dy)
        return (k <= r) & (jnp.abs(dx) <= hw[jnp.minimum(k, r_max)])

    if centers.shape[0] == 0:
        return jnp.zeros(shape, bool)
    return jnp.any(jax.vmap(one)(centers, radii), axis=0)


def fill_circles(shape, centers, radii, method: str = "midpoint", r_max: int | None = None) -> jax.Array:
    """The union of filled circles in a frame: ``bool[H, W]`` indexed ``[y, x]``.

    Parameters
    ----------
    shape : (int, int)
        ``(H, W)`` of the frame. Everything outside is clipped (correctly: nothing wraps).
    centers : int[n, 2]
        ``(x, y)`` of each centre, in pixels (may lie outside the frame).
    radii : int[n]
        Radii in pixels, ``>= 0``.
    method : {"midpoint", "disk"}
        ``"midpoint"``: the gem's spans (:func:`midpoint_half_widths`), integer centres and radii. ``"disk"``:
        pixel centres with ``(x - xc)^2 + (y - yc)^2 <= r^2`` (float centres and radii allowed). skimage's
        ``draw.disk`` uses the strict ``<``.
    r_max : int, optional
        Static bound on the radii for the midpoint table (default: the largest radius rounded up to a power of
        two, at least 16, which needs concrete radii; give it under ``jit``). Ignored by ``method="disk"``.

    Returns
    -------
    bool[H, W]
        ``True`` on the pixels covered by at least one circle.

    Notes
    -----
    Each circle is filled with one predicate over the frame (``vmap`` over circles, then ``any``), the
    order-independent union of the gem's overwriting (GG III, I.9, p. 40). That is ``O(n H W)`` work, not the
    gem's ``O(total area)`` span writing: no scattered writes (good for a GPU), but on a CPU with many small
    circles in a large frame a span filler such as ``cv2.circle`` is much faster (``benchmarks/bench_scallops.py``). The
    midpoint disk is symmetric in x and y and lies inside ``x^2 + y^2 <= r^2 + r``.

    Outside ``jit``: negative, non-integer (midpoint) or non-finite (disk) centres and radii, and radii above
    ``r_max``, raise ``ValueError``. Under ``jit`` values cannot be checked: negative radii fill nothing, NaN
    centres or radii (disk) fill nothing, and a midpoint radius above ``r_max`` gives a wrong (truncated) disc.
    Integer centres must keep ``(x - xc)^2`` within ``int32`` (``|x - xc| < 46341``). Not differentiable.
    """
    h, w = _shape(shape)
    if method not in ("midpoint", "disk"):
        raise ValueError(f"method must be 'midpoint' or 'disk', got {method!r}")
    c, r = _circles(centers, radii, integer=method == "midpoint")
    if method == "disk":
        c, r = c.astype(jnp.result_type(float)), r.astype(jnp.result_type(float))
    if method == "disk":
        r_max = 0  # unused: one compilation whatever the radii
    elif r_max is None:
        if not is_concrete(r):
            raise ValueError("r_max must be given under jit (a static bound on the radii)")
        top = int(np.asarray(r).max()) if r.size else 0
        r_max = max(16, 1 << (top - 1).bit_length())  # a power of two: few distinct compilations
    if not isinstance(r_max, (int, np.integer)) or r_max < 0:
        raise ValueError(f"r_max must be a non-negative int, got {r_max!r}")
    if is_concrete(r) and r.size and method == "midpoint" and np.asarray(r).max() > r_max:
        raise ValueError(f"radii must be <= r_max = {r_max}, got max {np.asarray(r).max()}")
    return _fill_jit(c, r, (h, w), int(r_max), method)


# --------------------------------------------------------------------------------------------
# eroding


@partial(jax.jit, static_argnames=("open_border",))
def _erode4_jit(mask, open_border):
    p = jnp.pad(mask, 1, constant_values=open_border)
    inner = p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
    return mask & ~inner


def erode4_boundary(mask, border: str = "closed") -> jax.Array:
    """The pixels of ``mask`` with at least one of their four edge neighbours outside: ``bool[..., H, W]``.

    ``B = F & ~(F[y-1] & F[y+1] & F[x-1] & F[x+1])``, one pass. ``border="open"`` pads the frame with filled
    pixels (the book's code: the outline stays open where a region is clipped by the frame), ``"closed"`` with
    background (the outline runs along the frame's edge). Equals
    ``mask & ~scipy.ndimage.binary_erosion(mask, generate_binary_structure(2, 1), border_value=open)`` and, for
    ``"open"``, ``skimage.segmentation.find_boundaries(mask, connectivity=1, mode="inner")``, the morphological
    inner boundary (GG III, I.9, p. 41); the outline it gives is 8-connected.

    Parameters
    ----------
    mask : bool[..., H, W]
        The filled frame(s); leading axes batch. A non-Boolean array counts as filled where it is ``!= 0`` (NaN
        counts as filled).
    border : {"closed", "open"}
        What lies outside the frame: background (``"closed"``, the default) or filled (``"open"``).

    Returns
    -------
    bool[..., H, W]
        The outline pixels, a subset of ``mask``.
    """
    m = jnp.asarray(mask)
    if m.ndim < 2:
        raise ValueError(f"mask must be (..., H, W), got shape {tuple(m.shape)}")
    m = m if m.dtype == jnp.bool_ else m != 0
    if m.ndim > 2:
        return jax.vmap(lambda a: erode4_boundary(a, border))(m.reshape(-1, *m.shape[-2:])).reshape(m.shape)
    return _erode4_jit(m, _border(border))


@partial(jax.jit, static_argnames=("open_border",))
def _erode_frame_jit(frame, val_fill, val_erode, open_border):
    f = frame
    p = jnp.pad(f, 1, constant_values=jnp.where(open_border, val_fill, 0).astype(f.dtype))
    same = (p[:-2, 1:-1] == val_fill) & (p[2:, 1:-1] == val_fill) & (p[1:-1, :-2] == val_fill) & (p[1:-1, 2:] == val_fill)
    return jnp.where((f == val_fill) & same, val_erode, f).astype(f.dtype)


def erode_frame(frame, val_fill, val_erode, border: str = "open") -> jax.Array:
    """The gem's erosion on an integer frame: a pixel equal to ``val_fill`` whose four neighbours all equal
    ``val_fill`` becomes ``val_erode``; everything else is kept. Same dtype as ``frame`` (e.g. ``uint8``).

    With ``val_erode = 0`` (the background) only the outline remains; another value refills the interior
    (GG III, p. 41). Unlike ``scallops8.c``, each neighbour is compared with ``val_fill`` (the C tests
    ``l + r + t + b == 4 * val_fill`` in an ``unsigned char``, which wraps for ``val_fill >= 64`` and is fooled by
    other colours). ``border`` as in :func:`erode4_boundary` (``"open"``: the border holds ``val_fill``,
    ``"closed"``: it holds 0, the background).

    Parameters
    ----------
    frame : int[H, W]
        Any integer dtype (``uint8`` like the book's frame buffer).
    val_fill, val_erode : int
        The regions' fill value and the value their interiors become; both must fit ``frame.dtype``.
    border : {"open", "closed"}

    Returns
    -------
    int[H, W]
        Same dtype as ``frame``: outline pixels keep ``val_fill``, interior pixels become ``val_erode``.

    Notes
    -----
    Outside ``jit`` values that are not integers or do not fit the dtype raise ``ValueError``; under ``jit`` they
    are cast to the frame's dtype (``300`` in ``uint8`` becomes ``44``) before the comparison.
    """
    f = jnp.asarray(frame)
    if f.ndim != 2 or not jnp.issubdtype(f.dtype, jnp.integer):
        raise ValueError(f"frame must be a 2-D integer array, got dtype {f.dtype} shape {tuple(f.shape)}")
    info = jnp.iinfo(f.dtype)
    for name, v in (("val_fill", val_fill), ("val_erode", val_erode)):
        if is_concrete(v) and (np.ndim(v) != 0 or not np.isfinite(np.asarray(v, float)) or float(v) != int(v)):
            raise ValueError(f"{name} must be an integer scalar, got {v!r}")
        if is_concrete(v) and not (info.min <= int(v) <= info.max):
            raise ValueError(f"{name} = {v} does not fit the frame's dtype {f.dtype}")
    return _erode_frame_jit(f, jnp.asarray(val_fill, f.dtype), jnp.asarray(val_erode, f.dtype), _border(border))


def scallops(shape, centers, radii, border: str = "closed", method: str = "midpoint",
             r_max: int | None = None) -> jax.Array:
    """Furman's boundary generator for circles: :func:`fill_circles`, then one :func:`erode4_boundary` pass.

    Parameters
    ----------
    shape : (int, int)
        ``(H, W)`` of the frame.
    centers : int[n, 2]
        ``(x, y)`` of each centre in pixels.
    radii : int[n]
        Radii in pixels, ``>= 0``.
    border : {"closed", "open"}
        As in :func:`erode4_boundary`.
    method, r_max
        As in :func:`fill_circles` (give ``r_max`` under ``jit``).

    Returns
    -------
    bool[H, W]
        The envelope ("scallops") of the union, indexed ``[y, x]``.
    """
    return erode4_boundary(fill_circles(shape, centers, radii, method, r_max), border)


# --------------------------------------------------------------------------------------------
# the analytic method (host side)


def envelope_arcs(centers, radii):
    """Exact arcs of the boundary of a union of discs: a list of ``(i, t0, t1)``, the arc of circle ``i`` from
    angle ``t0`` to ``t1 > t0`` (radians, counter-clockwise in ``(x, y)``), and the number of pair tests made.

    The analytic method of the gem's comparison: every circle is intersected with every other (``n (n - 1)``
    ordered pair tests, so ``O(n^2)``), the angular intervals of circle ``i`` covered by another disc are merged,
    and what is left is on the envelope. Circles inside another one (or duplicates, of which the first is kept)
    contribute nothing. NumPy, float64.

    Parameters
    ----------
    centers : float[n, 2]
        ``(x, y)`` of the centres.
    radii : float[n]
        Radii, ``>= 0``.

    Returns
    -------
    arcs : list of (int, float, float)
        ``(i, t0, t1)`` with ``0 <= t0 < t1``; an arc across angle 0 has ``t1 > 2 pi``.
    tests : int
        The number of circle-pair tests made, ``n (n - 1)``.
    """
    c = np.asarray(centers, np.float64).reshape(-1, 2)
    r = np.asarray(radii, np.float64).reshape(-1)
    if len(c) != len(r):
        raise ValueError("centers and radii must have the same length")
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r))):
        raise ValueError("centers and radii must be finite")
    if r.size and r.min() < 0:
        raise ValueError("radii must be >= 0")
    arcs, tests = [], 0
    for i in range(len(c)):
        covered, inside = [], False
        for j in range(len(c)):
            if j == i:
                continue
            tests += 1
            d = math.hypot(*(c[j] - c[i]))
            if d + r[i] <= r[j] and (d > 0 or r[j] > r[i] or j < i):  # circle i inside disc j
                inside = True  # keep testing: the count is the method's n (n - 1)
                continue
            if d >= r[i] + r[j] or d + r[j] <= r[i]:  # apart, or disc j inside circle i
                continue
            phi = math.atan2(c[j, 1] - c[i, 1], c[j, 0] - c[i, 0])
            half = math.acos(max(-1.0, min(1.0, (d * d + r[i] ** 2 - r[j] ** 2) / (2 * d * r[i]))))
            covered.append((phi - half, phi + half))
        if inside or r[i] == 0:
            continue
        # cut the covered intervals at angle 0, sort, and keep the gaps
        spans = []
        for a, b in covered:
            a0 = a % (2 * math.pi)
            w = b - a
            if a0 + w > 2 * math.pi:
                spans += [(a0, 2 * math.pi), (0.0, a0 + w - 2 * math.pi)]
            else:
                spans.append((a0, a0 + w))
        spans.sort()
        t = 0.0
        for a, b in spans:
            if a > t:
                arcs.append((i, t, a))
            t = max(t, b)
        if t < 2 * math.pi:
            arcs.append((i, t, 2 * math.pi))
        mine = [k for k, a in enumerate(arcs) if a[0] == i]
        if len(mine) > 1 and arcs[mine[0]][1] == 0.0 and arcs[mine[-1]][2] == 2 * math.pi:  # one arc across angle 0
            first, last = arcs[mine[0]], arcs[mine[-1]]
            arcs[mine[-1]] = (i, last[1], 2 * math.pi + first[2])
            del arcs[mine[0]]
    return arcs, tests


def distance_to_envelope(points, centers, radii, arcs=None) -> np.ndarray:
    """Exact distance from each point to the union's boundary (the arcs of :func:`envelope_arcs`): ``float64[m]``.

    ``points`` is ``(m, 2)`` as ``(x, y)``, ``centers`` ``(n, 2)``, ``radii`` ``(n,)``, ``arcs`` (optional) the
    result of :func:`envelope_arcs` for them. The distance to an arc is radial where the point's angle lies on the
    arc, else the distance to its nearer end point.
    """
    p = np.asarray(points, np.float64).reshape(-1, 2)
    c = np.asarray(centers, np.float64).reshape(-1, 2)
    r = np.asarray(radii, np.float64).reshape(-1)
    arcs = envelope_arcs(c, r)[0] if arcs is None else arcs
    best = np.full(len(p), np.inf)
    for i, t0, t1 in arcs:
        v = p - c[i]
        ang = np.arctan2(v[:, 1], v[:, 0]) % (2 * np.pi)
        on = ((ang >= t0) & (ang <= t1)) | ((ang + 2 * np.pi >= t0) & (ang + 2 * np.pi <= t1))
        radial = np.abs(np.hypot(v[:, 0], v[:, 1]) - r[i])
        ends = np.stack([c[i] + r[i] * np.array([np.cos(t), np.sin(t)]) for t in (t0, t1)])
        end = np.min(np.hypot(p[:, None, 0] - ends[None, :, 0], p[:, None, 1] - ends[None, :, 1]), axis=1)
        best = np.minimum(best, np.where(on, radial, end))
    return best


# --------------------------------------------------------------------------------------------
# a model of the book's scallops8.c


def fill_circle_c(buf, xc, yc, r, value, size=64, fixed=False):
    """Model of ``fill_circle`` + ``raster_fill`` of ``scallops8.c`` on a flat ``bytearray`` frame of ``size**2``.

    Rows are clipped to ``0 .. size-1`` (a row is written once when ``yc - k == yc + k``). The x clipping is the C's
    ``xl = MIN(xc - w, XMAX)``, ``xr = MAX(xc + w, XMIN)`` (inverted, so nothing is clipped: spans past the edges
    run on into the neighbouring rows of the flat buffer), or with ``fixed=True`` ``MAX(.., XMIN)`` /
    ``MIN(.., XMAX)``. Returns the number of bytes that would have been written outside the buffer (not written).
    """
    outside = 0

    def raster_fill(k, w):
        nonlocal outside
        for row in sorted({yc - k, yc + k}):
            if not 0 <= row < size:
                continue
            if fixed:
                xl, xr = max(xc - w, 0), min(xc + w, size - 1)
            else:
                xl, xr = min(xc - w, size - 1), max(xc + w, 0)
            for x in range(xl, xr + 1):
                i = row * size + x
                if 0 <= i < len(buf):
                    buf[i] = value
                else:
                    outside += 1

    x, y, d, de, dse = 0, r, 1 - r, 3, 5 - 2 * r
    while y >= x:
        if d < 0:
            d += de
            dse += 2
            raster_fill(x, y)
        else:
            d += dse
            dse += 4
            raster_fill(x, y)
            raster_fill(y, x)
            y -= 1
        de += 2
        x += 1
    return outside


def erode_c(buf, val_fill=8, val_erode=1, size=64, fixed=False):
    """Model of ``erode`` of ``scallops8.c``, in place on a flat ``bytearray`` frame of ``size**2`` bytes.

    Three rolling row buffers of ``size + 2`` bytes (a one-pixel border, set to ``val_fill``: the "open" border)
    hold the original rows ``y - 1``, ``y`` and ``y + 1`` while row ``y`` of the frame is overwritten. A pixel equal
    to ``val_fill`` becomes ``val_erode`` when ``l + r + t + b == val4``, with ``val4 = (4 * val_fill) mod 256``
    (an ``unsigned char``; the sum is an ``int``). After the last row the C fills the bottom border with
    ``size + 2`` bytes *from offset 1*, one past the buffer's end. Returns the number of bytes written outside the
    row buffers (not written). ``fixed=True`` writes the bottom border from offset 0 and compares every neighbour
    with ``val_fill``.
    """
    n = size + 2
    outside = 0
    bufs = [bytearray([val_fill]) * n for _ in range(3)]  # buf0 (top), buf1 (centre), buf2 (bottom)

    def put(b, i, v):
        nonlocal outside
        if 0 <= i < n:
            b[i] = v
        else:
            outside += 1

    val4 = (4 * val_fill) & 0xFF
    bufs[2][1 : size + 1] = buf[0:size]  # the first row
    for k in range(size):
        bufs = [bufs[1], bufs[2], bufs[0]]  # roll the pointers: the old top buffer receives the next row
        top, cen, bot = bufs
        if k == size - 1:  # below the frame: the border row
            for j in range(n):
                put(bot, j if fixed else j + 1, val_fill)
        else:
            bot[1 : size + 1] = buf[(k + 1) * size : (k + 2) * size]
        for j in range(size):
            if cen[j + 1] != val_fill:
                continue
            l, r, t, b = cen[j], cen[j + 2], top[j + 1], bot[j + 1]
            if fixed:
                hit = l == r == t == b == val_fill
            else:
                hit = l + r + t + b == val4
            if hit:
                buf[k * size + j] = val_erode
    return outside


def scallops_c(circles, val_fill=8, val_erode=1, size=64, fixed=False):
    """Model of ``scallops8.c``'s ``main``: fill the circles ``(xc, yc, r)`` (:func:`fill_circle_c`), then erode in
    place (:func:`erode_c`).

    Returns ``(filled, eroded, info)``: two ``uint8[size, size]`` frames (``[y, x]``) and a dict with
    ``skipped`` (circles totally outside the frame, not drawn: the C's bounding-box test), ``fill_overflow`` (bytes
    a span would write outside the frame buffer) and ``erode_overflow`` (bytes written past a row buffer of
    ``erode``: 1 in the C). ``fixed=True`` repairs all three defects (x clipping, the border row, ``val4``).
    Values must be bytes (``0 .. 255``), as in the C.
    """
    buf = bytearray(size * size)
    info = {"skipped": [], "fill_overflow": 0, "erode_overflow": 0}
    for xc, yc, r in circles:
        if xc + r < 0 or xc - r > size - 1 or yc + r < 0 or yc - r > size - 1:
            info["skipped"].append((xc, yc, r))
            continue
        info["fill_overflow"] += fill_circle_c(buf, xc, yc, r, val_fill, size, fixed)
    filled = np.frombuffer(bytes(buf), np.uint8).reshape(size, size).copy()
    info["erode_overflow"] = erode_c(buf, val_fill, val_erode, size, fixed)
    eroded = np.frombuffer(bytes(buf), np.uint8).reshape(size, size).copy()
    return filled, eroded, info
