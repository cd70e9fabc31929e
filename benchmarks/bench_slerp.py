"""GG III.1: pairwise slerp of many random quaternion pairs, one parameter per pair.

Sizes: tiny 10³ pairs, full 10⁶ pairs.

The job: given arrays of start keys ``q0``, end keys ``q1`` (unit quaternions, scalar first) and
one parameter ``t`` per pair, return the interpolated quaternions.

* ours (two rows): ``gems.transform.quaternion.slerp``, jitted and batched, float32 (JAX's
  default); once with ``spins=0`` (the job scipy can do) and once with one extra spin per pair
  (the gem's extension, which scipy has no option for; same cost).
* peer: what ``scipy.spatial.transform.Slerp`` does between two keys, vectorised over all pairs
  (``Slerp`` itself holds one key sequence, so a per-pair ``Slerp`` object would be far slower):
  ``r0 * Rotation.from_rotvec(t * (r0.inv() * r1).as_rotvec())`` on ``Rotation`` objects built
  beforehand (the conversions from and to quaternions are not timed), float64 (scipy's only choice).
* floor: read ``q0``, ``q1`` and ``t``, write an ``(n, 4)`` array.

What bounds ours (see ``slerp``'s docstring, *Cost*): per pair one arctangent, one sine and cosine,
three reciprocal square roots and six dot products; on a CPU the compiled program is a chain of fused
loops, split by XLA at each expensive value with several users, so the memory traffic of those
intermediates, well above the floor, sets the time for large batches.

Agreement is checked (as rotations, since ``q`` and ``-q`` are the same) before timing.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from scipy.spatial.transform import Rotation

from benchmarks._harness import compare, copy_floor
from gems.transform.quaternion import slerp, to_matrix

SIZES = {"tiny": 10**3, "full": 10**6}


def run(size: str = "full"):
    n = SIZES[size]
    rng = np.random.default_rng(0)
    q0_64 = rng.standard_normal((n, 4))
    q1_64 = rng.standard_normal((n, 4))
    q0_64 /= np.linalg.norm(q0_64, axis=-1, keepdims=True)
    q1_64 /= np.linalg.norm(q1_64, axis=-1, keepdims=True)
    t64 = rng.uniform(0.0, 1.0, n)
    q0, q1, t = (jnp.asarray(x, jnp.float32) for x in (q0_64, q1_64, t64))

    ours_fn = jax.jit(slerp)
    spins = jnp.ones(n, jnp.int32)

    r0 = Rotation.from_quat(q0_64, scalar_first=True)
    r1 = Rotation.from_quat(q1_64, scalar_first=True)
    t_col = t64[:, None]

    def peer_fn():  # conversions done above, not timed
        return r0 * Rotation.from_rotvec(t_col * (r0.inv() * r1).as_rotvec())

    def check(a, b):
        ma = np.asarray(jax.jit(to_matrix)(a))
        np.testing.assert_allclose(ma, b.as_matrix(), atol=2e-5)

    def check_spin(a, b):
        # one extra spin ends at the same rotations only at t = 1; in between it is checked as a
        # rotation about the same axis: the k = 1 quaternion is the k = 0 one times exp(tπ û),
        # so ours(k=1)·ours(k=0)* has angle 2π t (mod 2π) in 3-D.
        a0 = np.asarray(ours_fn(q0, q1, t, 0), np.float64)
        a1 = np.asarray(a, np.float64)
        w = np.abs(np.sum(a0 * a1, axis=-1))  # |cos(angle/2)| of the relative rotation
        np.testing.assert_allclose(w, np.abs(np.cos(np.pi * t64)), atol=1e-4)

    floor = copy_floor((q0, q1, t), (n, 4), jnp.float32)
    return [
        compare(f"III.1 slerp k=0 ({n:.0e} pairs)", size, lambda: ours_fn(q0, q1, t, 0),
                "scipy Rotation rotvec (Slerp's way)", peer_fn, floor, check=check),
        compare(f"III.1 slerp k=1 ({n:.0e} pairs)", size, lambda: ours_fn(q0, q1, t, spins),
                "scipy (no spin option; k=0 shown)", peer_fn, floor, check=check_spin),
    ]
