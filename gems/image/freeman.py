"""Boundary following with Freeman chain codes (GG III, I.6, Feldman, pp. 29-33).

A *contour* in Feldman's sense is the set of samples of a pixmap that are **equal** to one elevation
(``mask = pixmap == elev``), connected through their eight neighbours. The tracer starts at a seed, walks
left to the edge of the region, then follows the edge *clockwise* (y pointing up), keeping the outside
("the cliff") on its left, and records each step as a Freeman direction ``0..7``
(Freeman, 1961)::

    3 2 1        0 = E (+1, 0)   1 = NE (+1, +1)   2 = N (0, +1)   3 = NW (-1, +1)
    4 P 0        4 = W (-1, 0)   5 = SW (-1, -1)   6 = S (0, -1)   7 = SE (+1, -1)
    5 6 7

**Array convention.** Masks are indexed ``mask[y, x]``: row ``y``, column ``x``, and *y points up*, as in
the gem's Fig. 2a (draw with ``imshow(..., origin="lower")``). Shown with row 0 at the top (the usual image
convention) the same chain runs counter-clockwise.

Functions

* :func:`trace_contour` -- the gem's tracer (walk left, then follow), a ``lax.while_loop`` of static
  length ``max_len`` that returns the chain, its length ``n``, the start point and a flag. The stopping
  rule is the one of the 1997 errata fix (stop at the start *when the next direction repeats the first*).
* :func:`trace_outer` -- the same with a start that cannot be captured by a hole: the leftmost pixel of
  the seed's 8-connected component in the seed's row (the gem's walk-left stops at the first hole).
* :func:`component` -- the seed's 8-connected component (iterated constrained dilation).
* :func:`chain_to_points`, :func:`chain_area` (shoelace), :func:`chain_perimeter`,
  :func:`chain_displacement`, :func:`pack3` / :func:`unpack3` (3 bits per vector, as Freeman noted).
* :func:`contour_c` -- a plain-Python model of the book's ``contour.c`` (``build``/``neighbor``/``probe``),
  with its original or its errata termination, kept as a reference for tests and for the chapter.

Everything is integer-exact (int32) and jit-able; ``vmap`` works over seeds and over stacks of masks of
one shape. Gradients do not apply: the inputs are Boolean masks and the outputs are integer codes
(a topological computation), so nothing here is differentiable.

References: Feldman (1992), "Generating isovalue contours from a pixmap", GG III, I.6, pp. 29-33, and its
``contour.c`` with M. Beregov's 1997 termination fix; Freeman (1961), "On the encoding of arbitrary
geometric configurations".
"""

from __future__ import annotations

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import is_concrete

__all__ = [
    "DIRS",
    "FIG_2A",
    "FIG_2A_ELEV",
    "FIG_2A_SEED",
    "FIG_2B",
    "FIG_2B_OCR",
    "Chain",
    "trace_contour",
    "trace_outer",
    "trace_contours",
    "component",
    "chain_to_points",
    "chain_displacement",
    "chain_area",
    "chain_perimeter",
    "pack3",
    "unpack3",
    "contour_c",
]

DIRS = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1]], np.int32)
"""``int32[8, 2]``: the ``(dx, dy)`` step of each Freeman direction 0..7 (E, NE, N, NW, W, SW, S, SE; y up)."""

FIG_2A = np.array(
    [  # row y = 0 first (the gem prints y = 7 at the top); columns x = 0..7
        [100, 100, 100, 100, 100, 100, 100, 100],
        [100, 100, 200, 200, 200, 200, 200, 100],
        [100, 200, 200, 200, 200, 100, 100, 100],
        [100, 200, 250, 250, 250, 200, 100, 100],
        [100, 200, 255, 200, 200, 100, 100, 100],
        [100, 200, 200, 200, 200, 200, 200, 100],
        [100, 100, 100, 100, 100, 200, 200, 100],
        [0, 100, 100, 100, 100, 100, 200, 200],
    ],
    np.int32,
)
"""The elevations of the gem's Fig. 2a as ``int32[8, 8]`` indexed ``[y, x]`` (``contour.c``'s ``sample[x][y]``)."""

FIG_2A_ELEV = 200
FIG_2A_SEED = (3, 2)
"""The example's elevation and seed ``(x, y)`` (GG III, p. 29)."""

FIG_2B = "2220001105645757044443"
"""The chain ``contour.c`` prints for Fig. 2a: 22 vectors, starting at (1, 2), closing."""

