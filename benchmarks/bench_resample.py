"""Filtered image rescaling (GG III, I.2): ours vs Pillow, OpenCV and ``jax.image.resize``.

``ours``: :func:`gems.image.resample.zoom` in the centred, normalised convention (the one the peers use),
jitted, float32, rows then columns, each pass a product with the axis's banded weight matrix (dense up to
2M entries: XLA:CPU's matrix product is about 10x faster than its gather of the ``K`` contributors).
``peers``: Pillow ``Image.resize`` on a mode "F" (float32) image with the same filter (Lanczos3, and
bicubic = Mitchell ``B = 0, C = 1/2``); ``jax.image.resize(..., "lanczos3", antialias=True)`` (a dense
weight matrix per axis); OpenCV ``cv2.resize`` (skipped when OpenCV is not installed), where it does the same
job:

* enlarging, ``INTER_CUBIC`` is Keys' cubic ``a = -0.75`` = Mitchell ``B = 0, C = 3/4`` and ``INTER_LINEAR`` is
  the triangle, both with pixel centres at half integers and a clamped (``boundary="edge"``) border: our
  ``zoom(..., center="half", boundary="edge", normalize=True)`` agrees on every pixel (about 2e-7 in float32,
  checked before timing);
* shrinking by an integer factor, ``INTER_AREA`` is our centred box (exact at 1/2, checked);
* shrinking by a non-integer factor OpenCV is **not** the same job: ``INTER_LINEAR``/``INTER_CUBIC`` do not
  stretch the filter (they alias), ``INTER_AREA`` weighs by pixel-area overlap (the box of width ``1/s``
  convolved with the unit pixel, not a stretched filter of the gem), and ``INTER_LANCZOS4`` is an 8-tap Lanczos
  (a = 4) without stretching. Those rows are timed for reference only and say "other filter".
Sizes: 1024 x 1024 up by 1.37 and down by 0.61 (non-integer factors), and a batch of 64 images of
256 x 256 down by 0.61 (Pillow and OpenCV loop over the batch). ``floor``: reading the input and writing
the output. Timings are never assertions.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from PIL import Image

from benchmarks._harness import compare, copy_floor
from gems.image import resample as rs

try:  # optional peer
    import cv2
except ImportError:  # pragma: no cover - depends on the environment
    cv2 = None

SIZES = {"tiny": (64, 4), "full": (1024, 64)}


def _close(atol):
    def check(ours, peer):
        a, b = np.asarray(ours, np.float64), np.asarray(peer, np.float64)
        assert a.shape == b.shape, (a.shape, b.shape)
        np.testing.assert_allclose(a, b, atol=atol)

    return check


def run(size: str = "full"):
    n, batch = SIZES[size]
    m = n // 4
    rng = np.random.default_rng(0)
    img = rng.uniform(0, 1, (n, n)).astype(np.float32)
    imgs = rng.uniform(0, 1, (batch, m, m)).astype(np.float32)
    up, down, bdown = (round(1.37 * n),) * 2, (round(0.61 * n),) * 2, (round(0.61 * m),) * 2
    x, xs = jnp.asarray(img), jnp.asarray(imgs)
    pil = Image.fromarray(img, mode="F")
    pils = [Image.fromarray(a, mode="F") for a in imgs]
    lz = jax.jit(lambda a, shape: rs.zoom(a, shape, "lanczos3", convention="centered"), static_argnums=1)
    cr = jax.jit(lambda a, shape: rs.zoom(a, shape, "mitchell", convention="centered", B=0.0, C=0.5), static_argnums=1)
    jx = jax.jit(lambda a, shape: jax.image.resize(a, a.shape[:-2] + shape, "lanczos3", antialias=True), static_argnums=1)
    keys = jax.jit(lambda a, shape: rs.zoom(a, shape, "mitchell", center="half", boundary="edge", normalize=True,
                                            B=0.0, C=0.75), static_argnums=1)
    box = jax.jit(lambda a, shape: rs.zoom(a, shape, "box", convention="centered"), static_argnums=1)

    rows = []
    full = size != "tiny"  # tiny: one row per peer kind, so that it runs in about a second
    for label, shape in ((f"{n}^2 up x1.37", up), (f"{n}^2 down x0.61", down))[: 2 if full else 1]:
        rows.append(compare(f"zoom lanczos3 {label}", size, lambda: lz(x, shape), "Pillow resize LANCZOS (F)",
                            lambda: np.asarray(pil.resize(shape[::-1], Image.Resampling.LANCZOS)),
                            copy_floor((x,), shape, np.float32), check=_close(1e-4)))
        if not full:
            continue
        rows.append(compare(f"zoom lanczos3 {label}", size, lambda: lz(x, shape), "jax.image.resize lanczos3",
                            lambda: jx(x, shape), copy_floor((x,), shape, np.float32), check=_close(1e-3)))
        rows.append(compare(f"zoom mitchell(0, 1/2) {label}", size, lambda: cr(x, shape), "Pillow resize BICUBIC (F)",
                            lambda: np.asarray(pil.resize(shape[::-1], Image.Resampling.BICUBIC)),
                            copy_floor((x,), shape, np.float32), check=_close(1e-4)))
        if cv2 is not None and shape == up:  # the same job: Keys a = -0.75 = Mitchell (0, 3/4), clamped border
            rows.append(compare(f"zoom mitchell(0, 3/4) edge {label}", size, lambda: keys(x, shape),
                                "cv2.resize INTER_CUBIC", lambda: cv2.resize(img, shape[::-1], interpolation=cv2.INTER_CUBIC),
                                copy_floor((x,), shape, np.float32), check=_close(1e-4)))
        elif cv2 is not None:  # shrinking: OpenCV's cubic is not stretched, so it is another (aliasing) filter
            rows.append(compare(f"zoom mitchell(0, 3/4) edge {label}", size, lambda: keys(x, shape),
                                "cv2.resize INTER_CUBIC (other filter)",
                                lambda: cv2.resize(img, shape[::-1], interpolation=cv2.INTER_CUBIC),
                                copy_floor((x,), shape, np.float32)))
    if cv2 is not None and full:  # integer shrink: INTER_AREA is the centred box, exactly
        half = (n // 2, n // 2)
        rows.append(compare(f"zoom box centred {n}^2 down x0.5", size, lambda: box(x, half), "cv2.resize INTER_AREA",
                            lambda: cv2.resize(img, half[::-1], interpolation=cv2.INTER_AREA),
                            copy_floor((x,), half, np.float32), check=_close(1e-5)))
    label = f"{batch} x {m}^2 down x0.61"
    rows.append(compare(f"zoom lanczos3 {label}", size, lambda: lz(xs, bdown), "Pillow resize LANCZOS, loop",
                        lambda: [p.resize(bdown[::-1], Image.Resampling.LANCZOS) for p in pils],
                        copy_floor((xs,), (batch,) + bdown, np.float32)))
    if not full:
        return rows
    rows.append(compare(f"zoom lanczos3 {label}", size, lambda: lz(xs, bdown), "jax.image.resize lanczos3",
                        lambda: jx(xs, bdown), copy_floor((xs,), (batch,) + bdown, np.float32), check=_close(1e-3)))
    if cv2 is not None:
        rows.append(compare(f"zoom mitchell(0, 1/2) {label}", size, lambda: cr(xs, bdown),
                            "cv2.resize INTER_CUBIC, loop (other filter)",
                            lambda: [cv2.resize(a, bdown[::-1], interpolation=cv2.INTER_CUBIC) for a in imgs],
                            copy_floor((xs,), (batch,) + bdown, np.float32)))
    return rows


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
