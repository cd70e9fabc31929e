"""Boundary following (GG III, I.6): ours vs OpenCV's border follower and scikit-image's marching squares.

``ours``: :func:`gems.image.freeman.trace_contours` with ``outer=True``, jitted and vmapped, tracing the outer
Freeman chain of one region (the seed's 8-connected component) in each of a batch of masks: a masked flood for
the component, then the walk, a ``lax.while_loop``.

Peers, in a Python loop over the batch:

* ``cv2``: ``cv2.connectedComponents`` (8-connected) for the seed's component, then ``cv2.findContours`` with
  ``RETR_EXTERNAL`` and ``CHAIN_APPROX_NONE`` (Suzuki-Abe border following): the same job with the same output.
  Checked before timing: its point list is our chain's cycle, same order, started at cv2's start (the first
  pixel of the component in raster order; ours starts at the leftmost pixel of the seed's row).
* ``skimage``: ``skimage.measure.find_contours(filled, 0.5)`` on the precomputed filled component (marching
  squares: the 0.5 iso-line, half a pixel outside our chain; the same job of outlining, another output, and it
  is handed the component for free). Checked: Hausdorff distance 1/2 to our chain's vertices.

``floor``: reading the masks and writing the chains. The walk is sequential per region, so on a CPU ours is
bound by the while loop's per-step overhead; the batch is where ``vmap`` pays: all regions step together.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy import ndimage as ndi
from scipy.spatial.distance import directed_hausdorff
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
        k = len(xs) // 2  # a seed inside, not on the edge
        masks.append(m)
        seeds.append((xs[k], ys[k]))
        filled.append(ndi.binary_fill_holes(big))
    return np.array(masks), np.array(seeds, np.int32), filled


def _cv2_outer(masks, seeds):
    out = []
    for m, (x, y) in zip(masks, seeds):
        _, lab = cv2.connectedComponents(m.astype(np.uint8), connectivity=8)
        cs, _ = cv2.findContours((lab == lab[y, x]).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        out.append(cs[0][:, 0, :])
    return out


def _points(ours):
    n = np.asarray(ours.n)
    pts = np.asarray(fr.chain_to_points(ours.start, ours.codes, ours.n))
    return [p[: max(int(k), 1)] for p, k in zip(pts, n)]


def run(size: str = "full"):
    batch, n = SIZES[size]
    masks, seeds, filled = _masks(batch, n)
    max_len = 8 * n * 4
    ours = lambda: fr.trace_contours(masks, seeds, max_len, outer=True)  # noqa: E731
    floor = copy_floor((masks,), (batch, max_len), np.int32)

    def same_cycle(o, peer):
        assert bool(np.asarray(o.closed).all()) and len(peer) == batch
        for p, c in zip(_points(o), peer):
            visits = np.nonzero((p == c[0]).all(axis=1))[0]
            assert len(p) == len(c) and any(np.array_equal(np.roll(p, -k, axis=0), c) for k in visits)

    def half_pixel(o, peer):
        assert bool(np.asarray(o.closed).all()) and len(peer) == batch
        for p, cs in zip(_points(o), peer):
            iso = max(cs, key=len)[:, ::-1] - 1  # (row, col) of the padded image -> (x, y)
            d = max(directed_hausdorff(p.astype(float), iso)[0], directed_hausdorff(iso, p.astype(float))[0])
            assert abs(d - 0.5) < 1e-9

    return [
        compare(
            "Freeman chains, batch of regions",
            f"{batch}x{n}^2",
            ours,
            "cv2 components+findContours loop",
            lambda: _cv2_outer(masks, seeds),
            floor,
            check=same_cycle,
        ),
        compare(
            "Freeman chains, batch of regions",
            f"{batch}x{n}^2",
            ours,
            "skimage find_contours loop (filled)",
            lambda: [measure.find_contours(np.pad(f, 1).astype(float), 0.5, fully_connected="high") for f in filled],
            floor,
            check=half_pixel,
        ),
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