FIG_2B_OCR = "222000110564577044443"
"""Fig. 2b as our copy of the text prints it: 21 digits (one ``5`` lost), and it does not close."""


class Chain(NamedTuple):
    """A traced chain: ``codes int32[max_len]`` (entries past ``n`` are 0), ``n int32`` (number of vectors),
    ``start int32[2]`` (``(x, y)`` of the first point) and ``closed bool`` (the stopping rule fired; false when
    ``max_len`` ran out or, under ``jit``, when the seed was not in the region)."""

    codes: jax.Array
    n: jax.Array
    start: jax.Array
    closed: jax.Array


# --------------------------------------------------------------------------------------------
# validation


def _check_mask(mask) -> jax.Array:
    m = jnp.asarray(mask)
    if m.ndim != 2 or m.shape[0] < 1 or m.shape[1] < 1:
        raise ValueError(f"mask must be a non-empty 2-D array indexed [y, x], got shape {tuple(m.shape)}")
    return _as_bool(m)


def _as_bool(m: jax.Array) -> jax.Array:
    if m.dtype != jnp.bool_:
        if not (jnp.issubdtype(m.dtype, jnp.integer) or jnp.issubdtype(m.dtype, jnp.floating)):
            raise ValueError(f"mask must be Boolean (pixmap == elev), got dtype {m.dtype}")
        if jnp.issubdtype(m.dtype, jnp.floating) and is_concrete(m) and np.isnan(np.asarray(m)).any():
            raise ValueError("mask contains NaN: pass a Boolean mask (pixmap == elev); NaN would count as inside")
        m = m != 0
    return m


def _check_seed(m: jax.Array, seed, name: str = "seed") -> jax.Array:
    if not isinstance(seed, jax.Array):
        a = np.asarray(seed)
        if a.dtype.kind in "iuf" and a.size and np.all(np.isfinite(a)) and np.abs(a).max() >= 2**31:
            raise ValueError(f"{name} (x, y) = {a.tolist()} lies outside the {m.shape[1]} x {m.shape[0]} array")
    s = jnp.asarray(seed)
    if s.shape != (2,) or not (jnp.issubdtype(s.dtype, jnp.integer) or (is_concrete(s) and jnp.issubdtype(s.dtype, jnp.floating))):
        raise ValueError(f"{name} must be a pair of integers (x, y), got {seed!r}")
    if is_concrete(s, m):
        a = np.asarray(s)
        if not np.all(a == np.round(a)):
            raise ValueError(f"{name} must be integers (x, y), got {seed!r}")
        x, y = int(a[0]), int(a[1])
        h, w = m.shape
        if not (0 <= x < w and 0 <= y < h):
            raise ValueError(f"{name} (x, y) = ({x}, {y}) lies outside the {w} x {h} array (x < {w}, y < {h})")
        if not bool(np.asarray(m)[y, x]):
            raise ValueError(f"{name} (x, y) = ({x}, {y}) is not in the region (mask[{y}, {x}] is False)")
    return s.astype(jnp.int32)


def _check_max_len(max_len) -> int:
    if not isinstance(max_len, (int, np.integer)) or isinstance(max_len, bool) or max_len < 1:
        raise ValueError(f"max_len must be a positive Python int (a static array length), got {max_len!r}")
    return int(max_len)


# --------------------------------------------------------------------------------------------
# the tracer


def _follow(padded: jax.Array, start: jax.Array, max_len: int, first_return: bool) -> Chain:
    """Follow the boundary from ``start`` (x, y) in the 1-padded mask; the gem's ``build`` loop."""
    dirs = jnp.asarray(DIRS)
    ar = jnp.arange(8, dtype=jnp.int32)

    def neighbour(p, last):
        d0 = jnp.where(last % 2 == 0, last + 1, last + 2) % 8  # ahead-left of the last step
        order = (d0 - ar) % 8  # then clockwise
        q = p[None, :] + dirs[order]
        inside = padded[q[:, 1] + 1, q[:, 0] + 1]
        return order[jnp.argmax(inside)], jnp.any(inside)

    def cond(c):
        return ~c[4] & (c[2] < max_len)

    def body(c):
        p, last, k, codes, _ = c
        d, found = neighbour(p, last)
        at_start = jnp.all(p == start) & (k > 0)
        stop = ~found | (at_start & (jnp.asarray(True) if first_return else d == codes[0]))
        codes = jnp.where(stop, codes, codes.at[k].set(d))
        return (jnp.where(stop, p, p + dirs[d]), jnp.where(stop, last, d), k + jnp.where(stop, 0, 1), codes, stop)

    init = (start, jnp.int32(1), jnp.int32(0), jnp.zeros(max_len, jnp.int32), jnp.asarray(False))
    p, last, k, codes, done = jax.lax.while_loop(cond, body, init)
    # max_len reached exactly at closure: one more look decides whether the chain closed
    d, found = neighbour(p, last)
    closes_now = jnp.all(p == start) & (k > 0) & (jnp.asarray(True) if first_return else d == codes[0])
    return Chain(codes, k, start, done | closes_now | ~found)


