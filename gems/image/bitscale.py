"""Table-driven reduction of packed 1-bit images (GG III, I.3, Schumacher's bitmap scaling).

A fax page is a 1-bit image, packed eight pixels to a byte with the leftmost pixel in the most significant
bit (:mod:`gems.image.bitpack`). To shrink it by ``k/8`` horizontally, Schumacher lets every source byte
index a 256-entry **lookup table** (LUT) that holds the ``k`` output pixels for those eight input pixels; the
``k``-bit entries are shifted into an accumulator and written out a byte at a time. Vertically, whole
scanlines are kept or skipped (``k`` of every 8). Anything that depends only on the eight pixels of a byte
comes free with the table:

* **subsampling** (keep ``k`` of the 8 pixels), or a **filter**: output pixel ``j`` is black when a weighted
  share of the input pixels is black, :math:`o_j = [\\sum_p w_{jp} b_p \\ge t \\sum_p w_{jp}]`
  (:func:`make_lut`);
* **photometric inversion**: store the complemented entries (``invert=True``);
* **mirroring**: store each entry with its ``k`` bits reversed and read the bytes right to left
  (``reverse=True``); with the rows read bottom-up that is a 180° rotation (:func:`rotate180`).

A 16-bit table (65 536 entries, ``n = 16`` input pixels) gives sixteenths: the gem's 7/16.

The three tables of the gem's ``bitmap.c`` are reproduced bit for bit by :func:`gem_lut` from the weight
matrices :func:`gem_weights` (the 6/8 table subsamples, the 3/8 table is a weighted majority of four
overlapping pixels, the 7/16 table subsamples and ORs two pixel pairs). The reduction itself is
:func:`scale_bitmap`, vectorised (table look-up, unpack the entries, pack again), with the gem's streaming
accumulator as :func:`scale_rows_scan` (a ``lax.scan``). Unlike the C code, **both keep the scanline's tail**:
the pixels of a last, partial byte, and the bits left in the accumulator at the end of a row (the gem's text
says they are "flushed"; ``bitmap.c`` drops them). :func:`c_model_scale` and :func:`c_model_rotate180` are
pure-Python models of ``bitmap.c`` as published, bugs included, for the tests and the chapter.

Exact integer arithmetic throughout; jit/vmap-able (batch dimensions lead); no gradients (Boolean maths).
Packed rows may be ``uint8`` or ``uint32`` words; the result uses the input's word type.

References: Schumacher (1992), "Optimization of bitmap scaling operations", GG III, I.3, pp. 17-19 and
``bitmap.c`` (pp. 425-428).
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import is_concrete
from gems.image.bitpack import pack_bits, unpack_bits, word_bits

__all__ = [
    "GEM_ROWS",
    "gem_weights",
    "gem_lut",
    "subsample_weights",
    "make_lut",
    "kept_rows",
    "scale_bitmap",
    "scale_rows_scan",
    "rotate180",
    "c_model_scale",
    "c_model_rotate180",
]

#: Scanlines kept by ``bitmap.c``: ``(period, residues)``; row ``y`` is kept when ``y % period`` is listed.
GEM_ROWS = {"6/8": (4, (0, 1, 3)), "3/8": (8, (1, 4, 7)), "7/16": (16, (1, 3, 5, 8, 10, 12, 14))}

_K_N = {"6/8": (6, 8), "3/8": (3, 8), "7/16": (7, 16)}


def gem_weights(name: str) -> np.ndarray:
    """The weight matrix ``(k, n)`` of one of ``bitmap.c``'s tables (``"6/8"``, ``"3/8"`` or ``"7/16"``).

    Row ``j`` weighs the ``n`` input pixels (leftmost first) for output pixel ``j`` (leftmost first); with
    threshold 1/2, :func:`make_lut` turns them into the C tables bit for bit:

    * ``6/8``: output pixels 0-5 copy input pixels 0, 2, 3, 4, 6, 7 (pixels 1 and 5 are dropped);
    * ``3/8``: weights (2, 3, 2, 1) on pixels 0-3, (1, 2, 2, 1) on 2-5, (1, 2, 2, 3) on 4-7; black when at
      least half the weight is black;
    * ``7/16``: copies of pixels 1, 3, 5, 10, 12 and OR of the pairs (7, 8) and (14, 15).
    """
    if name not in _K_N:
        raise ValueError(f"name must be one of {sorted(_K_N)}, got {name!r}")
    k, n = _K_N[name]
    w = np.zeros((k, n), np.int64)
    if name == "6/8":
        for j, p in enumerate((0, 2, 3, 4, 6, 7)):
            w[j, p] = 1
    elif name == "3/8":
        w[0, 0:4] = (2, 3, 2, 1)
        w[1, 2:6] = (1, 2, 2, 1)
        w[2, 4:8] = (1, 2, 2, 3)
    else:
        for j, ps in enumerate(((1,), (3,), (5,), (7, 8), (10,), (12,), (14, 15))):
            w[j, list(ps)] = 1
    return w


def subsample_weights(k: int, n: int = 8) -> np.ndarray:
    """One-hot weights that keep pixel ``floor((2j + 1) n / (2k))`` for output pixel ``j`` (plain subsampling)."""
    _check_kn(k, n)
    w = np.zeros((k, n), np.int64)
    w[np.arange(k), ((2 * np.arange(k) + 1) * n) // (2 * k)] = 1
    return w


def _check_kn(k, n):
    if n not in (8, 16):
        raise ValueError(f"a table reads n = 8 or 16 input pixels, got n = {n!r}")
    if int(k) != k or not 1 <= k <= n:
        raise ValueError(f"k must be an integer in 1..{n} (output pixels per {n} input pixels), got {k!r}")


def _reverse_k(v: np.ndarray, k: int) -> np.ndarray:
    out = np.zeros_like(v)
    for j in range(k):
        out |= ((v >> j) & 1) << (k - 1 - j)
    return out


def make_lut(weights, threshold: float = 0.5, invert: bool = False, reverse: bool = False) -> jax.Array:
    """Build a reduction table from a weight matrix: output pixel ``j`` = [black share ≥ threshold].

    Parameters
    ----------
    weights : array_like, shape (k, n)
        Non-negative weights, ``n = 8`` (a byte table, 256 entries) or ``16`` (65 536 entries); row ``j``
        belongs to output pixel ``j``, column ``p`` to input pixel ``p``, both leftmost first. Every row needs
        a positive weight.
    threshold : float in (0, 1]
        Output pixel ``j`` is 1 when :math:`\\sum_p w_{jp} b_p \\ge t \\sum_p w_{jp}` (compared exactly in
        rationals for integer weights and ``t = 1/2``, in float64 otherwise).
    invert : bool
        Complement every entry (photometric inversion for free).
    reverse : bool
        Reverse the ``k`` output bits of every entry; used with the bytes read right to left, the table
        mirrors the reduced image.

    Returns
    -------
    jax.Array, shape (2**n,), uint8 (k <= 8) or uint16
        Entry ``i``: the ``k`` output pixels for the input pixels of ``i`` (MSB = leftmost), right-aligned,
        leftmost output pixel in bit ``k - 1``.

    Notes
    -----
    A compile-time construction (plain NumPy), as in the gem; the tables are constants of the jitted code.
    """
    w = np.asarray(weights)
    if w.ndim != 2:
        raise ValueError(f"weights must have shape (k, n), got {w.shape}")
    k, n = w.shape
    _check_kn(k, n)
    if not np.all(np.isfinite(w)) or np.any(w < 0) or np.any(w.sum(axis=1) <= 0):
        raise ValueError("weights must be finite and non-negative, with a positive weight in every row")
    if not 0 < threshold <= 1:
        raise ValueError(f"threshold must lie in (0, 1], got {threshold!r}")
    i = np.arange(2**n, dtype=np.int64)
    pix = (i[:, None] >> (n - 1 - np.arange(n))) & 1  # (2**n, n), leftmost pixel first
    if np.issubdtype(w.dtype, np.integer) and threshold == 0.5:
        on = 2 * (pix @ w.T) >= w.sum(axis=1)
    else:
        on = pix @ w.T.astype(np.float64) >= threshold * w.sum(axis=1).astype(np.float64)
    v = (on.astype(np.int64) << (k - 1 - np.arange(k))).sum(axis=1)
    if invert:
        v = v ^ ((1 << k) - 1)
    if reverse:
        v = _reverse_k(v, k)
    return jnp.asarray(v.astype(np.uint8 if k <= 8 else np.uint16))


def gem_lut(name: str, invert: bool = False, reverse: bool = False) -> jax.Array:
    """``bitmap.c``'s table ``redux_6_of_8``, ``redux_3_of_8`` or ``redux_7_of_16`` (``name`` "6/8", "3/8", "7/16")."""
    return make_lut(gem_weights(name), 0.5, invert=invert, reverse=reverse)


