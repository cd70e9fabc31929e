"""Boundary of composited regions (GG III, I.9): ours vs OpenCV, scipy.ndimage and scikit-image.

``ours``: :func:`gems.image.scallops.erode4_boundary` (four shifted ANDs of a padded frame, jitted) on a batch of
Boolean frames, and :func:`~gems.image.scallops.scallops` (disk fill + erosion) for a set of circles. ``peers``:
``mask & ~cv2.erode(mask, cross)`` (OpenCV's default border is "open"), ``mask & ~scipy.ndimage.binary_erosion(mask,
cross, border_value=1)`` and ``skimage.segmentation.find_boundaries(mask, connectivity=1, mode="inner")``, frame by
frame; for the fill, ``cv2.circle(..., thickness=-1)`` (its filled disc is ``(x - xc)^2 + (y - yc)^2 <= r^2`` at
integer centres and radii, the same predicate as ``method="disk"``) followed by ``cv2.erode``. Every pair is checked
to agree exactly before it is timed. ``floor``: reading the inputs and writing one output of the same size.
"""

from __future__ import annotations

import cv2
import jax
import numpy as np
from scipy import ndimage as ndi
from skimage import draw
from skimage.segmentation import find_boundaries

from benchmarks._harness import compare, copy_floor
from gems.image import scallops as sc

SIZES = {"tiny": (2, 64, 8), "full": (16, 1024, 200)}
CROSS = ndi.generate_binary_structure(2, 1)
CV_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def _frames(batch, n, circles, seed=0):
    rng = np.random.default_rng(seed)
    c = rng.integers(0, n, (circles, 2)).astype(np.int32)
    r = rng.integers(n // 64 + 1, n // 10 + 2, circles).astype(np.int32)
    masks = np.zeros((batch, n, n), bool)
    for k in range(batch):
        for (x, y), rad in zip(c + k, r):
            masks[k][draw.disk((y, x), rad, shape=(n, n))] = True
    return masks, c, r


def _cv_outline(m):
    return m & ~cv2.erode(m.view(np.uint8), CV_CROSS).astype(bool)


def run(size: str = "full"):
    batch, n, circles = SIZES[size]
    masks, c, r = _frames(batch, n, circles)
    erode = jax.jit(lambda m: sc.erode4_boundary(m, "open"))
    cf, rf = c.astype(np.float32), r.astype(np.float32)
    fill = jax.jit(lambda cc, rr: sc.scallops((n, n), cc, rr, border="open", method="disk"))

    def peer_fill():
        m = np.zeros((n, n), np.uint8)
        for (x, y), rad in zip(c, r):
            cv2.circle(m, (int(x), int(y)), int(rad), 1, thickness=-1)
        return _cv_outline(m.astype(bool))

    def same(a, b):
        assert np.array_equal(np.asarray(a), np.asarray(b))

    floor = copy_floor((masks,), masks.shape, np.bool_)
    return [
        compare("4-neighbour boundary, batch", f"{batch}x{n}^2", lambda: erode(masks),
                "cv2.erode loop", lambda: np.array([_cv_outline(m) for m in masks]), floor, check=same),
        compare("4-neighbour boundary, batch", f"{batch}x{n}^2", lambda: erode(masks),
                "scipy binary_erosion loop", lambda: np.array([m & ~ndi.binary_erosion(m, CROSS, border_value=1) for m in masks]),
                floor, check=same),
        compare("4-neighbour boundary, batch", f"{batch}x{n}^2", lambda: erode(masks),
                "skimage find_boundaries loop", lambda: np.array([find_boundaries(m, connectivity=1, mode="inner") for m in masks]),
                floor, check=same),
        compare(f"fill {circles} discs + erode", f"{n}^2", lambda: fill(cf, rf),
                "cv2.circle + cv2.erode", peer_fill, copy_floor((c, r), (n, n), np.bool_), check=same),
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