def _walk_left(m: jax.Array, seed: jax.Array) -> jax.Array:
    x, y = seed[0], seed[1]
    cols = jnp.arange(m.shape[1], dtype=jnp.int32)
    row = m[y]
    gap = jnp.max(jnp.where((cols <= x) & ~row, cols, -1))  # the last outside sample at or left of x
    return jnp.stack([gap + 1, y]).astype(jnp.int32)


def _seed_ok(m, seed):
    """``(clipped seed, seed is in the array and in the region)``: traced seeds never index out of range
    (JAX would wrap negative indices and clamp large ones, silently picking another sample)."""
    h, w = m.shape
    inb = (seed[0] >= 0) & (seed[0] < w) & (seed[1] >= 0) & (seed[1] < h)
    sc = jnp.clip(seed, 0, jnp.asarray([w - 1, h - 1], seed.dtype))
    return sc, inb & m[sc[1], sc[0]]


@partial(jax.jit, static_argnames=("max_len", "first_return"))
def _trace_jit(m, seed, max_len, first_return):
    padded = jnp.pad(m, 1, constant_values=False)
    sc, ok = _seed_ok(m, seed)
    start = _walk_left(m, sc)
    ch = _follow(padded, start, max_len, first_return)
    return Chain(jnp.where(ok, ch.codes, 0), jnp.where(ok, ch.n, 0), jnp.where(ok, ch.start, seed), ch.closed & ok)


def trace_contour(mask, seed, max_len: int = 1024, *, first_return: bool = False) -> Chain:
    """Trace the boundary of the region through ``seed`` the way the gem does; return its Freeman chain.

    Parameters
    ----------
    mask : bool[H, W]
        The contour's samples (``pixmap == elev``), indexed ``[y, x]`` with y up. Samples outside the
        array count as outside (the gem's ``in_cont``). Integer or float masks are compared with 0.
    seed : int[2]
        ``(x, y)`` of a sample in the region.
    max_len : int
        Static length of the output buffer (the number of vectors that can be stored).
    first_return : bool
        Stop as soon as the path is back at its start (the original ``contour.c``). The default is the
        1997 errata rule: stop at the start only when the next direction equals the first one.

    Returns
    -------
    Chain
        ``codes int32[max_len]`` (directions 0..7, zero past ``n``), ``n int32``, ``start int32[2]`` (the
        sample reached by walking left from the seed), ``closed bool``.

    Notes
    -----
    From ``seed`` the tracer walks left to the edge of the region, sets ``last = 1`` and repeats: probe the
    eight neighbours starting at ahead-left, ``d0 = last + 1`` (``last`` even) or ``last + 2`` (odd), mod 8,
    then clockwise ``d0 - 1, d0 - 2, ...``, and step to the first one inside (GG III, I.6, pp. 30-31). The
    outside stays on the left, so an outer boundary runs clockwise (y up): its :func:`chain_area` is
    negative or zero. A 1-pixel-wide part is retraced. A region of one sample gives ``n = 0``
    (``contour.c`` emits one vector 0 instead, a chain that does not close).

    If a hole of the region lies left of the seed in the seed's row, the walk stops at the hole and its
    boundary is traced (counter-clockwise, positive area) instead of the outer one: use
    :func:`trace_outer`.

    Outside ``jit``, a seed outside the array or the region raises ``ValueError``; under ``jit`` (where
    values cannot be checked) it gives ``n = 0``, ``closed = False`` and ``start = seed``. Not
    differentiable (integer output).
    """
    m = _check_mask(mask)
    s = _check_seed(m, seed)
    return _trace_jit(m, s, _check_max_len(max_len), bool(first_return))


