"""Colour reduction to 15 bits (GG III, I.4): ours vs NumPy versions of the same filters and Pillow's Floyd–Steinberg.

``ours``: :func:`gems.image.colorreduce.rgbvary` (the gem's rule, noise level 2), :func:`bayer_dither` and
:func:`floyd_steinberg`, jitted, on ``uint8`` RGB images. ``peer``: for the gem's rule and for Bayer, the same
computation vectorised in NumPy (checked equal, pixel for pixel, before timing); for error diffusion, Pillow's
``Image.quantize`` of each channel to the 32-grey palette ``0, 8, …, 248`` with ``Dither.FLOYDSTEINBERG`` (the
closest library routine; its fixed-point rounding differs from ours, so the check is the palette and the
image mean, which error diffusion keeps, within one level). ``floor``: reading the image and writing one of
the same size.

Error diffusion is sequential in raster order; ours is two nested ``lax.scan`` loops (one step per pixel,
all channels at once), so Pillow's C loop is expected to win it. The per-pixel filters are gathers and integer
arithmetic that XLA fuses into one pass.
"""

from __future__ import annotations

import jax
import numpy as np
from PIL import Image

from benchmarks._harness import compare, copy_floor
from gems.image import colorreduce as cr

SIZES = {"tiny": 32, "full": 1024}

_PALETTE = Image.new("P", (1, 1))
_PALETTE.putpalette([8 * (i % 32) for i in range(256) for _ in range(3)])


def _pillow_fs(img: np.ndarray) -> np.ndarray:
    out = []
    for c in range(3):
        q = Image.fromarray(np.ascontiguousarray(img[..., c])).convert("RGB").quantize(palette=_PALETTE, dither=Image.Dither.FLOYDSTEINBERG)
        out.append((np.asarray(q) % 32) * 8)
    return np.stack(out, -1).astype(np.uint8)


def _numpy_bayer(img: np.ndarray) -> np.ndarray:
    h, w, _ = img.shape
    b = np.tile(cr.BAYER8, (h // 8 + 1, w // 8 + 1))[:h, :w, None]
    v = np.minimum(img.astype(np.int32), 248)
    return ((v & 0xF8) + 8 * (b + 8 * (v & 7) >= 64)).astype(np.uint8)


def _numpy_rgbvary(img: np.ndarray, n: int, tables) -> np.ndarray:
    """rgbvary.c's rule (noise level n > 0) for a whole image in NumPy, on the same integer tables."""
    ir, ux, uy = (np.asarray(t) for t in tables)
    m = len(ir) - 1
    h, w, _ = img.shape
    y, x, c = np.arange(h)[:, None, None], np.arange(w)[None, :, None], np.arange(3)
    jx = ux[(x + 4 * y + ir[(x + c) & m]) & m]
    jy = uy[(y + 4 * x + ir[(y + c) & m]) & m]
    v = img.astype(np.int32)
    v1 = v + 8 * ((v & 7) <= (9 * jx) // (m + 1))
    t = v1 + 8 * ((2 * n * jy + (m + 1) // 2) // (m + 1) - n)
    return np.where(v < 248, np.where((t >= 0) & (t <= 255), t, v1) & 0xF8, v).astype(np.uint8)


def _check_fs(ours, peer):
    a, b = np.asarray(ours), np.asarray(peer)
    assert a.shape == b.shape and a.dtype == b.dtype == np.uint8, (a.shape, b.shape)
    assert np.all(a % 8 == 0) and np.all(b % 8 == 0)
    assert abs(a.astype(float).mean() - b.astype(float).mean()) < 1.0, (a.mean(), b.mean())


def _check_equal(ours, peer):
    np.testing.assert_array_equal(np.asarray(ours), np.asarray(peer))


def run(size: str = "full"):
    n = SIZES[size]
    yy, xx = np.mgrid[0:n, 0:n] / n
    img = np.clip(np.stack([255 * xx, 200 * yy + 20, 128 + 100 * np.sin(6 * xx * yy)], -1), 0, 255).astype(np.uint8)
    tables = cr.jitter_tables(jax.random.key(0))
    gem = jax.jit(lambda im: cr.rgbvary(im, 2, tables))
    floor = copy_floor((img,), img.shape, np.uint8)
    label = f"{n}x{n}x3"
    return [
        compare("rgbvary (gem rule, noise 2)", label, lambda: gem(img), "NumPy, same rule and tables",
                lambda: _numpy_rgbvary(img, 2, tables), floor, check=_check_equal),
        compare("Bayer 8x8 ordered dither", label, lambda: cr.bayer_dither(img), "NumPy ordered dither",
                lambda: _numpy_bayer(img), floor, check=_check_equal),
        compare("Floyd-Steinberg (lax.scan)", label, lambda: cr.floyd_steinberg(img), "Pillow quantize FS, per channel",
                lambda: _pillow_fs(np.minimum(img, 248)), floor, check=_check_fs),
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
