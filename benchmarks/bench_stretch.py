"""GG III, I.1: nearest-neighbour stretching of a batch of images to non-integer sizes.

``ours``: :func:`gems.image.stretch.rect_stretch` (the Bresenham stepper's index maps, two gathers), jitted
and vmapped over the batch, uint8. Peers, each on the same batch and the same job (nearest-neighbour resampling
to the same output size): ``jax.image.resize(..., "nearest")`` (jitted, batched), Pillow's
``Image.resize(..., NEAREST)``, and OpenCV's ``cv2.resize`` with ``INTER_NEAREST`` and with
``INTER_NEAREST_EXACT`` (these two in a Python loop over the batch). ``floor``: reading the batch and writing an
output of the destination size.

The conventions differ (ours maps end pixels to end pixels; jax.image and Pillow are pixel-centred,
``INTER_NEAREST_EXACT`` is pixel-centred in 16.16 fixed point; ``INTER_NEAREST`` is ``floor(i n_src / n_dst)`` in
double precision), so the outputs are not equal to each other. Before timing, each output is checked against its
*own* rule, computed here in NumPy: ours and the two OpenCV modes everywhere (exact models), jax.image and Pillow
on every row and column that is not an exact tie of the pixel-centred rule (where Pillow may round down; the
unit tests pin all of this down). Sizes: tiny, 2 images 64 x 64 to 97 x 45; full, 8 images
1024 x 1024 to 1500 x 1300 (enlarge by about 1.46 x 1.27) and to 700 x 390 (diminish by about 1.46 x 2.63).
"""

from __future__ import annotations

import cv2
import jax
import numpy as np
from PIL import Image

from benchmarks._harness import compare, copy_floor
from gems.image.stretch import rect_stretch

SIZES = {"tiny": (2, 64, [(97, 45)]), "full": (8, 1024, [(1500, 1300), (700, 390)])}


def _stepper_rule(n_dst, n_src):
    """The gem's closed form, round-half-up of i (n_src - 1) / (n_dst - 1); it has no ties to excuse."""
    i, dx, dy = np.arange(n_dst, dtype=np.int64), n_dst - 1, n_src - 1
    idx = (2 * i * dy + dx) // (2 * dx) if dx else np.zeros(1, np.int64)
    return idx, np.zeros(n_dst, bool)


def _centred_rule(n_dst, n_src):
    """Pixel-centred floor((i + 1/2) n_src / n_dst); ties where (2i + 1) n_src is a multiple of 2 n_dst."""
    num = (2 * np.arange(n_dst, dtype=np.int64) + 1) * n_src
    return num // (2 * n_dst), num % (2 * n_dst) == 0


def _cv2_exact_rule(n_dst, n_src):
    """OpenCV INTER_NEAREST_EXACT, modelled exactly: 16.16 fixed point (pixel-centred up to its rounding)."""
    x = np.arange(n_dst, dtype=np.int64)
    ifx = ((n_src << 16) + n_dst // 2) // n_dst
    return np.minimum((ifx // 2 - n_src % 2 + x * ifx) >> 16, n_src - 1), np.zeros(n_dst, bool)


def _cv2_floor_rule(n_dst, n_src):
    """OpenCV INTER_NEAREST, modelled exactly: floor(i * (1 / (n_dst / n_src))) in double precision."""
    idx = np.floor(np.arange(n_dst) * (1.0 / (n_dst / n_src))).astype(np.int64)
    return np.minimum(idx, n_src - 1), np.zeros(n_dst, bool)


def _agrees(host, hw, rule, name):
    """check(ours_out, peer_out): ours follows the stepper exactly, the peer its own rule off its ties."""
    n_h, n_w = host.shape[1:3]
    (r, _), (c, _) = _stepper_rule(hw[0], n_h), _stepper_rule(hw[1], n_w)
    (pr, rt), (pc, ct) = rule(hw[0], n_h), rule(hw[1], n_w)

    def check(ours, peer):
        ours, peer = np.asarray(ours), np.asarray(peer)
        assert ours.shape == peer.shape == (host.shape[0],) + hw and ours.dtype == peer.dtype == host.dtype
        np.testing.assert_array_equal(ours, host[:, r][:, :, c], err_msg="ours")
        want = host[:, pr][:, :, pc]
        np.testing.assert_array_equal(peer[:, ~rt][:, :, ~ct], want[:, ~rt][:, :, ~ct], err_msg=name)

    return check


def _pillow(host, hw):
    return np.stack([np.asarray(Image.fromarray(im).resize(hw[::-1], Image.Resampling.NEAREST)) for im in host])


def _opencv(host, hw, flag):
    return np.stack([cv2.resize(im, hw[::-1], interpolation=flag) for im in host])


def run(size: str = "full"):
    batch, n, targets = SIZES[size]
    rng = np.random.default_rng(0)
    host = rng.integers(0, 256, (batch, n, n), dtype=np.uint8)
    dev = jax.numpy.asarray(host)
    rows = []
    for hw in targets:
        ours = jax.jit(jax.vmap(lambda im, hw=hw: rect_stretch(im, hw)))
        jimg = jax.jit(lambda x, hw=hw: jax.image.resize(x, (x.shape[0],) + hw, "nearest"))
        floor = copy_floor((dev,), (batch,) + hw, jax.numpy.uint8)
        label = f"{batch}x{n}x{n}->{hw[0]}x{hw[1]}"
        peers = [
            ("jax.image.resize nearest", lambda: jimg(dev), _centred_rule),
            ("Pillow Image.resize NEAREST", lambda hw=hw: _pillow(host, hw), _centred_rule),
            ("cv2.resize INTER_NEAREST", lambda hw=hw: _opencv(host, hw, cv2.INTER_NEAREST), _cv2_floor_rule),
            ("cv2.resize INTER_NEAREST_EXACT", lambda hw=hw: _opencv(host, hw, cv2.INTER_NEAREST_EXACT), _cv2_exact_rule),
        ]
        for peer_name, peer, rule in peers:
            check = _agrees(host, hw, rule, peer_name)
            rows.append(compare("rect_stretch (Bresenham nearest)", label, lambda: ours(dev), peer_name, peer, floor, check=check))
    return rows


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
