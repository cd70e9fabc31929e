"""2½-D depth of field (GG III, I.8): our layered blur and composite vs the same per-layer work in scipy.ndimage.

``ours``: :func:`gems.image.dof.render_layers`, jitted, float32: every layer blurred by its own discrete
Gaussian (separable, as banded matrix products), renormalised at the border, then composited back to front with
*over*; and a whole focus pull (a batch of frames, ``vmap``). ``peer``: ``scipy.ndimage.correlate1d`` twice per
channel and layer with the same taps (``mode="constant"``), divided by the same filter of an all-ones image, then
the same *over* in NumPy (float64, as SciPy computes). ``floor``: reading the layers and writing the frame(s).

Second peer: OpenCV, ``cv2.sepFilter2D`` with ``BORDER_CONSTANT`` (zero padding), all four channels of a layer in
one call, in float32 like ours, divided by the same filter of an all-ones image, then *over* in NumPy float32.
Every peer's result is checked against ours before anything is timed. Where the time goes in ours: the banded products cost ``H W (H + W)`` multiply-adds per channel
instead of ``H W (2 r + 1)``, wasteful for a small radius but run at matrix-multiply speed (XLA's CPU
convolution with one kernel per channel was 50-100x slower when measured); on a GPU the same code is a few
batched matmuls.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from scipy import ndimage

try:
    import cv2
except ImportError:  # the benchmark still runs (without its OpenCV rows) where opencv-python is missing
    cv2 = None

from benchmarks._harness import compare, copy_floor
from gems.image import dof

SIZES = {"tiny": (32, 2, 4), "full": (512, 3, 24)}  # image side, layers, kernel radius


def _scene(s, n_layers):
    rng = np.random.default_rng(0)
    yy, xx = np.mgrid[:s, :s]
    layers = []
    for i in range(n_layers):
        a = np.ones((s, s)) if i == 0 else np.clip(s / 5 - np.hypot(yy - rng.uniform(0, s), xx - rng.uniform(0, s)) + 0.5, 0, 1)
        layers.append(np.concatenate([rng.random((s, s, 3)) * a[..., None], a[..., None]], -1))
    return np.stack(layers).astype(np.float32), np.arange(n_layers, 0, -1).astype(np.float32) * 2.0


def _peer(layers, kernels):
    s = layers.shape[1]
    out = None
    for lay, k in zip(layers, kernels):  # back to front (depths decrease with the index)
        w = ndimage.correlate1d(ndimage.correlate1d(np.ones((s, s)), k, 0, mode="constant"), k, 1, mode="constant")
        b = np.stack([ndimage.correlate1d(ndimage.correlate1d(lay[..., c].astype(np.float64), k, 0, mode="constant"),
                                          k, 1, mode="constant") for c in range(4)], -1) / w[..., None]
        out = b if out is None else b + (1 - b[..., 3:]) * out
    return out


def _peer_cv2(layers, kernels):
    s = layers.shape[1]
    out = None
    for lay, k in zip(layers, kernels):  # back to front
        k32 = np.asarray(k, np.float32)
        w = cv2.sepFilter2D(np.ones((s, s), np.float32), -1, k32, k32, borderType=cv2.BORDER_CONSTANT)
        b = cv2.sepFilter2D(np.ascontiguousarray(lay, np.float32), -1, k32, k32, borderType=cv2.BORDER_CONSTANT) / w[..., None]
        out = b if out is None else b + (1 - b[..., 3:]) * out
    return out


def run(size: str = "full"):
    s, n_layers, radius = SIZES[size]
    layers, depths = _scene(s, n_layers)
    variances = np.linspace(0.0, (radius / 3) ** 2, n_layers).astype(np.float32)[::-1].copy()
    kernels = np.asarray(jax.vmap(lambda t: dof.gaussian_kernel(t, radius))(jnp.asarray(variances)), np.float64)
    lay_j, z_j, t_j = jnp.asarray(layers), jnp.asarray(depths), jnp.asarray(variances)
    one = jax.jit(lambda lay, z, t: dof.render_layers(lay, z, t, radius))
    n_frames = 8
    schedules = jnp.stack([jnp.linspace(variances[0], 0, n_frames)] + [jnp.full(n_frames, v) for v in variances[1:-1]]
                          + [jnp.linspace(0, variances[0], n_frames)], 1)
    pull = jax.jit(jax.vmap(lambda lay, z, t: dof.render_layers(lay, z, t, radius), (None, None, 0)))  # layers as arguments, not constants
    sched_np = np.asarray(schedules)
    ks_np = [np.asarray(jax.vmap(lambda t: dof.gaussian_kernel(t, radius))(jnp.asarray(row)), np.float64) for row in sched_np]

    def check(a, b):
        np.testing.assert_allclose(np.asarray(a, np.float64), b, atol=2e-5)

    rows = [
        compare(f"layered depth of field, {n_layers} layers", f"{s}px r{radius}", lambda: one(lay_j, z_j, t_j),
                "scipy.ndimage.correlate1d + over", lambda: _peer(layers, kernels),
                copy_floor((lay_j,), (s, s, 4), np.float32), check=check),
        compare(f"focus pull, {n_frames} frames", f"{s}px r{radius}", lambda: pull(lay_j, z_j, schedules),
                "scipy.ndimage, frame by frame", lambda: np.stack([_peer(layers, k) for k in ks_np]),
                copy_floor((lay_j,), (n_frames, s, s, 4), np.float32), check=check),
    ]
    if cv2 is not None:
        rows += [
            compare(f"layered depth of field, {n_layers} layers", f"{s}px r{radius}", lambda: one(lay_j, z_j, t_j),
                    "cv2.sepFilter2D + over", lambda: _peer_cv2(layers, kernels),
                    copy_floor((lay_j,), (s, s, 4), np.float32), check=check),
            compare(f"focus pull, {n_frames} frames", f"{s}px r{radius}", lambda: pull(lay_j, z_j, schedules),
                    "cv2.sepFilter2D, frame by frame", lambda: np.stack([_peer_cv2(layers, k) for k in ks_np]),
                    copy_floor((lay_j,), (n_frames, s, s, 4), np.float32), check=check),
        ]
    return rows


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
