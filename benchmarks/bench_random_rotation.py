"""Uniform random rotations (GG III.4, III.6): ours vs ``scipy.spatial.transform.Rotation.random``.

``ours``: :func:`gems.transform.random_rotation.arvo_random` (matrices straight from the cube, no
quaternion in between) and :func:`~gems.transform.random_rotation.subgroup_random` (quaternions),
jitted, float32, from one key. ``peer``: scipy's ``Rotation.random`` (four Gaussians normalised,
float64) followed by ``as_matrix()`` / ``as_quat(scalar_first=True)``. ``floor``: writing the
output (36 MB of matrices at full size) and nothing else.

Where the time goes in ours (measured with the jitted HLO and by timing the pieces): one Threefry-2x32
evaluation per rotation (64 random bits, cut into the three cube coordinates), two sine-cosine pairs by the
turn-based polynomial, two square roots, and the output's memory traffic. XLA:CPU writes the interleaved
``(n, 3, 3)`` output in one loop over its entries, evaluating for each entry the part of the formula that
entry needs; a hash fused into that loop would run nine times per matrix in scalar code, so the module
computes the words in a two-chunk loop first (a fusion boundary XLA keeps: the hash runs once per rotation,
vectorised, and its 8 bytes per point go through memory). Before that change the sampler ran 1.3-1.5x
slower (CPU time, same process, same stream). What remains above the floor is the per-entry loop of the
output fusion; on a GPU the same code is one kernel.
"""

from __future__ import annotations

import jax
import numpy as np
from scipy.spatial.transform import Rotation

from benchmarks._harness import compare, copy_floor
from gems.transform.random_rotation import arvo_random, subgroup_random

SIZES = {"tiny": 10**3, "full": 10**6}


def _check_rotations(ours, peer):
    """Both outputs are batches of rotations of the same shape (the samples themselves differ)."""
    a, b = np.asarray(ours, np.float64), np.asarray(peer, np.float64)
    assert a.shape == b.shape, (a.shape, b.shape)
    if a.shape[-1] == 4:
        np.testing.assert_allclose(np.linalg.norm(a, axis=-1), 1, atol=1e-5)
    else:
        np.testing.assert_allclose(np.swapaxes(a, -1, -2) @ a, np.broadcast_to(np.eye(3), a.shape), atol=1e-5)


def run(size: str = "full"):
    n = SIZES[size]
    key = jax.random.key(0)
    rng = np.random.default_rng(0)

    matrices = jax.jit(lambda k: arvo_random(k, (n,)))
    quats = jax.jit(lambda k: subgroup_random(k, (n,)))
    kd = jax.random.key_data(key)
    return [
        compare(
            "random rotation matrices (Arvo)",
            f"{n:.0e}",
            lambda: matrices(key),
            "scipy Rotation.random().as_matrix()",
            lambda: Rotation.random(n, rng=rng).as_matrix(),
            copy_floor((kd,), (n, 3, 3), np.float32),
            check=_check_rotations,
        ),
        compare(
            "random unit quaternions (subgroup)",
            f"{n:.0e}",
            lambda: quats(key),
            "scipy Rotation.random().as_quat()",
            lambda: Rotation.random(n, rng=rng).as_quat(scalar_first=True),
            copy_floor((kd,), (n, 4), np.float32),
            check=_check_rotations,
        ),
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
