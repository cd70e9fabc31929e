"""Packed 1-bit rows: MSB-first packing and unpacking into ``uint8`` or ``uint32`` words.

A 1-bit image of ``W`` pixels per row is stored, as in a fax or a frame buffer, ``B`` pixels to a word
(``B = 8`` for ``uint8``, ``32`` for ``uint32``), the **most significant bit is the leftmost pixel**, and a
row occupies ``ceil(W / B)`` words. The last word of a row holds the scanline's *tail*, ``W mod B`` pixels
followed by zero padding bits. With ``uint8`` words the layout is exactly :func:`numpy.packbits` /
:func:`numpy.unpackbits` along the last axis (``bitorder="big"``); a ``uint32`` word holds the same bits as
four consecutive bytes read big-endian (``numpy.packbits(...).view(">u4")``).

Shared by the bitmap gems of Part I: GG III, I.3 (:mod:`gems.image.bitscale`, Schumacher's table-driven
reduction) and I.7 (:mod:`gems.image.bitcomp`, Salesin and Barzel's two-plane compositing).

Everything here is exact integer arithmetic: the functions are jit-able and vmap-able (batch dimensions
lead), and gradients do not apply (the maths is Boolean).
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["WORD_DTYPES", "word_bits", "words_per_row", "pack_bits", "unpack_bits", "reverse_bits", "mirror_rows"]

WORD_DTYPES = (np.dtype(np.uint8), np.dtype(np.uint16), np.dtype(np.uint32))


def word_bits(dtype) -> int:
    """Bits per word of a packed-row dtype (8, 16 or 32); ``ValueError`` for any other dtype."""
    dt = np.dtype(dtype)
    if dt not in WORD_DTYPES:
        raise ValueError(f"packed words must be uint8, uint16 or uint32, got {dt}")
    return 8 * dt.itemsize


def words_per_row(width: int, dtype=np.uint8) -> int:
    """``ceil(width / B)``: the number of ``dtype`` words that hold a row of ``width`` pixels."""
    if int(width) != width or width < 0:
        raise ValueError(f"width must be a non-negative integer, got {width!r}")
    b = word_bits(dtype)
    return -(-int(width) // b)


def _as_words(words, name="words"):
    arr = jnp.asarray(words)
    if arr.ndim < 1:
        raise ValueError(f"{name} must have shape (..., n_words), got a scalar")
    word_bits(arr.dtype)
    return arr


def pack_bits(bits, dtype=jnp.uint8) -> jax.Array:
    """Pack a 1-bit image, MSB first, into words.

    Parameters
    ----------
    bits : array_like, shape (..., W)
        Pixels; any nonzero value is a 1 (bool, integer or float input). Batch dimensions lead.
    dtype : uint8, uint16 or uint32
        The word type; ``B = 8, 16, 32`` pixels per word.

    Returns
    -------
    jax.Array, shape (..., ceil(W / B)), ``dtype``
        Pixel ``x`` of a row is bit ``B - 1 - (x mod B)`` of word ``x // B``; the padding bits after the tail
        are 0. For ``uint8`` this equals ``numpy.packbits(bits != 0, axis=-1)``.

    Notes
    -----
    Exact; jit/vmap-able; no gradient (Boolean data). ``ValueError`` for a scalar input or another dtype.
    """
    word_bits(dtype)
    x = jnp.asarray(bits)
    if x.ndim < 1:
        raise ValueError("bits must have shape (..., W), got a scalar")
    return _pack(x, np.dtype(dtype))


@partial(jax.jit, static_argnums=(1,))
def _pack(x, dtype):
    b = 8 * dtype.itemsize
    w = x.shape[-1]
    n = -(-w // b)
    x = (x != 0).astype(dtype)
    x = jnp.pad(x, [(0, 0)] * (x.ndim - 1) + [(0, n * b - w)])
    x = x.reshape(x.shape[:-1] + (n, b))
    shifts = jnp.arange(b - 1, -1, -1, dtype=dtype)
    # the bits are disjoint, so the sum is an OR and cannot overflow
    return jnp.sum(x << shifts, axis=-1, dtype=dtype)


def unpack_bits(words, width: int | None = None) -> jax.Array:
    """Unpack MSB-first words into a boolean image.

    Parameters
    ----------
    words : array_like, shape (..., n), uint8, uint16 or uint32
        Packed rows.
    width : int, optional
        Pixels per row ``W`` (``0 <= W <= n B``); the padding bits past it are dropped. Default ``n B``.

    Returns
    -------
    jax.Array, shape (..., W), bool
        For ``uint8`` words this equals ``numpy.unpackbits(words, axis=-1, count=W).astype(bool)``.
    """
    arr = _as_words(words)
    b = word_bits(arr.dtype)
    n = arr.shape[-1]
    if width is None:
        width = n * b
    if int(width) != width or not 0 <= width <= n * b:
        raise ValueError(f"width must be an integer in [0, {n * b}] for {n} words of {b} bits, got {width!r}")
    return _unpack(arr, int(width))


@partial(jax.jit, static_argnums=(1,))
def _unpack(arr, width):
    b = 8 * arr.dtype.itemsize
    n = arr.shape[-1]
    shifts = jnp.arange(b - 1, -1, -1, dtype=arr.dtype)
    bits = ((arr[..., None] >> shifts) & 1).astype(bool)
    return bits.reshape(arr.shape[:-1] + (n * b,))[..., :width]


_REV8 = np.array([int(f"{i:08b}"[::-1], 2) for i in range(256)], np.uint8)


def reverse_bits(words) -> jax.Array:
    """Reverse the bit order of every word (bit ``i`` ↔ bit ``B - 1 - i``): the gem's ``bit_reverse_byte``.

    A 256-entry table for the bytes (built by reversing each byte's binary digits); a wider word is split into
    bytes, each byte reversed, and the bytes put back in the opposite order.
    """
    arr = _as_words(words)
    b = word_bits(arr.dtype)
    table = jnp.asarray(_REV8)
    if b == 8:
        return table[arr]
    out = jnp.zeros_like(arr)
    for i in range(b // 8):
        byte = ((arr >> (8 * i)) & 0xFF).astype(jnp.uint8)
        out = out | (table[byte].astype(arr.dtype) << (b - 8 - 8 * i))
    return out


def mirror_rows(words, width: int) -> jax.Array:
    """Flip every packed row left to right, keeping the tail: pixel ``x`` goes to ``W - 1 - x``.

    Reverses the word order and each word's bits (GG III, I.3, p. 18); when ``W`` is not a multiple of
    ``B`` the result is then shifted left by the ``n B - W`` padding bits, so that the flipped row starts at
    pixel 0 and the padding stays at the end.
    """
    arr = _as_words(words)
    b = word_bits(arr.dtype)
    n = arr.shape[-1]
    if int(width) != width or not (n - 1) * b < width <= n * b:
        raise ValueError(f"width must be in ({(n - 1) * b}, {n * b}] for {n} words of {b} bits, got {width!r}")
    return _mirror(arr, n * b - int(width))


@partial(jax.jit, static_argnums=(1,))
def _mirror(arr, pad):
    b = 8 * arr.dtype.itemsize
    rev = reverse_bits(arr[..., ::-1])
    if pad == 0:
        return rev
    nxt = jnp.concatenate([rev[..., 1:], jnp.zeros_like(rev[..., :1])], axis=-1)
    return (rev << pad) | (nxt >> (b - pad))
