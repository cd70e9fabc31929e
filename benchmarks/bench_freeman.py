"""Boundary following (GG III, I.6): ours vs scikit-image's marching squares.

``ours``: :func:`gems.image.freeman.trace_contours` with ``outer=True``, jitted and vmapped, tracing the outer
Freeman chain of one region in each of a batch of masks (the seed's component found by a masked flood, then
the walk, a ``lax.while_loop``). ``peer``: ``skimage.measure.find_contours(mask, 0.5)`` on the filled region
of each mask, in a Python loop (marching squares: the 0.5 iso-line, half a pixel outside our chain; the same job
of outlining, a different output). ``floor``: reading the masks and writing the chains.

The walk is sequential per region, so on a CPU ours is bound by the while loop's per-step overhead; the batch
is where ``vmap`` pays: all regions step together.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage as ndi
from skimage import measure

from benchmarks._harness import compare, copy_floor
from gems.image import freeman as fr

SIZES = {"tiny": (4, 32), "full": (64, 128)}


def _masks(batch, n, seed=0):
    rng = np.random.default_rng(seed)
    masks, seeds, filled = [], [], []
    for _ in range(batch):
        m = ndi.gaussian_filter(rng.random((n, n)), n / 24) > 0.5
        lab, _ = ndi.label(m, structure=np.ones((3, 3)))
        big = lab == (1 + np.argmax(np.bincount(lab.ravel())[1:]))
        ys, xs = np.nonzero(big)
        masks.append(m)
        seeds.append((xs[0], ys[0]))
        filled.append(ndi.binary_fill_holes(big))
    return np.array(masks), np.array(seeds, np.int32), filled


def run(size: str = "full"):
    batch, n = SIZES[size]
    masks, seeds, filled = _masks(batch, n)
    max_len = 8 * n * 4

    def check(ours, peer):
        assert bool(np.asarray(ours.closed).all())
        assert len(peer) == batch

    return [
        compare(
            "Freeman chains, batch of regions",
            f"{batch}x{n}^2",
            lambda: fr.trace_contours(masks, seeds, max_len, outer=True),
            "skimage.measure.find_contours loop",
            lambda: [measure.find_contours(np.pad(f, 1).astype(float), 0.5) for f in filled],
            copy_floor((masks,), (batch, max_len), np.int32),
            check=check,
        )
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
