"""GG III, I.1: nearest-neighbour stretching of a batch of images to non-integer sizes.

``ours``: :func:`gems.image.stretch.rect_stretch` (the Bresenham stepper's index maps, two gathers), jitted
and vmapped over the batch, uint8. Peers, each on the same batch: ``jax.image.resize(..., "nearest")``
(jitted, batched), Pillow's ``Image.resize(..., NEAREST)`` and, where ``opencv-python-headless`` is installed,
``cv2.resize(..., INTER_NEAREST)``, both in a Python loop over the batch. ``floor``: reading the batch and
writing an output of the destination size.

The conventions differ (ours maps end pixels to end pixels; jax.image and Pillow are pixel-centred; OpenCV
uses ``floor(i n_src / n_dst)``), so the outputs are not equal: the check compares shapes and dtypes only, and
the unit tests pin each convention down. Sizes: tiny, 2 images 64 x 64 to 97 x 45; full, 8 images
1024 x 1024 to 1500 x 1300 (enlarge by about 1.46 x 1.27) and to 700 x 390 (diminish by about 1.46 x 2.63).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from PIL import Image

from benchmarks._harness import compare, copy_floor
from gems.image.stretch import rect_stretch

try:  # optional peer
    import cv2
except ImportError:  # pragma: no cover - depends on the environment
    cv2 = None

SIZES = {"tiny": (2, 64, [(97, 45)]), "full": (8, 1024, [(1500, 1300), (700, 390)])}


def _same_shape(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype, (a.shape, a.dtype, b.shape, b.dtype)


def _pillow(host, hw):
    return np.stack([np.asarray(Image.fromarray(im).resize(hw[::-1], Image.Resampling.NEAREST)) for im in host])


def _opencv(host, hw):
    return np.stack([cv2.resize(im, hw[::-1], interpolation=cv2.INTER_NEAREST) for im in host])


def run(size: str = "full"):
    batch, n, targets = SIZES[size]
    rng = np.random.default_rng(0)
    host = rng.integers(0, 256, (batch, n, n), dtype=np.uint8)
    dev = jnp.asarray(host)
    rows = []
    for out_h, out_w in targets:
        ours = jax.jit(jax.vmap(lambda im, hw=(out_h, out_w): rect_stretch(im, hw)))
        jimg = jax.jit(lambda x, hw=(out_h, out_w): jax.image.resize(x, (x.shape[0],) + hw, "nearest"))
        floor = copy_floor((dev,), (batch, out_h, out_w), jnp.uint8)
        label = f"{batch}x{n}x{n}->{out_h}x{out_w}"
        peers = [
            ("jax.image.resize nearest", lambda: jimg(dev)),
            ("Pillow Image.resize NEAREST", lambda hw=(out_h, out_w): _pillow(host, hw)),
        ]
        if cv2 is not None:
            peers.append(("cv2.resize INTER_NEAREST", lambda hw=(out_h, out_w): _opencv(host, hw)))
        for peer_name, peer in peers:
            rows.append(
                compare("rect_stretch (Bresenham nearest)", label, lambda: ours(dev), peer_name, peer, floor, check=_same_shape)
            )
    return rows


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
