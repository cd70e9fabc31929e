"""Colour reduction from 24 to 15 bits: Bragg's jittered filter (GG III, I.4) and the methods it competes with.

A 24-bit image keeps 8 bits per channel; a 16-bit frame buffer shows 5, so every channel value ``v`` in
0..255 must become one of the 32 levels ``0, 8, …, 248``. Masking off the low three bits (``v & 0xF8``,
:func:`truncate15`) is the obvious way; on smooth shading it leaves visible steps ("colour stepping") and
lowers every value by 3.5 levels on average. Bragg's filter (:func:`rgbvary`, ``rule="book"``) instead
moves each channel up by 8 with a probability that depends on the remainder ``p = v mod 8``, adds a little
noise in steps of 8 (zero-mean up to the rounding of the tables' 1024 levels: exactly for noise levels 1, 2, 4, 8,
off by −1/64 to −3/64 of a level for 3, 5, 6, 7), and then masks. Its randomness comes from Cychosz's jitter tables
(Graphics Gems I, p. 64): three small tables indexed by the pixel position, so that a pixel is always
perturbed the same way and an animation does not "snow" (:func:`jitter_tables`, :func:`jitter`).

The rule as printed and coded bumps with probability ``(9 − p)/9`` (a random integer 0..8 compared with
``p ≤ q``), which *decreases* as ``v`` grows inside a band: the expected output is a sawtooth around ``v``,
not ``v`` (:func:`expected_output` computes it exactly). ``rule="unbiased"`` bumps with probability
``p/8`` (``⌊8u⌋ < p``), makes the noise exactly symmetric and accepts a noise step only when its mirror
image would be accepted too, so that ``E[out | v] = v`` exactly for ``0 ≤ v ≤ 248``.

For comparison the module also has ordered dithering with an 8×8 Bayer matrix (:func:`bayer_dither`) and
Floyd–Steinberg error diffusion in exact integer arithmetic, fine enough to agree with the textbook float64
algorithm (:func:`floyd_steinberg`), and a Gaussian local
mean (:func:`local_mean`, the same filter as ``scipy.ndimage.gaussian_filter``) to measure what the eye
averages.

**No gradients.** Every quantiser here maps integers to integers and is piecewise constant in its input;
its derivative is zero almost everywhere and undefined at the thresholds, so none is offered or tested.
The smooth object is the *expectation* of the unbiased rule, the identity on ``[0, 248]``: that is the
justification for a "straight-through" gradient of 1, if one needs it. :func:`local_mean` is linear and
differentiable.

Conventions: images are ``uint8`` arrays ``(..., H, W, 3)`` (batch dimensions lead); the pixel position of
the gem is ``x`` = column and ``y`` = row, counted from ``origin`` (so a tile of a larger image can be
processed with the offsets it has in the full image). The jitter tables hold integer *levels*: ``u = j/N``
for ``j`` in ``0..N−1`` and table size ``N`` (1024 in the gem), which makes every comparison of the C code
exact integer arithmetic.

References: Bragg (1992), GG III, I.4, pp. 20–22, and its C code ``rgbvary.c``; Cychosz (1990), Graphics
Gems I, pp. 64–74 (jitter tables); Floyd & Steinberg (1976); Bayer (1973), "An optimum method for
two-level rendition of continuous-tone pictures".
"""

from __future__ import annotations

import math
from fractions import Fraction
from functools import lru_cache, partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, is_concrete

__all__ = [
    "TABLE_SIZE",
    "JitterTables",
    "jitter_tables",
    "glibc_rand",
    "c_jitter_tables",
    "jitter",
    "rgbvary",
    "truncate15",
    "bayer_dither",
    "BAYER8",
    "floyd_steinberg",
    "FS_UNIT",
    "expected_output",
    "local_mean",
]

TABLE_SIZE = 1024
"""The size of the gem's jitter tables (``JITTER_TABLE_SIZE`` in ``rgbvary.c``)."""

TOP = 248
"""The largest 15-bit level on the 8-bit scale (31 · 8)."""


class JitterTables(NamedTuple):
    """Cychosz's three jitter tables, as integer arrays of one power-of-two length ``N``.

    ``irand[i]`` in ``0..N−1`` scrambles the index; ``uranx[i]`` and ``urany[i]`` in ``0..N−1`` stand for
    the uniform numbers ``u = uranx[i]/N`` and ``urany[i]/N`` of the C code.
    """

    irand: jax.Array
    uranx: jax.Array
    urany: jax.Array


