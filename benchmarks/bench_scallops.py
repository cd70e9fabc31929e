"""Boundary of composited regions (GG III, I.9): ours vs scipy.ndimage and scikit-image.

``ours``: :func:`gems.image.scallops.erode4_boundary` (four shifted ANDs of a padded frame, jitted) on a batch of
Boolean frames, and :func:`~gems.image.scallops.fill_circles` + erosion for a set of circles. ``peers``:
``mask & ~scipy.ndimage.binary_erosion(mask, cross)`` and ``skimage.segmentation.find_boundaries(mask,
connectivity=1, mode="inner")``, frame by frame in a loop, and ``skimage.draw.disk`` for the fill. ``floor``:
reading the frames and writing a frame of the same size.
"""

from __future__ import annotations

import jax
import numpy as np
from scipy import ndimage as ndi
from skimage import draw
from skimage.segmentation import find_boundaries

from benchmarks._harness import compare, copy_floor
from gems.image import scallops as sc

SIZES = {"tiny": (2, 64, 8), "full": (16, 1024, 200)}
CROSS = ndi.generate_binary_structure(2, 1)


def _frames(batch, n, circles, seed=0):
    rng = np.random.default_rng(seed)
    c = rng.integers(0, n, (circles, 2)).astype(np.int32)
    r = rng.integers(n // 64 + 1, n // 10 + 2, circles).astype(np.int32)
    masks = np.zeros((batch, n, n), bool)
    for k in range(batch):
        for (x, y), rad in zip(c + k, r):
            masks[k][draw.disk((y, x), rad, shape=(n, n))] = True
    return masks, c, r


def run(size: str = "full"):
    batch, n, circles = SIZES[size]
    masks, c, r = _frames(batch, n, circles)
    erode = jax.jit(lambda m: sc.erode4_boundary(m, "open"))
    r_max = int(r.max())
    fill = jax.jit(lambda cc, rr: sc.erode4_boundary(sc.fill_circles((n, n), cc, rr, r_max=r_max), "open"))

    def peer_fill():
        m = np.zeros((n, n), bool)
        for (x, y), rad in zip(c, r):
            m[draw.disk((y, x), rad, shape=(n, n))] = True
        return m & ~ndi.binary_erosion(m, CROSS, border_value=1)

    def same(a, b):
        assert np.array_equal(np.asarray(a), np.asarray(b))

    return [
        compare("4-neighbour boundary, batch", f"{batch}x{n}^2", lambda: erode(masks),
                "scipy binary_erosion loop", lambda: np.array([m & ~ndi.binary_erosion(m, CROSS, border_value=1) for m in masks]),
                copy_floor((masks,), masks.shape, np.bool_), check=same),
        compare("4-neighbour boundary, batch", f"{batch}x{n}^2", lambda: erode(masks),
                "skimage find_boundaries loop", lambda: np.array([find_boundaries(m, connectivity=1, mode="inner") for m in masks]),
                copy_floor((masks,), masks.shape, np.bool_), check=same),
        compare(f"fill {circles} circles + erode", f"{n}^2", lambda: fill(c, r),
                "skimage.draw.disk + scipy", peer_fill, copy_floor((c, r), (n, n), np.bool_),
                check=lambda a, b: None),  # midpoint discs vs skimage discs: different rasterisations, not compared
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
