"""GG III.7: many interpolating Bézier curves, from data points to curve samples.

Sizes: tiny n=16 curves, m=8 parameters; full n=20000, m=64; degree k=7 (the C code's largest
but one), d=3.

The job: ``n`` point sets of ``k + 1`` points in 3-D; find each interpolating Bézier curve
(control points from the data at the nodes ``j / k``) and evaluate it at ``m`` parameters.

* ours (two rows): ``interpolating_control_points`` (the exact ``M⁻¹`` table, one batched product)
  followed either by ``de_casteljau`` for every (curve, parameter) pair, or, since all curves share
  the same ``m`` parameters, by one product with the ``(m, k+1)`` matrix of ``bernstein_basis``
  (a GEMM); jitted, float32.
* peer: ``scipy.linalg.solve`` with the Bernstein matrix for all ``3 n`` right-hand sides at once,
  then one ``scipy.interpolate.BPoly`` holding every curve (coefficients ``(k+1, 1, n, 3)``),
  evaluated at the ``m`` parameters, float64 (scipy's only choice). This is what a scipy user writes;
  it pays for a factorization the gem's table avoids and for float64.
* a second peer, for the third row: the same algorithm as ours in NumPy, float32: the ``(m, k+1)``
  product of the basis at the parameters and the exact ``M⁻¹`` precomputed once (outside the timing),
  then one BLAS product with all ``3 n`` data columns. It separates what the algorithm gains (rows 1-2
  against scipy) from what JAX's compilation gains (row 3).
* floor: read ``V`` and ``t``, write an ``(n, m, 3)`` array.
"""

from __future__ import annotations

from math import comb

import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg
from scipy.interpolate import BPoly

from benchmarks._harness import compare, copy_floor
from gems.transform.bezier_interpolation import bernstein_basis, de_casteljau, interpolating_control_points, inverse_matrix

SIZES = {"tiny": (16, 8, 7), "full": (20_000, 64, 7)}  # (curves n, parameters m, degree k)


def run(size: str = "full"):
    n, m, k = SIZES[size]
    rng = np.random.default_rng(0)
    V64 = rng.standard_normal((n, k + 1, 3))
    t64 = np.linspace(0.0, 1.0, m)
    V, t = jnp.asarray(V64, jnp.float32), jnp.asarray(t64, jnp.float32)

    @jax.jit
    def ours_fn(V, t):
        return de_casteljau(interpolating_control_points(V)[:, None], t)  # (n, m, 3)

    @jax.jit
    def ours_basis_fn(V, t):
        return jnp.einsum("mi,nid->nmd", bernstein_basis(k, t), interpolating_control_points(V))

    nodes = np.arange(k + 1) / k
    M = np.array([[comb(k, i) * (1 - tj) ** (k - i) * tj**i for i in range(k + 1)] for tj in nodes])

    def peer_fn():
        rhs = np.moveaxis(V64, 1, 0).reshape(k + 1, n * 3)  # all coordinates of all curves at once
        P = scipy.linalg.solve(M, rhs).reshape(k + 1, 1, n, 3)
        return np.moveaxis(BPoly(P, [0.0, 1.0])(t64), 0, 1)  # (m, n, 3) -> (n, m, 3)

    BMinv = np.asarray(bernstein_basis(k, t) @ inverse_matrix(k, jnp.float32), np.float32)  # (m, k+1)
    V32 = np.asarray(V)

    def numpy_fn():
        cols = np.moveaxis(V32, 1, 0).reshape(k + 1, n * 3)
        return np.ascontiguousarray(np.moveaxis((BMinv @ cols).reshape(m, n, 3), 0, 1))  # (n, m, 3)

    def check(a, b):
        np.testing.assert_allclose(np.asarray(a), b, atol=2e-4 * max(1.0, float(np.abs(b).max())))

    floor = copy_floor((V, t), (n, m, 3), jnp.float32)
    return [
        compare(
            f"III.7 Bézier interp. k={k} de Casteljau",
            size, lambda: ours_fn(V, t), "scipy solve + BPoly", peer_fn, floor, check=check,
        ),
        compare(
            f"III.7 Bézier interp. k={k} basis matrix",
            size, lambda: ours_basis_fn(V, t), "scipy solve + BPoly", peer_fn, floor, check=check,
        ),
        compare(
            f"III.7 Bézier interp. k={k} basis matrix",
            size, lambda: ours_basis_fn(V, t), "numpy B M^-1 product (f32)", numpy_fn, floor, check=check,
        ),
    ]