@jax.jit
def _component_jit(m, seed):
    sc, ok = _seed_ok(m, seed)
    grow = jnp.zeros_like(m).at[sc[1], sc[0]].set(ok)

    def body(c):
        g, _ = c
        p = jnp.pad(g, 1)
        h, w = g.shape
        d = g
        for dy in (0, 1, 2):
            for dx in (0, 1, 2):
                d = d | p[dy : dy + h, dx : dx + w]
        d = d & m
        return d, jnp.any(d != g)

    return jax.lax.while_loop(lambda c: c[1], body, (grow, jnp.asarray(True)))[0]


def component(mask, seed) -> jax.Array:
    """The 8-connected component of ``mask`` that contains ``seed`` ``(x, y)``: ``bool[H, W]``.

    Iterated 3x3 dilation constrained to the mask (a ``lax.while_loop`` until nothing changes: as many
    rounds as the component's geodesic radius from the seed). Same checks as :func:`trace_contour`.
    """
    m = _check_mask(mask)
    return _component_jit(m, _check_seed(m, seed))


@partial(jax.jit, static_argnames=("max_len",))
def _trace_outer_jit(m, seed, max_len):
    comp = _component_jit(m, seed)
    sc, ok = _seed_ok(m, seed)
    cols = jnp.arange(m.shape[1], dtype=jnp.int32)
    x0 = jnp.min(jnp.where(comp[sc[1]], cols, m.shape[1]))
    start = jnp.stack([x0, sc[1]]).astype(jnp.int32)
    ch = _follow(jnp.pad(comp, 1), jnp.where(ok, start, seed), max_len, False)
    return Chain(jnp.where(ok, ch.codes, 0), jnp.where(ok, ch.n, 0), jnp.where(ok, start, seed), ch.closed & ok)


def trace_outer(mask, seed, max_len: int = 1024) -> Chain:
    """Trace the **outer** boundary of the seed's 8-connected component, whatever holes it has.

    The gem's walk-left stops at the first sample outside the region, which may belong to a hole; this
    version starts at the *leftmost* sample of the seed's component in the seed's row instead. Its left
    neighbour and every sample left of it in that row are outside the component, so the start lies on
    the outer boundary, with the outside on the left, as the tracer requires. Then it follows the
    component alone (other regions of equal value are ignored), with the errata stopping rule.

    Parameters and returns as :func:`trace_contour` (``start`` is the leftmost component sample of the
    seed's row). Cost: one :func:`component` flood (``O(radius · H · W)``) plus the trace.

    The points (:func:`chain_to_points`, without the repeated end point) are the list that OpenCV's
    ``cv2.findContours(component, RETR_EXTERNAL, CHAIN_APPROX_NONE)`` returns, in the same order (same ``(x,
    y)`` = (column, row) numbers; counter-clockwise in OpenCV's row-0-at-the-top picture, clockwise with y
    up), rotated to another start: OpenCV starts at the component's first pixel in raster order. Both take
    the region 8-connected and its outside 4-connected, and both walk spurs out and back.
    """
    m = _check_mask(mask)
    s = _check_seed(m, seed)
    return _trace_outer_jit(m, s, _check_max_len(max_len))


@partial(jax.jit, static_argnames=("max_len", "outer", "first_return"))
def _trace_many_jit(m, s, max_len, outer, first_return):
    one = (lambda mm, ss: _trace_outer_jit(mm, ss, max_len)) if outer else (lambda mm, ss: _trace_jit(mm, ss, max_len, first_return))
    return jax.vmap(one, in_axes=(0 if m.ndim == 3 else None, 0))(m, s)


