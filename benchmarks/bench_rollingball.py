"""GG II.3: compose the rolling-ball rotations of many mouse paths.

Sizes: tiny 8 paths of 64 mouse events, full 1000 paths of 1000 events.

The job: given mouse positions ``(B, N + 1, 2)`` (pixels), return the net rotation of each path, every event
turning the object about the screen axis ``(-dy, dx, 0)/dr`` by ``arctan(dr/R)`` and composed in the space
frame (the new event acts last).

* ours: ``gems.numerical.rollingball.roll_path_quaternion``, jitted, float32 (JAX's default): a ``lax.scan``
  over the events, each a half-angle quaternion ``normalize(R + √(R² + dr²), -dy, dx, 0)`` and one Hamilton
  product per path.
* peer: SciPy, float64 (its only choice): the rotation vectors of all events in one vectorised NumPy
  expression, then the events composed in a Python loop of batched ``Rotation`` products
  (``Rotation.from_rotvec(v[:, k]) * r``), which is how SciPy composes a sequence (it has no scan).
* floor: read the positions, write a ``(B, 4)`` array.

The sequential composition is inherently a loop of ``N`` dependent steps; ours fuses the step into one compiled
loop body, SciPy pays Python and object overhead per step. Agreement is checked (as rotation matrices) first.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from scipy.spatial.transform import Rotation

from benchmarks._harness import compare, copy_floor
from gems.numerical.rollingball import roll_path_quaternion
from gems.transform.quaternion import to_matrix

SIZES = {"tiny": (8, 64), "full": (1000, 1000)}
R = 100.0


def run(size: str = "full"):
    b, n = SIZES[size]
    rng = np.random.default_rng(0)
    pts64 = np.cumsum(rng.normal(size=(b, n + 1, 2)) * 3.0, axis=1)
    pts = jnp.asarray(pts64, jnp.float32)
    ours_fn = jax.jit(roll_path_quaternion)

    def peer_fn():
        d = np.diff(pts64, axis=1)
        dr = np.hypot(d[..., 0], d[..., 1])
        scale = np.divide(np.arctan2(dr, R), dr, out=np.zeros_like(dr), where=dr > 0)
        v = np.stack([-d[..., 1], d[..., 0], np.zeros_like(dr)], -1) * scale[..., None]
        r = Rotation.identity(b)
        for k in range(n):
            r = Rotation.from_rotvec(v[:, k]) * r
        return r

    def check(a, r):
        np.testing.assert_allclose(np.asarray(jax.jit(to_matrix)(a)), r.as_matrix(), atol=2e-4)

    floor = copy_floor((pts,), (b, 4), jnp.float32)
    return [
        compare(f"II.3 rolling-ball paths ({b}x{n} events)", size, lambda: ours_fn(pts, R),
                "scipy Rotation, loop over events", peer_fn, floor, check=check),
    ]