# --------------------------------------------------------------------------------------------
# jitter tables


def jitter_tables(key, size: int = TABLE_SIZE, *, balanced: bool = False) -> JitterTables:
    """Draw jitter tables from a ``jax.random`` key.

    Parameters
    ----------
    key : jax.random key
    size : int
        Table length ``N``, a power of two of at least 8 (the gem uses 1024).
    balanced : bool
        ``False`` (the gem's ``jitter_init``): every entry i.i.d. uniform on ``0..N−1``. ``True``: ``uranx``
        and ``urany`` are random *permutations* of ``0..N−1``, so each table holds every level exactly once
        (a stratified table); ``irand`` stays i.i.d.

    Returns
    -------
    JitterTables
        ``irand, uranx, urany``, each ``(N,)`` int32 with values in ``0..N−1``.

    Notes
    -----
    ``jitter_init`` of ``rgbvary.c`` fills the tables from the C library's ``rand() % 1024``, whose values
    depend on the platform; :func:`c_jitter_tables` reproduces them for glibc. Because the same ``N``
    numbers are reused all over the image, their *sampling error* shifts every local mean the same way
    (about ``8/√N`` levels of noise mean at noise level 2); balanced tables remove it.
    """
    size = _check_size(size)
    k1, k2, k3 = jax.random.split(key, 3)
    draw = lambda k: jax.random.randint(k, (size,), 0, size, dtype=jnp.int32)
    if balanced:
        perm = lambda k: jax.random.permutation(k, size).astype(jnp.int32)
        return JitterTables(draw(k3), perm(k1), perm(k2))
    return JitterTables(draw(k3), draw(k1), draw(k2))