def trace_contours(masks, seeds, max_len: int = 1024, *, outer: bool = False, first_return: bool = False) -> Chain:
    """Trace many boundaries in one compiled call: :func:`trace_outer` (``outer=True``) or :func:`trace_contour`.

    ``masks`` is ``bool[B, H, W]`` (one mask per seed) or ``bool[H, W]`` (shared), ``seeds`` ``int[B, 2]``; the
    fields of the returned :class:`Chain` get a leading batch axis ``B``. A module-level ``jit`` of a ``vmap``:
    repeated calls with the same shapes reuse one compilation. Seeds are checked as in :func:`trace_contour`.
    """
    m = jnp.asarray(masks)
    if m.ndim not in (2, 3):
        raise ValueError(f"masks must be bool[B, H, W] or bool[H, W], got shape {tuple(m.shape)}")
    m = _as_bool(m)
    s = jnp.asarray(seeds)
    if s.ndim != 2 or s.shape[1] != 2 or (m.ndim == 3 and s.shape[0] != m.shape[0]):
        raise ValueError(f"seeds must be int[B, 2] matching masks {tuple(m.shape)}, got shape {tuple(s.shape)}")
    if not jnp.issubdtype(s.dtype, jnp.integer):
        raise ValueError(f"seeds must be integers, got dtype {s.dtype}")
    if is_concrete(s, m) and s.shape[0]:
        a, mm = np.asarray(s), np.asarray(m)
        h, w = mm.shape[-2:]
        out = (a[:, 0] < 0) | (a[:, 0] >= w) | (a[:, 1] < 0) | (a[:, 1] >= h)
        if out.any():
            raise ValueError(f"seeds[{int(np.argmax(out))}] = {a[np.argmax(out)].tolist()} lies outside the {w} x {h} array")
        xs, ys = a[:, 0], a[:, 1]
        inside = mm[np.arange(len(a)), ys, xs] if mm.ndim == 3 else mm[ys, xs]
        if not inside.all():
            raise ValueError(f"seeds[{int(np.argmin(inside))}] = {a[np.argmin(inside)].tolist()} is not in the region")
    return _trace_many_jit(m, s.astype(jnp.int32), _check_max_len(max_len), bool(outer), bool(first_return))


# --------------------------------------------------------------------------------------------
# what a chain measures


def _codes_n(codes, n):
    # Under jit the codes cannot be checked: a code outside 0..7 is clamped to 0 or 7 by the gather.
    c = jnp.asarray(codes)
    if c.ndim < 1 or not jnp.issubdtype(c.dtype, jnp.integer):
        raise ValueError(f"codes must be an integer array (..., L) of directions 0..7, got dtype {c.dtype} shape {c.shape}")
    if is_concrete(c) and c.size and (np.asarray(c).min() < 0 or np.asarray(c).max() > 7):
        raise ValueError("codes must be Freeman directions 0..7")
    n = jnp.asarray(c.shape[-1] if n is None else n, jnp.int32)
    if is_concrete(n) and (np.any(np.asarray(n) < 0) or np.any(np.asarray(n) > c.shape[-1])):
        raise ValueError(f"n must lie in 0..{c.shape[-1]} (the number of valid codes), got {n}")
    return c.astype(jnp.int32), n


def _steps_of(c, n):
    valid = jnp.arange(c.shape[-1]) < n[..., None]
    return jnp.where(valid[..., None], jnp.asarray(DIRS)[c], 0)


@jax.jit
def _points_jit(start, c, n):
    s = _steps_of(c, n)
    p0 = start[..., None, :]
    return jnp.concatenate([p0, p0 + jnp.cumsum(s, axis=-2)], axis=-2)


def chain_to_points(start, codes, n=None) -> jax.Array:
    """The points of a chain: ``int32[..., L + 1, 2]``, ``start`` then one point per vector (the last point
    repeats past ``n``). ``start`` is ``(x, y)``; ``n`` defaults to all of ``codes``.

    This and the other chain measures check, outside ``jit``, that codes lie in 0..7 and ``0 <= n <= L``
    (``ValueError``); under ``jit`` a code outside 0..7 is clamped to 0 or 7 by the gather (no error)."""
    c, n = _codes_n(codes, n)
    return _points_jit(jnp.asarray(start, jnp.int32), c, n)


@jax.jit
def _displacement_jit(c, n):
    return jnp.sum(_steps_of(c, n), axis=-2)


def chain_displacement(codes, n=None) -> jax.Array:
    """Sum of the chain's vectors, ``int32[..., 2]``: zero for a closed chain."""
    return _displacement_jit(*_codes_n(codes, n))


def chain_area(codes, n=None) -> jax.Array:
    """Signed area of the polygon through the chain's pixel centres (shoelace), ``float32[...]``.

    Negative for a clockwise (y up) chain, the tracer's outer boundaries; positive around holes. Computed
    as the exact integer ``2A = sum_k (x_k dy_k - y_k dx_k)`` with points relative to the start, then
    halved: exact (half-integers) for areas below 2**23.
    """
    return _area_jit(*_codes_n(codes, n))


