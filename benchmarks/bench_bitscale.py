"""Table-driven 1-bit reduction (GG III, I.3): ours vs NumPy bit unpacking and Pillow's 1-bit resize.

``ours``: :func:`gems.image.bitscale.scale_bitmap` with the gem's 6/8 table (pure subsampling: pixels 0, 2, 3,
4, 6, 7 of every byte, rows ``y % 4 != 2``), jitted, on packed ``uint8`` rows. ``peer``: NumPy
``unpackbits`` → fancy indexing of the kept rows and columns → ``packbits`` (the same pixels, checked bit for
bit); and Pillow's ``Image.resize(..., NEAREST)`` on a mode ``"1"`` image (its own choice of pixels, so only
the shape is checked). ``floor``: reading the packed page and writing the reduced one.

Sizes: ``full`` is a batch of 8 A4 fax pages at 200 dpi (1728 x 2200 pixels each); ``tiny`` one 256 x 256 page.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from PIL import Image

from benchmarks._harness import compare, copy_floor
from gems.image import bitscale as bs

SIZES = {"tiny": (1, 256, 256), "full": (8, 2200, 1728)}


def run(size: str = "full"):
    n, h, w = SIZES[size]
    rng = np.random.default_rng(0)
    pages = rng.random((n, h, w)) < 0.1
    packed = np.packbits(pages, axis=-1)
    lut = bs.gem_lut("6/8")
    rows = bs.kept_rows(h, bs.GEM_ROWS["6/8"])
    keep = np.nonzero(bs.gem_weights("6/8").any(axis=0))[0]
    cols = ((np.arange(w // 8) * 8)[:, None] + keep[None, :]).ravel()
    dev = jax.device_put(jnp.asarray(packed))
    ours = jax.jit(lambda p: bs.scale_bitmap(p, w, lut, 6, bs.GEM_ROWS["6/8"]))

    def numpy_peer():
        return np.packbits(np.unpackbits(packed, axis=-1)[:, rows][:, :, cols], axis=-1)

    images = [Image.frombytes("1", (w, h), packed[i].tobytes()) for i in range(n)]

    def pillow_peer():
        return [im.resize((w * 6 // 8, len(rows)), Image.NEAREST) for im in images]

    def same_bits(a, b):
        np.testing.assert_array_equal(np.asarray(a), b)

    def same_shape(a, b):
        assert np.asarray(a).shape[1:] == (len(rows), w * 6 // 64) and b[0].size == (w * 6 // 8, len(rows))

    floor = copy_floor((dev,), (n, len(rows), w * 6 // 64), jnp.uint8)
    label = f"{n}x{h}x{w}"
    return [
        compare("1-bit reduce 6/8 (table, packed)", label, lambda: ours(dev), "numpy unpackbits/index/packbits",
                numpy_peer, floor, check=same_bits),
        compare("1-bit reduce 6/8 (table, packed)", label, lambda: ours(dev), "Pillow mode 1 resize NEAREST",
                pillow_peer, floor, check=same_shape),
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
