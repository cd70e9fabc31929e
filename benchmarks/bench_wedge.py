"""Generalised cross products (GG III, II.8): ours vs NumPy.

``ours``: :func:`gems.numerical.wedge.cross_nd`, jitted, float32, on a batch of n - 1 vectors of R^n.
``peer``: for n = 3, ``numpy.cross``; for n = 5, the same cofactor expansion in NumPy (``numpy.linalg.det`` of the
five 4 x 4 minors, batched), and the null-space route: the last right singular vector of each 4 x 5 matrix
(``numpy.linalg.svd``), scaled by the product of the singular values (the 4-volume) and signed by
``det[V; c]``. All three compute the same vector; the check asserts it. ``floor``: reading the input and
writing the output.

What to expect: n = 3 is a handful of multiply-adds per vector, so both are memory-bound and near the floor; for
n = 5 ours unrolls five 4 x 4 LU determinants in one fused loop, while the SVD route does far more arithmetic
than the answer needs.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from benchmarks._harness import assert_close, compare, copy_floor
from gems.numerical.wedge import cross_nd

SIZES = {"tiny": 10**3, "full": 10**6}


def _numpy_cofactor(vs):
    n = vs.shape[-1]
    cols = [[j for j in range(n) if j != i] for i in range(n)]
    return np.stack([(-1.0) ** (n - 1 + i) * np.linalg.det(vs[..., :, cols[i]]) for i in range(n)], axis=-1)


def _numpy_svd(vs):
    _, s, vt = np.linalg.svd(vs)  # vs: (N, n-1, n); vt[..., -1, :] spans the null space
    c = vt[..., -1, :] * np.prod(s, axis=-1, keepdims=True)
    sign = np.sign(np.linalg.det(np.concatenate([vs, c[..., None, :]], axis=-2)))
    return c * sign[..., None]


def run(size: str = "full"):
    n_batch = SIZES[size]
    rng = np.random.default_rng(0)
    v3 = rng.standard_normal((n_batch, 2, 3)).astype(np.float32)
    n5 = max(n_batch // 10, 100)
    v5 = rng.standard_normal((n5, 4, 5)).astype(np.float32)
    ours = jax.jit(cross_nd)
    j3, j5 = jnp.asarray(v3), jnp.asarray(v5)
    v5d = v5.astype(np.float64)
    return [
        compare(
            "cross product, 3-D",
            f"{n_batch:.0e}",
            lambda: ours(j3),
            "numpy.cross",
            lambda: np.cross(v3[:, 0], v3[:, 1]),
            copy_floor((j3,), (n_batch, 3), np.float32),
            check=assert_close(1e-4),
        ),
        compare(
            "generalised cross product, 5-D",
            f"{n5:.0e}",
            lambda: ours(j5),
            "numpy.linalg.det cofactors",
            lambda: _numpy_cofactor(v5d),
            copy_floor((j5,), (n5, 5), np.float32),
            check=assert_close(1e-3),
        ),
        compare(
            "generalised cross product, 5-D",
            f"{n5:.0e}",
            lambda: ours(j5),
            "numpy.linalg.svd null space",
            lambda: _numpy_svd(v5d),
            copy_floor((j5,), (n5, 5), np.float32),
            check=assert_close(1e-3),
        ),
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