@jax.jit
def _area_jit(c, n):
    s = _steps_of(c, n)
    p = jnp.cumsum(s, axis=-2) - s  # position before each step, relative to the start
    twice = jnp.sum(p[..., 0] * s[..., 1] - p[..., 1] * s[..., 0], axis=-1)
    return twice.astype(jnp.float32) / 2


@jax.jit
def _perimeter_jit(c, n):
    valid = jnp.arange(c.shape[-1]) < n[..., None]
    odd = jnp.sum(valid & (c % 2 == 1), axis=-1)
    even = jnp.sum(valid, axis=-1) - odd
    return even + jnp.sqrt(jnp.float32(2)) * odd


def chain_perimeter(codes, n=None) -> jax.Array:
    """Length of the chain, ``float32[...]``: 1 per even (axis) vector, sqrt(2) per odd (diagonal) one."""
    return _perimeter_jit(*_codes_n(codes, n))


def pack3(codes) -> jax.Array:
    """Pack directions 0..7 into a bit stream, 3 bits each, least significant first: ``uint8[..., ceil(3L/8)]``.

    Vector ``k`` occupies bits ``3k .. 3k + 2`` of the stream (it may straddle two bytes), as Freeman
    observed only three bits are needed per vector (GG III, p. 31).
    """
    return _pack3_jit(_codes_n(codes, None)[0])


@jax.jit
def _pack3_jit(c):
    L = c.shape[-1]
    nbytes = -(-3 * L // 8)
    b = jnp.arange(8 * nbytes)
    bits = jnp.where(b < 3 * L, (c[..., jnp.minimum(b // 3, max(L - 1, 0))] >> (b % 3)) & 1, 0)
    bits = bits.reshape(*c.shape[:-1], nbytes, 8)
    return jnp.sum(bits << jnp.arange(8), axis=-1).astype(jnp.uint8)


def unpack3(packed, length: int) -> jax.Array:
    """Inverse of :func:`pack3`: the first ``length`` directions, ``int32[..., length]``."""
    p = jnp.asarray(packed)
    if not isinstance(length, (int, np.integer)) or length < 0 or 3 * length > 8 * p.shape[-1]:
        raise ValueError(f"length must be an int with 3 * length <= 8 * {p.shape[-1]} bits, got {length!r}")
    return _unpack3_jit(p, int(length))


@partial(jax.jit, static_argnames=("length",))
def _unpack3_jit(p, length):
    b = 3 * jnp.arange(length)[:, None] + jnp.arange(3)  # (length, 3) bit positions
    bits = (p[..., b // 8].astype(jnp.int32) >> (b % 8)) & 1
    return jnp.sum(bits << jnp.arange(3), axis=-1).astype(jnp.int32)


# --------------------------------------------------------------------------------------------
# a model of the book's contour.c


def contour_c(sample, elev, x, y, *, errata: bool = True, max_len: int = 100_000):
    """Plain-Python model of the book's ``contour.c``: ``(start, chain)`` with ``chain`` a list of ints.

    ``sample`` is indexed ``[y, x]`` (``contour.c`` indexes ``sample[x][y]``); ``in_cont`` is the equality
    ``sample == elev`` with samples outside the array outside. ``build`` walks left from ``(x, y)``, returns
    the one-vector chain ``[0]`` for an isolated sample (the C's arbitrary direction), else sets
    ``last_dir = 1`` and appends ``neighbor(...)`` until the stopping rule: ``errata=True`` is the 1997 fix
    (at the start with the next direction equal to the first), ``errata=False`` the original (at the start
    again). A reference model for tests; slow (pure Python).
    """
    a = np.asarray(sample)
    h, w = a.shape

    def in_cont(px, py):
        return 0 <= px < w and 0 <= py < h and a[py, px] == elev

    while in_cont(x - 1, y):
        x -= 1
    start = (x, y)
    if not any(in_cont(x + int(dx), y + int(dy)) for dx, dy in DIRS):
        return start, [0]
    chain, last = [], 1
    px, py = x, y
    while len(chain) < max_len:
        d = (last + 1) % 8 if last % 2 == 0 else (last + 2) % 8
        for _ in range(8):
            if in_cont(px + int(DIRS[d, 0]), py + int(DIRS[d, 1])):
                break
            d = (d - 1) % 8
        if (px, py) == start and chain and (d == chain[0] or not errata):
            break
        chain.append(d)
        px, py, last = px + int(DIRS[d, 0]), py + int(DIRS[d, 1]), d
    return start, chain