def kept_rows(height: int, rows) -> np.ndarray:
    """Indices of the scanlines kept: ``rows = (period, residues)`` keeps ``y`` with ``y % period`` in residues."""
    period, residues = rows
    if int(period) != period or period < 1 or not all(0 <= r < period for r in residues) or not residues:
        raise ValueError(f"rows must be (period, residues) with residues in [0, period), got {rows!r}")
    y = np.arange(int(height))
    return y[np.isin(y % period, np.asarray(residues))]


def _units(packed, width, n):
    """Rows of packed words → the table's index units (bytes, or big-endian 16-bit pairs), zero-padded."""
    bits = unpack_bits(packed, width)
    m = -(-width // n)
    return pack_bits(bits, jnp.uint8 if n == 8 else jnp.uint16)[..., :m] if width else bits[..., :0]


def _table_shape(lut, k):
    lut = jnp.asarray(lut)
    if lut.ndim != 1 or lut.shape[0] not in (256, 65536):
        raise ValueError(f"lut must have shape (256,) or (65536,), got {lut.shape}")
    if not jnp.issubdtype(lut.dtype, jnp.integer):
        raise ValueError(f"lut must hold integers (k-bit entries), got dtype {lut.dtype}")
    n = 8 if lut.shape[0] == 256 else 16
    _check_kn(k, n)
    if is_concrete(lut):
        v = np.asarray(lut)
        if v.min() < 0 or v.max() >= 2**k:
            raise ValueError(f"lut entries must be k-bit numbers in [0, {2**k - 1}] for k = {k}, got [{v.min()}, {v.max()}]")
    return lut, n


def _check_packed(packed, width):
    arr = jnp.asarray(packed)
    if arr.ndim < 2:
        raise ValueError(f"packed must have shape (..., H, n_words), got {arr.shape}")
    b = word_bits(arr.dtype)
    if arr.dtype == jnp.uint16:
        raise ValueError("packed rows must be uint8 or uint32 words")
    if int(width) != width or not 0 < width <= arr.shape[-1] * b:
        raise ValueError(f"width must be an integer in [1, {arr.shape[-1] * b}], got {width!r}")
    return arr, b


def scale_bitmap(packed, width: int, lut, k: int, rows=None, out_width: int | None = None) -> jax.Array:
    """Reduce a packed 1-bit image through a lookup table, keeping the scanline tails.

    Parameters
    ----------
    packed : array_like, shape (..., H, m), uint8 or uint32
        MSB-first packed rows of ``width`` pixels (``m >= ceil(width / B)``); batch dimensions lead.
    width : int
        Source pixels per row ``W``.
    lut : array_like, shape (256,) or (65536,), integer
        A table from :func:`make_lut` / :func:`gem_lut`: ``n = 8`` or ``16`` input pixels per entry, each entry a
        ``k``-bit number. Outside ``jit`` a wider entry raises ``ValueError``; a table traced under ``jit``
        cannot be checked, and only the low ``k`` bits of each entry are used.
    k : int
        Output pixels per entry, ``1 <= k <= n``.
    rows : (period, residues) or None
        Scanlines to keep (:func:`kept_rows`); ``None`` keeps them all (a horizontal-only reduction).
    out_width : int, optional
        Output pixels per row; default ``ceil(W k / n)``, the source width scaled by ``k / n`` and rounded up
        (the bits past it come from the zero padding of the last unit and are dropped).

    Returns
    -------
    jax.Array, shape (..., H', ceil(out_width / B)), the input's word type
        ``H'`` kept rows of ``out_width`` pixels, zero padding bits after each row's tail.

    Notes
    -----
    The row is cut into ``ceil(W / n)`` table units (the last one padded with 0 pixels), each unit gives its
    ``k`` entry bits, and the bits are concatenated and packed: the same bits as the gem's accumulator
    (:func:`scale_rows_scan`) including the final flush. Exact; jit/vmap-able (``width``, ``k``, ``rows`` and
    ``out_width`` are static); no gradients (Boolean maths).
    """
    arr, _ = _check_packed(packed, width)
    lut, n = _table_shape(lut, k)
    full = k * (-(-int(width) // n))
    if out_width is None:
        out_width = -(-int(width) * int(k) // n)
    if int(out_width) != out_width or not 1 <= out_width <= full:
        raise ValueError(f"out_width must be an integer in [1, {full}], got {out_width!r}")
    if rows is not None:
        arr = arr[..., kept_rows(arr.shape[-2], rows), :]
    return _scale(arr, int(width), lut, int(k), int(out_width))


@partial(jax.jit, static_argnums=(1, 3, 4))
def _scale(arr, width, lut, k, out_width):
    n = 8 if lut.shape[0] == 256 else 16
    units = _units(arr, width, n)
    vals = lut[units.astype(jnp.int32)].astype(jnp.uint32)
    bits = (vals[..., None] >> jnp.arange(k - 1, -1, -1, dtype=jnp.uint32)) & 1
    bits = bits.reshape(bits.shape[:-2] + (bits.shape[-2] * k,))[..., :out_width]  # explicit size: H may be 0
    return pack_bits(bits, arr.dtype)


def scale_rows_scan(units, lut, k: int) -> jax.Array:
    """The gem's accumulator, step by step: a ``lax.scan`` over the table units of every row, with the flush.

    Parameters
    ----------
    units : array_like, shape (..., U), uint8 (a byte table) or uint16 (a 16-bit table, big-endian pixel
        order: the leftmost pixel is bit 15)
        The source rows cut into table units.
    lut, k
        As in :func:`scale_bitmap`.

    Returns
    -------
    jax.Array, shape (..., ceil(U k / n)), the units' dtype
        Output words of ``n`` bits: after each unit, ``buf = (buf << k) | lut[unit]``; whenever the ``nbits``
        held reach ``n`` the top ``n`` are written; at the end of the row the ``nbits`` left over are shifted
        into position and written (the flush the C code omits). Equals :func:`scale_bitmap`'s bits.
        A table traced under ``jit`` is not checked: entries wider than ``k`` bits then corrupt the
        neighbouring output bits (outside ``jit`` they raise ``ValueError``).
    """
    lut, n = _table_shape(lut, k)
    u = jnp.asarray(units)
    if u.dtype != (jnp.uint8 if n == 8 else jnp.uint16) or u.ndim < 1:
        raise ValueError(f"units must be (..., U) {'uint8' if n == 8 else 'uint16'} for a {2**n}-entry table")
    return _scan(u, lut, int(k))


@partial(jax.jit, static_argnums=(2,))
def _scan(u, lut, k):
    n = 8 if lut.shape[0] == 256 else 16
    m = u.shape[-1]
    mask = jnp.uint32((1 << n) - 1)

    def step(carry, unit):
        buf, nbits = carry
        buf = (buf << k) | lut[unit.astype(jnp.int32)].astype(jnp.uint32)
        nbits = nbits + k
        emit = nbits >= n
        word = (buf >> jnp.where(emit, nbits - n, 0).astype(jnp.uint32)) & mask
        nbits = jnp.where(emit, nbits - n, nbits)
        buf = buf & ((jnp.uint32(1) << nbits.astype(jnp.uint32)) - 1)  # keep only the bits still held
        return (buf, nbits), word

    def row(r):
        (buf, nbits), words = jax.lax.scan(step, (jnp.uint32(0), jnp.int32(0)), r)
        flush = (buf << (n - nbits).astype(jnp.uint32)) & mask
        return words, flush

    flat = u.reshape((-1, m))
    words, flush = jax.vmap(row)(flat)
    # which steps emit is fixed by k and n alone: a static gather compacts them
    emits = [s for s in range(m) if (k * (s + 1)) // n > (k * s) // n]
    out = words[:, np.asarray(emits, np.int64)] if emits else words[:, :0]
    if (k * m) % n:
        out = jnp.concatenate([out, flush[:, None]], axis=1)
    return out.astype(u.dtype).reshape(u.shape[:-1] + (out.shape[-1],))


def rotate180(packed, width: int) -> jax.Array:
    """Rotate a packed 1-bit image by 180°: rows bottom-up, each row mirrored with its tail kept.

    ``packed`` (..., H, m) uint8 or uint32 of ``width`` pixels per row; returns the same shape. The result is
    that of the gem's method (reverse the word order and every word's bits through ``bit_reverse_byte``,
    :func:`gems.image.bitpack.mirror_rows`) followed by a shift that moves the padding back to the end of the
    row, which ``bitmap.c`` omits (it handles whole bytes only); it is computed here by unpacking, flipping and
    repacking.
    """
    arr, b = _check_packed(packed, width)
    bits = unpack_bits(arr, width)[..., ::-1, ::-1]
    out = pack_bits(bits, arr.dtype)
    return jnp.pad(out, [(0, 0)] * (out.ndim - 1) + [(0, arr.shape[-1] - out.shape[-1])])


# --------------------------------------------------------------------------------------------------------
# Pure-Python models of bitmap.c as published (GG III, pp. 425-428), for tests and the chapter.


def c_model_scale(
    src, xsize: int, name: str, cast_bug: bool = False, little_endian: bool = False, bitbuf0: int = 0
) -> np.ndarray:
    """What ``scale_bitmap_6_of_8`` / ``_3_of_8`` / ``_7_of_16`` of ``bitmap.c`` write, modelled in Python.

    Parameters
    ----------
    src : array_like, shape (H, yspan), uint8
        The source rows as bytes (``yspan >= xsize / 8``).
    xsize : int
        Pixels per source row.
    name : "6/8", "3/8" or "7/16"
    cast_bug : bool
        7/16 only: model ``*dp++ = (unsigned short) bitbuf >> (bits - 16)``, a tempting "clean-up" of the line
        (the cast binds tighter than the shift, so the top ``bits - 16`` bits of the output word are lost).
        ``False`` models ``*dp++ = bitbuf >> (bits - 16);``, the line as it reads in the version of
        ``bitmap.c`` we checked (erich666/GraphicsGems, ``gemsiii/bitmap.c``, commit 3f85c80), which is right.
    little_endian : bool
        7/16 only: the C reads and writes ``unsigned short`` words natively; ``True`` models a
        little-endian machine (the bytes of every 16-bit word swapped on read and on write).
    bitbuf0 : int
        The accumulator's value before the first row. The book's listing used ``bitbuf`` uninitialised (the
        errata, pp. 425-427, add ``bitbuf = 0``); any value models that. It never reaches the output: the
        stored byte (word) is truncated to bits that the table entries put there.

    Returns
    -------
    numpy.ndarray, shape (H', ceil(ceil(xsize k / n) / 8)), uint8
        The destination rows (assumed zeroed beforehand, one row per kept scanline, as wide as
        :func:`scale_bitmap`'s output). Faithful to the C: only ``xsize // n`` whole units are read (the
        pixels of a partial last byte are ignored), the bit count restarts at every row and the bits left in
        the accumulator are never flushed.
    """
    src = np.asarray(src, np.uint8)
    k, n = _K_N[name]
    table = np.asarray(gem_lut(name)).astype(np.int64)
    period, residues = GEM_ROWS[name]
    out_bytes = -(-(-(-xsize * k // n)) // 8)
    rows = []
    # the errata's fix is bitbuf = 0; it is not reset between rows. The C declares it int (6/8, 3/8) or long
    # (7/16); we keep 64 bits: only the low bits reach the output, so the width does not change what is written.
    bitbuf = int(bitbuf0) & ((1 << 64) - 1)
    for y in range(src.shape[0]):
        bits = 0
        if y % period not in residues:
            continue
        dst = bytearray(out_bytes)
        pos = 0
        q = src[y]
        for x in range(xsize // n):
            if n == 8:
                unit = int(q[x])
            else:
                b0, b1 = int(q[2 * x]), int(q[2 * x + 1])
                unit = (b1 << 8 | b0) if little_endian else (b0 << 8 | b1)
            bitbuf = ((bitbuf << k) | int(table[unit])) & ((1 << 64) - 1)
            bits += k
            if bits >= n:
                if n == 8:
                    dst[pos] = (bitbuf >> (bits - 8)) & 0xFF  # stored into an unsigned char
                    pos += 1
                else:
                    word = ((bitbuf & 0xFFFF) >> (bits - 16)) if cast_bug else ((bitbuf >> (bits - 16)) & 0xFFFF)
                    hi, lo = word >> 8, word & 0xFF
                    dst[pos : pos + 2] = bytes((lo, hi) if little_endian else (hi, lo))
                    pos += 2
                bits -= n
        rows.append(np.frombuffer(bytes(dst), np.uint8))
    return np.stack(rows) if rows else np.zeros((0, out_bytes), np.uint8)


def c_model_rotate180(src, xsize: int) -> np.ndarray:
    """What ``rotate_bitmap_180`` of ``bitmap.c`` writes: rows bottom-up, bytes right to left, bits reversed.

    Only the ``xsize // 8`` whole bytes of each row are read and written (the destination's other bytes stay
    0), so a row whose width is not a multiple of 8 loses its tail pixels.
    """
    src = np.asarray(src, np.uint8)
    xb = int(xsize) // 8
    rev = np.array([int(f"{i:08b}"[::-1], 2) for i in range(256)], np.uint8)
    dst = np.zeros_like(src)
    dst[:, :xb] = rev[src[::-1, :xb][:, ::-1]]
    return dst
