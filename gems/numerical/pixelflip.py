"""Highlighting pixels by toggling their top bits (Paeth, GG III, II.6, pp. 77-79).

A highlight (a selection rectangle, a cursor) needs a *reversal* ``F`` of pixel values with two properties:
``F(F(p)) = p`` (drawing it twice erases it) and ``F(p)`` never close to ``p`` (the highlighted pixel is always
visibly different). Exclusive-or with a constant ``C != 0`` is always an involution without fixed points; the
smallest displacement ``min_p |F(p) - p|`` is ``2^(i+1) - C`` for ``C``'s top set bit ``i`` (within the pixel). So
toggling the pixel's top bit is *necessary* for a move of more than about a quarter of the range, but not
sufficient: every further bit of ``C`` costs its own value (``0xFF`` moves 127 to 128), and only the top bit alone,
``p -> p + 1/2 (mod 1)`` on the unit interval (:func:`flip_unit`), reaches half.

The gem wants one constant for every pixel depth, unknown to the program: ``0x85`` for monochrome pixels
(:func:`bwpixflip`), ``0x858585`` for packed RGB (:func:`pixelflip`), ``0x8585`` to leave the blue byte alone
(:func:`pixelflip2`). Which depths a constant serves is :func:`top_bits_covered`; how far it moves the worst pixel
of a depth is :func:`min_displacement`. The gem's text says 0x85 covers 1-, 4- and 8-bit pixels and 0x858585
"toggles bit 12"; it covers 1-, 3- and 8-bit pixels and has no bit 12. :data:`CORRECTED_BW` (``0x89``),
:data:`CORRECTED_RGB` (``0x898989``) and :data:`CORRECTED_RG` (``0x8989``) do what the text says.

Pixels are unsigned integer arrays (uint8, uint16, uint32) of any shape; functions are jit- and vmap-able and
keep the dtype. Packed 24-bit RGB sits in uint32 with red in bits 0-7, green 8-15, blue 16-23 (the gem's "blue in
the uppermost bits", Adage/Ikonas and SGI Iris): :func:`pack_rgb` and :func:`unpack_rgb`.

References: A. W. Paeth, "A generic pixel selection mechanism", Graphics Gems III (1992), II.6, pp. 77-79.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_values

__all__ = [
    "BWPIXFLIP",
    "PIXELFLIP",
    "PIXELFLIP2",
    "CORRECTED_BW",
    "CORRECTED_RGB",
    "CORRECTED_RG",
    "pixelflip",
    "bwpixflip",
    "pixelflip2",
    "pack_rgb",
    "unpack_rgb",
    "top_bits_covered",
    "min_displacement",
    "flip_unit",
]

BWPIXFLIP = 0x85  # 133, as printed (GG III p. 78)
PIXELFLIP = 0x858585  # 8750469
PIXELFLIP2 = 0x8585  # 34181
CORRECTED_BW = 0x89  # bits 7, 3, 0: top bits of 8-, 4- and 1-bit pixels
CORRECTED_RGB = 0x898989  # adds bit 11 (the twelfth): 12-bit pixels too
CORRECTED_RG = 0x8989

_UNSIGNED = (jnp.uint8, jnp.uint16, jnp.uint32)


def _check_pixels(x):
    # look at the dtype *before* jnp.asarray: without x64 it would silently narrow uint64 to uint32
    dt = x.dtype if hasattr(x, "dtype") else jnp.asarray(x).dtype
    if np.dtype(dt) not in [np.dtype(d) for d in _UNSIGNED]:
        raise ValueError(
            f"pixels must be an unsigned integer array (uint8, uint16 or uint32), got dtype {dt}; "
            "use flip_unit for float images"
        )
    return jnp.asarray(x)


def _check_const(const):
    if isinstance(const, jax.core.Tracer):
        raise ValueError("const must be a static Python int, not a traced value: close over it under jit")
    if isinstance(const, bool) or not isinstance(const, (int, np.integer)) or not 0 <= const < 2**32:
        raise ValueError(f"const must be an int in [0, 2**32), got {const!r}")
    return int(const)


@jax.jit
def _xor(x, c):
    return jnp.bitwise_xor(x, c)


def pixelflip(x, const: int = PIXELFLIP):
    """Toggle the bits of ``const`` in every pixel: ``x ^ const`` (GG III p. 78, macro ``pixelflip``).

    Parameters
    ----------
    x : unsigned integer array, any shape (uint8, uint16, uint32)
        Pixel values; a narrower dtype sees only the low bits of ``const`` (as a hardware write mask would).
    const : int in [0, 2**32)
        The toggle mask; default the gem's 0x858585. A static Python (or NumPy) int: under ``jit`` close over it
        (a traced ``const`` raises ``ValueError``). ``x`` may be traced; the function is jit- and vmap-able.

    Returns
    -------
    array of the dtype and shape of ``x``. ``pixelflip(pixelflip(x, c), c) == x`` always, and for ``c != 0``
    (within the dtype) no pixel is left unchanged.
    """
    x = _check_pixels(x)
    c = _check_const(const) & int(np.iinfo(np.dtype(x.dtype)).max)
    return _xor(x, jnp.asarray(c, x.dtype))


def bwpixflip(x):
    """The monochrome macro, ``x ^ 0x85`` (GG III p. 78)."""
    return pixelflip(x, BWPIXFLIP)


def pixelflip2(x):
    """The macro that leaves blue alone, ``x ^ 0x8585`` (GG III p. 79): red and green top bits toggled."""
    return pixelflip(x, PIXELFLIP2)


@jax.jit
def _pack(img):
    img = img.astype(jnp.uint32)
    return img[..., 0] | (img[..., 1] << 8) | (img[..., 2] << 16)


def pack_rgb(img):
    """Pack an ``(..., 3)`` uint8 RGB image into uint32 pixels ``r | g << 8 | b << 16`` (blue uppermost)."""
    img = jnp.asarray(img)
    if img.dtype != jnp.uint8 or img.ndim < 1 or img.shape[-1] != 3:
        raise ValueError(f"img must be a uint8 array of shape (..., 3), got {img.dtype} {tuple(img.shape)}")
    return _pack(img)


@jax.jit
def _unpack(p):
    return jnp.stack([(p >> s) & 0xFF for s in (0, 8, 16)], axis=-1).astype(jnp.uint8)


def unpack_rgb(p):
    """Inverse of :func:`pack_rgb`: uint32 pixels ``(...)`` to a uint8 image ``(..., 3)`` (bits 24-31 dropped)."""
    p = jnp.asarray(p)
    if p.dtype != jnp.uint32:
        raise ValueError(f"packed pixels must be uint32, got {p.dtype}")
    return _unpack(p)


def top_bits_covered(const: int, max_bits: int = 32) -> tuple[int, ...]:
    """The pixel depths ``d <= max_bits`` whose top bit (bit ``d - 1``, counted from 0) ``const`` toggles.

    >>> top_bits_covered(0x85)
    (1, 3, 8)
    """
    const = _check_const(const)
    if isinstance(max_bits, bool) or not isinstance(max_bits, (int, np.integer)) or not 1 <= max_bits <= 32:
        raise ValueError(f"max_bits must be an int in [1, 32], got {max_bits!r}")
    return tuple(d for d in range(1, max_bits + 1) if const >> (d - 1) & 1)


def min_displacement(const: int, bits):
    """The smallest change ``|F(p) - p| / (2^bits - 1)`` over all pixels ``p`` of a depth, ``F(p) = p ^ const``.

    Only the low ``bits`` bits of ``const`` act on a ``bits``-deep pixel. Toggling bits ``i_1 > i_2 > ...``
    changes ``p`` by ``±2^{i_1} ± 2^{i_2} ± ...``, each sign chosen by ``p``'s own bit, so the worst pixel moves
    by ``2^{i_1} - (2^{i_2} + ...) = 2^{i_1 + 1} - C`` where ``C`` is the masked constant. Without the top bit
    (``i_1 < bits - 1``) that is at most ``2^(bits-2)``, about a quarter of the range; with it, it is
    ``2^bits - C``, which is half the range only for ``C = 2^(bits-1)`` alone and 1 level for ``C = 2^bits - 1``.
    (The tests check this closed form exhaustively for depths 1 to 16.)

    Parameters
    ----------
    const : int
    bits : int or sequence of ints in [1, 32]

    Returns
    -------
    float64 NumPy array of the shape of ``bits``: 0.0 where the masked constant is 0 (then F is the identity).
    """
    const = _check_const(const)
    b = np.asarray(bits)
    if not np.issubdtype(b.dtype, np.integer) or (b < 1).any() or (b > 32).any():
        raise ValueError(f"bits must be integers in [1, 32], got {bits!r}")
    out = np.zeros(b.shape)
    for idx, d in np.ndenumerate(b):
        cm = const & ((1 << int(d)) - 1)
        if cm:
            top = cm.bit_length() - 1
            out[idx] = ((1 << (top + 1)) - cm) / ((1 << int(d)) - 1)
    return out


@partial(jax.jit, static_argnames=("mode",))
def _flip_unit(p, c, mode):
    if mode == "xor_top":
        return jnp.where(p < 0.5, p + 0.5, p - 0.5)
    if mode == "complement":
        return 1.0 - p
    d = c - p
    return d - jnp.floor(d)


def flip_unit(p, mode: str = "xor_top", c=0.0):
    """Reversal functions on intensities in the unit interval (GG III p. 77).

    * ``"xor_top"``: ``p + 1/2 (mod 1)``, the top-bit toggle: the halves swap, no fixed point, ``|F(p) - p| = 1/2``.
    * ``"complement"``: ``1 - p``, the ones complement: a mirror, fixed point ``1/2``.
    * ``"frac"``: ``frac(c - p)`` (Newman and Sproull): a mirror shifted by ``c``, fixed points ``c/2`` and
      ``(c + 1)/2``.

    Parameters
    ----------
    p : float array, any shape, values in [0, 1) (xor_top, frac) or [0, 1] (complement)
    mode : str
    c : float, the Newman-Sproull parameter in [0, 1)

    Returns
    -------
    float array of the shape and float dtype of ``p``. Piecewise linear with slope +1 (xor_top) or -1; the jump
    of xor_top sits at 1/2, that of frac at ``p = c``.

    Raises
    ------
    ValueError
        For an unknown mode, and, when called eagerly, for ``p`` outside [0, 1) (xor_top, frac) or [0, 1]
        (complement) -- 8-bit levels such as 200 are not intensities: divide by 256 first -- and for ``c``
        outside [0, 1). Under ``jit`` values cannot be seen and are not checked: frac wraps ``p`` modulo 1,
        xor_top shifts it by 1/2 (1.7 gives 1.2, no longer an involution), complement mirrors it. NaN propagates.
    """
    if mode not in ("xor_top", "complement", "frac"):
        raise ValueError(f"mode must be 'xor_top', 'complement' or 'frac', got {mode!r}")
    p = as_float(p, "p")
    if mode == "complement":
        check_values(lambda a: (a >= 0) & (a <= 1), p, "p must lie in [0, 1] for the complement")
    else:
        check_values(lambda a: (a >= 0) & (a < 1), p, f"p must lie in [0, 1) for {mode} (levels: divide by 2^bits)")
    check_values(lambda a: (a >= 0) & (a < 1), c, f"c must lie in [0, 1), got {c!r}")
    return _flip_unit(p, jnp.asarray(c, p.dtype), mode)