def glibc_rand(n: int, seed: int = 1) -> list[int]:
    """The first ``n`` values of glibc's ``rand()`` after ``srand(seed)`` (default seed 1), in pure Python.

    glibc's default generator (``TYPE_3``) is an additive lagged Fibonacci generator
    ``r_i = r_{i−3} + r_{i−31} (mod 2³²)`` seeded by a Lehmer sequence ``r_i = 16807 r_{i−1} mod (2³¹ − 1)``;
    the first 310 values are discarded and each output is ``r_i >> 1``. ``srand`` takes an ``unsigned int``
    (``seed`` in ``0..2³²−1``; 0 acts as 1), stores it as an ``int32`` and runs the Lehmer step with Schrage's
    method in signed 32-bit arithmetic, which this model follows (it matters for seeds from 2³¹ up). Other C
    libraries (musl, MSVC, BSD) have other generators.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be a non-negative integer, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**32:
        raise ValueError(f"seed must be an unsigned 32-bit integer (0..2**32 - 1, as srand takes it), got {seed!r}")
    seed = int(seed) or 1
    word = seed - 2**32 if seed >= 2**31 else seed  # the int32 glibc stores
    r = [0] * 34
    r[0] = word & 0xFFFFFFFF
    for i in range(1, 31):
        hi = abs(word) // 127773 * (1 if word >= 0 else -1)  # C division truncates toward zero
        lo = word - 127773 * hi
        word = 16807 * lo - 2836 * hi
        if word < 0:
            word += 2147483647
        r[i] = word
    for i in range(31, 34):
        r[i] = r[i - 31]
    out = []
    i = 34
    while len(out) < n:
        r.append((r[i - 31] + r[i - 3]) & 0xFFFFFFFF)
        if i >= 344:
            out.append(r[i] >> 1)
        i += 1
    return out


def c_jitter_tables(seed: int = 1) -> JitterTables:
    """The tables that ``jitter_init()`` of ``rgbvary.c`` builds on a glibc system after ``srand(seed)``.

    ``jitter_init`` draws ``uranx`` first, then ``urany``, then ``irand``, each entry ``rand() % 1024``
    (``irand`` as ``(int)(1024 · (r % 1024)/1024.0)``, the same integer).
    """
    r = np.asarray(glibc_rand(3 * TABLE_SIZE, seed), dtype=np.int64) % TABLE_SIZE
    ux, uy, ir = r[:TABLE_SIZE], r[TABLE_SIZE : 2 * TABLE_SIZE], r[2 * TABLE_SIZE :]
    return JitterTables(*(jnp.asarray(t, jnp.int32) for t in (ir, ux, uy)))


def _check_size(size) -> int:
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 8 or size & (size - 1):
        raise ValueError(f"the table size must be a power of two of at least 8, got {size!r}")
    return int(size)


def _check_tables(tables) -> JitterTables:
    if not (isinstance(tables, tuple) and len(tables) == 3):
        raise ValueError("tables must be a JitterTables (irand, uranx, urany), e.g. from jitter_tables(key)")
    t = JitterTables(*(jnp.asarray(a) for a in tables))
    n = t.irand.shape[0] if t.irand.ndim == 1 else -1
    if any(a.ndim != 1 or a.shape[0] != n for a in t) or not all(jnp.issubdtype(a.dtype, jnp.integer) for a in t):
        raise ValueError(f"the three jitter tables must be 1-D integer arrays of one length, got shapes {[a.shape for a in t]}")
    _check_size(n)
    if is_concrete(*t):
        for name, a in zip(t._fields, t):
            a = np.asarray(a)
            if a.min() < 0 or a.max() >= n:
                raise ValueError(f"jitter table {name} must hold integers in 0..{n - 1}, got values in [{a.min()}, {a.max()}]")
    return JitterTables(*(a.astype(jnp.int32) for a in t))


def jitter(x, y, c, tables: JitterTables):
    """The gem's jitter lookups ``(jitterx, jittery)`` at pixel ``(x, y)`` and channel ``c``, as integer levels.

    Parameters
    ----------
    x, y, c : int arrays (broadcast together)
        Column, row and channel (0, 1, 2 for R, G, B: the ``s`` of the C macros).
    tables : JitterTables
        From :func:`jitter_tables` or :func:`c_jitter_tables`; length ``N``, mask ``M = N − 1``.

    Returns
    -------
    (jx, jy) : int32 arrays
        ``jx = uranx[(x + 4y + irand[(x + c) & M]) & M]`` and ``jy = urany[(y + 4x + irand[(y + c) & M]) & M]``;
        the C code's uniforms are ``jx/N`` and ``jy/N`` (GG III, I.4, p. 21; errata: ``urany`` in the
        second macro).
    """
    t = _check_tables(tables)
    m = t.irand.shape[0] - 1
    x, y, c = (jnp.asarray(a, jnp.int32) for a in (x, y, c))
    jx = t.uranx[(x + 4 * y + t.irand[(x + c) & m]) & m]
    jy = t.urany[(y + 4 * x + t.irand[(y + c) & m]) & m]
    return jx, jy


# --------------------------------------------------------------------------------------------
# the filters


def _check_image(img, name: str = "img") -> jax.Array:
    if not hasattr(img, "dtype"):
        img = np.asarray(img)
    if img.dtype != np.uint8:
        raise ValueError(f"{name} must be a uint8 image (..., H, W, 3), got dtype {img.dtype}")
    img = jnp.asarray(img)
    if img.ndim < 3 or img.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., H, W, 3), got {tuple(img.shape)}")
    return img


def _check_noise(noise_level) -> int:
    if isinstance(noise_level, (np.ndarray, jax.Array)) and noise_level.ndim == 0 and np.issubdtype(noise_level.dtype, np.integer):
        noise_level = int(noise_level)
    if isinstance(noise_level, bool) or not isinstance(noise_level, (int, np.integer)) or not 0 <= noise_level <= 8:
        raise ValueError(f"noise_level must be an integer in 0..8, got {noise_level!r}")
    return int(noise_level)


def _check_origin(origin):
    """``origin`` as a pair of int32 scalars; concrete values must be integers that fit in an int32."""
    if not (isinstance(origin, (tuple, list)) and len(origin) == 2):
        raise ValueError(f"origin must be a pair (x, y) of integers, got {origin!r}")
    out = []
    for o in origin:
        if isinstance(o, jax.core.Tracer):
            if not jnp.issubdtype(o.dtype, jnp.integer) or o.ndim:
                raise ValueError(f"origin must hold integer scalars, got a traced {o.dtype} of shape {o.shape}")
            out.append(o.astype(jnp.int32))
            continue
        a = np.asarray(o)
        if a.ndim or a.dtype == bool or not np.issubdtype(a.dtype, np.integer) or not -(2**31) <= int(a) < 2**31:
            raise ValueError(f"origin must be a pair (x, y) of int32 integers, got {origin!r}")
        out.append(jnp.asarray(int(a), jnp.int32))
    return tuple(out)


def _positions(shape, origin):
    h, w = shape[-3], shape[-2]
    y = jnp.asarray(origin[1], jnp.int32) + jnp.arange(h, dtype=jnp.int32)[:, None, None]
    x = jnp.asarray(origin[0], jnp.int32) + jnp.arange(w, dtype=jnp.int32)[None, :, None]
    c = jnp.arange(3, dtype=jnp.int32)[None, None, :]
    return x, y, c


def _noise_k(j, n: int, size: int, symmetric: bool):
    """``k = ⌊2n·j/N + ½⌋`` in ``0..2n`` (the C code's rounding); mirrored about ``j = N/2`` if ``symmetric``."""
    k = (2 * n * j + size // 2) // size
    if symmetric:
        k = jnp.where(j < size // 2, k, 2 * n - (2 * n * (size - 1 - j) + size // 2) // size)
    return k


@partial(jax.jit, static_argnames=("rule",))
def _rgbvary(img, noise_level, tables, origin, rule):
    size = tables.irand.shape[0]
    x, y, c = _positions(img.shape, origin)
    jx, jy = jitter(x, y, c, tables)
    v = img.astype(jnp.int32)
    p = v & 7
    n = noise_level
    if rule == "book":
        v1 = v + 8 * (p <= (9 * jx) // size)  # q = (int)(u * 9.0): 0..8, nine values
        t = v1 + 8 * (_noise_k(jy, n, size, False) - n)
        v2 = jnp.where((t >= 0) & (t <= 255), t, v1) & 0xF8
        out = jnp.where(v < TOP, v2, v)  # v >= 248 passes through unmasked
        return jnp.where(n == 0, v & 0xF8, out).astype(jnp.uint8)  # noise 0: the mask alone
    # unbiased: P(+8) = p/8 exactly, symmetric noise (none for n = 0), symmetric acceptance
    vq = jnp.minimum((v & 0xF8) + 8 * ((8 * jx) // size < p), TOP)
    d = 8 * (_noise_k(jy, n, size, True) - n)
    ok = jnp.abs(d) <= jnp.minimum(vq, TOP - vq)
    return jnp.where(ok, vq + d, vq).astype(jnp.uint8)


def rgbvary(img, noise_level: int, tables: JitterTables, *, rule: str = "book", origin=(0, 0)) -> jax.Array:
    """Bragg's colour reduction filter: 24-bit RGB to 15 significant bits with position-keyed jitter.

    Parameters
    ----------
    img : uint8 array (..., H, W, 3)
        RGB image(s); pixel ``[..., r, col, :]`` is the gem's ``(x, y) = (origin[0] + col, origin[1] + r)``.
    noise_level : int
        0..8, the gem's "noise level": noise steps of 8 in ``−8n..8n``; 2 is the gem's advice. May be traced
        (an int32 scalar) under ``jit``; it is checked only when concrete: a traced value outside 0..8 raises
        nothing and is used in the same formula (steps up to ``±8n``; a negative ``n`` flips the noise).
    tables : JitterTables
        From :func:`jitter_tables` (a key) or :func:`c_jitter_tables` (the C code's glibc tables).
    rule : {"book", "unbiased"}
        ``"book"`` reproduces ``rgbvary.c`` bit for bit: with noise 0 only ``v & 0xF8``; otherwise, for each
        channel with ``v < 248``: ``p = v mod 8``, ``q = ⌊9u_x⌋``, ``v += 8`` if ``p ≤ q``, noise
        ``δ = 8(⌊2n·u_y + ½⌋ − n)`` kept only if ``0 ≤ v + δ ≤ 255``, then ``v & 0xF8``; channels with
        ``v ≥ 248`` are returned **unchanged** (their low bits are not cleared). ``"unbiased"``: ``v += 8`` if
        ``⌊8u_x⌋ < p`` (probability ``p/8``), the result capped at 248, noise of the same law made exactly
        symmetric, kept only if ``|δ|`` fits on both sides of the level in ``0..248``; every output is a
        multiple of 8 and ``E[out | v] = v`` for ``0 ≤ v ≤ 248`` (``= 248`` above).
    origin : (int, int)
        ``(x, y)`` of the image's top-left pixel, int32 integers (may be traced integer scalars); anything else
        raises ``ValueError``. Sums ``x + 4y`` wrap around in int32 as in C.

    Returns
    -------
    uint8 array, the shape of ``img``.

    Notes
    -----
    GG III, I.4, pp. 20–22. The book rule's expected output is *not* ``v`` (see :func:`expected_output`):
    ``P(+8) = (9 − p)/9`` falls as ``p`` grows, a sawtooth of +8 … −5.2 levels around ``v``. The map is
    piecewise constant in ``v`` (no useful gradient). Under ``jit`` the tables' values cannot be checked:
    out-of-range entries are clamped by JAX's gather. The noise is zero-mean only up to the tables' rounding
    (exactly for ``n`` = 1, 2, 4, 8; ``−1/64`` to ``−3/64`` of a level for 3, 5, 6, 7).
    """
    img = _check_image(img)
    n = noise_level if isinstance(noise_level, jax.core.Tracer) else _check_noise(noise_level)
    if rule not in ("book", "unbiased"):
        raise ValueError(f"rule must be 'book' or 'unbiased', got {rule!r}")
    t = _check_tables(tables)
    return _rgbvary(img, jnp.asarray(n, jnp.int32), t, _check_origin(origin), rule)


def truncate15(img) -> jax.Array:
    """Plain truncation to 15 bits, ``v & 0xF8`` per channel (what the gem calls the typical solution).

    Parameters
    ----------
    img : uint8 array (..., H, W, 3) or any uint8 array

    Returns
    -------
    uint8 array of the same shape; ``E[out] = v − (v mod 8)``: 3.5 levels too dark on average.
    """
    if not hasattr(img, "dtype") or img.dtype != np.uint8:
        raise ValueError(f"img must be a uint8 array, got {getattr(img, 'dtype', type(img).__name__)}")
    return jnp.bitwise_and(jnp.asarray(img), jnp.uint8(0xF8))


def _bayer(n: int) -> np.ndarray:
    b = np.zeros((1, 1), np.int32)
    while b.shape[0] < n:
        b = np.block([[4 * b, 4 * b + 2], [4 * b + 3, 4 * b + 1]])
    return b


BAYER8 = _bayer(8)
"""The 8×8 Bayer index matrix (values 0..63, each once); ``BAYER8[y % 8, x % 8]`` is the threshold rank."""


@jax.jit
def _bayer_dither(img, origin):
    x, y, _ = _positions(img.shape, origin)
    b = jnp.asarray(BAYER8)[y % 8, x % 8]
    v = jnp.minimum(img.astype(jnp.int32), TOP)
    return ((v & 0xF8) + 8 * (b + 8 * (v & 7) >= 64)).astype(jnp.uint8)


def bayer_dither(img, *, origin=(0, 0)) -> jax.Array:
    """Ordered dithering to the 32 levels ``0, 8, …, 248`` with the 8×8 Bayer matrix.

    A channel ``v = 8a + p`` (``v`` capped at 248) becomes ``8a + 8`` where ``BAYER8[y % 8, x % 8] ≥ 64 − 8p``,
    else ``8a``: on every aligned 8×8 tile exactly ``8p`` of the 64 pixels go up, so the tile's mean is ``v``
    exactly (for ``v ≤ 248``).

    Parameters
    ----------
    img : uint8 array (..., H, W, 3)
    origin : (int, int), the ``(x, y)`` of the top-left pixel (int32 integers, as for :func:`rgbvary`).

    Returns
    -------
    uint8 array of the same shape, multiples of 8.
    """
    img = _check_image(img)
    return _bayer_dither(img, _check_origin(origin))


def _fs_shares(e):
    """Split the integer error ``e`` into the 7/16, 3/16, 5/16 and 1/16 shares, conserving it exactly."""
    a7, a3, a5 = (7 * e) >> 4, (3 * e) >> 4, (5 * e) >> 4
    return a7, a3, a5, e - a7 - a3 - a5


FS_UNIT = 1 << 16
"""Floyd–Steinberg's fixed point: errors are integers in units of ``1/FS_UNIT`` of a level."""


@jax.jit
def _floyd_steinberg(img):
    # work in units of 2**-16 level: t = FS_UNIT v + carried error; quantise by rounding t / (8 FS_UNIT) to 0..31.
    # |t| < 2**25, so int32 holds every step; the floored shares err by < 2**-16 level each
    v16 = FS_UNIT * jnp.minimum(img.astype(jnp.int32), TOP)  # (..., H, W, 3)
    v16 = jnp.moveaxis(v16, (-3, -2), (0, 1))  # (H, W, ..., 3)
    zero = jnp.zeros(v16.shape[2:], jnp.int32)

    def row(below, vrow):  # below: (W, ..., 3) error carried down from the previous row
        def pixel(right, t0):
            t = t0 + right
            level = jnp.clip((t + 4 * FS_UNIT) >> 19, 0, 31)
            e = t - 8 * FS_UNIT * level
            a7, a3, a5, a1 = _fs_shares(e)
            return a7, (level, a3, a5, a1)

        _, (level, a3, a5, a1) = jax.lax.scan(pixel, zero, vrow + below)
        # the next row: pixel x gets 3/16 from x + 1, 5/16 from x, 1/16 from x − 1 (errors off the edge are lost)
        nxt = a5 + jnp.concatenate([a3[1:], zero[None]]) + jnp.concatenate([zero[None], a1[:-1]])
        return nxt, level

    _, levels = jax.lax.scan(row, jnp.zeros(v16.shape[1:], jnp.int32), v16)
    return jnp.moveaxis(8 * levels, (0, 1), (-3, -2)).astype(jnp.uint8)


def floyd_steinberg(img) -> jax.Array:
    """Floyd–Steinberg error diffusion to the 32 levels ``0, 8, …, 248``, per channel, in exact integers.

    Raster order (left to right, top to bottom, no serpentine). Values above 248 are first capped at 248 (the
    top level), which keeps the error from winding up in white areas. Each pixel goes to the nearest level
    (ties up). The carried error is an integer in units of ``2⁻¹⁶`` of a level (:data:`FS_UNIT`), split into
    the shares 7/16 (right), 3/16 (below left), 5/16 (below), 1/16 (below right) with floor division, the last
    share taking the remainder (at most ``3·2⁻¹⁶`` level off), so that no error is created or lost inside the
    image; shares that fall off the image are dropped. At this precision the output agrees with the textbook
    float64 algorithm pixel for pixel on the test images (a coarser unit, 1/16 of a level, distorts the
    weights of small errors and changed 15–19 % of the pixels).

    Parameters
    ----------
    img : uint8 array (..., H, W, 3)

    Returns
    -------
    uint8 array of the same shape, multiples of 8. Integer arithmetic: identical on every platform.

    Notes
    -----
    Floyd & Steinberg (1976). The recursion is sequential in raster order; here it is two nested
    ``lax.scan`` loops (rows, then pixels of a row, all channels and batch images at once).
    """
    img = _check_image(img)
    return _floyd_steinberg(img)


# --------------------------------------------------------------------------------------------
# the exact expectation


def _level_counts(values) -> dict[int, int]:
    out: dict[int, int] = {}
    for k in values:
        out[k] = out.get(k, 0) + 1
    return out


def expected_output(v: int, noise_level: int, rule: str = "book", size: int = TABLE_SIZE) -> Fraction:
    """The exact expectation of one channel's output, ``E[out | v]``, over uniformly random table entries.

    The bump uses ``u_x = j/N`` and the noise ``u_y = j'/N`` with ``j, j'`` independent and uniform on
    ``0..N−1`` (the two come from different tables), so the expectation is a finite sum, computed here in
    exact rationals with :class:`fractions.Fraction`. Pure Python; for tests and for the chapter's tables.

    Parameters
    ----------
    v : int, 0..255
    noise_level : int, 0..8
    rule : {"book", "unbiased"}
    size : int, table length ``N`` (a power of two)

    Returns
    -------
    Fraction
        For the book rule with ``n > 0`` and ``8 ≤ v ≤ 247 − 8(n + 1)`` (no noise rejected) it is
        ``v − p + 8 · #{j : ⌊9j/N⌋ ≥ p}/N``; with ``N = 1024`` that is ``v + 8, v + 6.11, …, v − 5.23`` for
        ``p = 0..7``. For the unbiased rule it is ``v`` for every ``v ≤ 248``.
    """
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v <= 255:
        raise ValueError(f"v must be an integer in 0..255, got {v!r}")
    n = _check_noise(noise_level)
    size = _check_size(size)
    if rule not in ("book", "unbiased"):
        raise ValueError(f"rule must be 'book' or 'unbiased', got {rule!r}")
    return _expected(int(v), n, rule, size)


@lru_cache(maxsize=None)
def _bump_count(p: int, rule: str, size: int) -> int:
    """How many of the ``size`` table levels ``j`` bump a remainder ``p``: ``⌊9j/N⌋ ≥ p`` (book), ``⌊8j/N⌋ < p``."""
    if rule == "book":
        return sum(1 for j in range(size) if p <= (9 * j) // size)
    return sum(1 for j in range(size) if (8 * j) // size < p)


@lru_cache(maxsize=None)
def _noise_counts(n: int, symmetric: bool, size: int) -> tuple[tuple[int, int], ...]:
    """``(k, count)`` of the noise steps ``k`` over the ``size`` table levels (see :func:`_noise_k`)."""
    if n == 0:
        return ((0, size),)
    rnd = lambda j: (2 * n * j + size // 2) // size
    k = (lambda j: rnd(j) if j < size // 2 else 2 * n - rnd(size - 1 - j)) if symmetric else rnd
    return tuple(sorted(_level_counts(k(j) for j in range(size)).items()))


@lru_cache(maxsize=None)
def _expected(v: int, n: int, rule: str, size: int) -> Fraction:
    p = v % 8
    up = _bump_count(p, rule, size)
    if rule == "book":
        if n == 0:
            return Fraction(v & 0xF8)
        if v >= TOP:
            return Fraction(v)
        total = 0
        for bump, pb in ((1, up), (0, size - up)):
            v1 = v + 8 * bump
            for k, pk in _noise_counts(n, False, size):
                t = v1 + 8 * (k - n)
                total += pb * pk * ((t if 0 <= t <= 255 else v1) & 0xF8)
        return Fraction(total, size * size)
    total = 0
    for bump, pb in ((1, up), (0, size - up)):
        vq = min((v & 0xF8) + 8 * bump, TOP)
        for k, pk in _noise_counts(n, True, size):
            d = 8 * (k - n)
            total += pb * pk * (vq + d if abs(d) <= min(vq, TOP - vq) else vq)
    return Fraction(total, size * size)


# --------------------------------------------------------------------------------------------
# local means


def _gauss_taps(sigma: float, truncate: float = 4.0) -> np.ndarray:
    r = int(truncate * sigma + 0.5)
    x = np.arange(-r, r + 1, dtype=np.float64)
    w = np.exp(-0.5 * (x / sigma) ** 2)
    return w / w.sum()


@partial(jax.jit, static_argnames=("sigma", "axes"))
def _local_mean(img, sigma, axes):
    w = _gauss_taps(sigma)
    r = len(w) // 2
    out = img
    for ax in axes:
        if out.shape[ax] <= r:
            raise ValueError(f"local_mean needs more than {r} pixels along axis {ax} for sigma = {sigma}, got {out.shape[ax]}")
        pad = [(0, 0)] * out.ndim
        pad[ax] = (r, r)
        p = jnp.pad(out, pad, mode="symmetric")  # scipy.ndimage's "reflect": d c b a | a b c d | d c b a
        n = out.shape[ax]
        out = sum(jnp.asarray(w[i], out.dtype) * jax.lax.slice_in_dim(p, i, i + n, axis=ax) for i in range(len(w)))
    return out


def local_mean(img, sigma: float, *, channel_axis: int | None = -1) -> jax.Array:
    """Gaussian local mean of an image: what an eye (or a viewer far enough away) averages.

    The same filter as ``scipy.ndimage.gaussian_filter(img, (sigma, sigma, 0))`` (taps to ``4σ``, boundary
    mode ``"reflect"``), applied along the two image axes.

    Parameters
    ----------
    img : array (..., H, W, C) or (..., H, W) with ``channel_axis=None``
        Integers are promoted to the default float; float32 and float64 are kept.
    sigma : float, > 0, in pixels (static).

    Returns
    -------
    float array of the same shape. Linear in ``img``, hence differentiable.
    """
    if isinstance(sigma, bool) or not (isinstance(sigma, (int, float, np.floating, np.integer)) and math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be a positive number of pixels, got {sigma!r}")
    x = as_float(img, "img")
    if channel_axis is None:
        if x.ndim < 2:
            raise ValueError(f"img must have shape (..., H, W), got {tuple(x.shape)}")
        axes = (x.ndim - 2, x.ndim - 1)
    else:
        if x.ndim < 3:
            raise ValueError(f"img must have shape (..., H, W, C), got {tuple(x.shape)}")
        ca = channel_axis % x.ndim
        if ca != x.ndim - 1:
            raise ValueError("channel_axis must be the last axis (-1) or None")
        axes = (x.ndim - 3, x.ndim - 2)
    return _local_mean(x, float(sigma), axes)
