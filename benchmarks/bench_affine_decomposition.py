"""GG III.3 / III.2: decomposing many affine and projective matrices.

Sizes: tiny 64 matrices; full 100 000 matrices (float64).

* ours: :func:`gems.transform.affine_decomposition.decompose_affine` (Householder QR, the scale / shear /
  rotation / quaternion / translation of every 4 x 4 affine matrix), jitted and batched; and
  :func:`gems.transform.projective_decomposition.affine_then_projective` (one batched linear solve).
* peer: NumPy's batched ``np.linalg.qr`` with the same sign fix and the divisions that give the shears
  (what a user would write without the module; no quaternion), and for the projective split
  ``np.linalg.solve`` on the transposed blocks.
* floor: read the matrices, write an output of the same size.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from benchmarks._harness import compare, copy_floor
from gems.transform.affine_decomposition import decompose_affine
from gems.transform.projective_decomposition import affine_then_projective

SIZES = {"tiny": 64, "full": 100_000}


def _affine(n):
    rng = np.random.default_rng(3)
    M = np.zeros((n, 4, 4))
    M[:, :3, :] = rng.normal(size=(n, 3, 4))
    M[:, 3, 3] = 1.0
    return M


def numpy_unmatrix(M):
    L, t = M[:, :3, :3], M[:, :3, 3]
    Q, U = np.linalg.qr(L)
    s = np.sign(np.diagonal(U, axis1=1, axis2=2))
    s[s == 0] = 1
    Q, U = Q * s[:, None, :], U * s[:, :, None]
    flip = np.linalg.det(Q) < 0
    Q[flip, :, 2] *= -1
    U[flip, 2, :] *= -1
    d = np.diagonal(U, axis1=1, axis2=2)
    shear = np.stack([U[:, 0, 1] / d[:, 1], U[:, 0, 2] / d[:, 2], U[:, 1, 2] / d[:, 2]], -1)
    return t, Q, shear, d


def run(size="full"):
    n = SIZES[size]
    with jax.enable_x64(True):
        M = _affine(n)
        Mj = jnp.asarray(M)
        ours = jax.jit(decompose_affine)
        rows = [
            compare(
                "affine_decomposition.decompose_affine", size, lambda: ours(Mj), "numpy.linalg.qr + sign fix",
                lambda: numpy_unmatrix(M), copy_floor((Mj,), (n, 4, 4), jnp.float64),
                check=lambda a, b: np.testing.assert_allclose(np.asarray(a.scale), b[3], rtol=1e-8),
            )
        ]
        P = np.random.default_rng(4).normal(size=(n, 4, 4))
        Pj = jnp.asarray(P)
        proj = jax.jit(affine_then_projective)

        def peer():
            om = np.linalg.solve(np.swapaxes(P[:, :3, :3], 1, 2), P[:, 3, :3, None])[..., 0]
            return om, P[:, 3, 3] - np.sum(P[:, :3, 3] * om, -1)

        rows.append(
            compare(
                "projective_decomposition.affine_then_projective", size, lambda: proj(Pj), "numpy.linalg.solve",
                peer, copy_floor((Pj,), (n, 4, 4), jnp.float64),
                check=lambda a, b: np.testing.assert_allclose(np.asarray(a.omega), b[0], rtol=1e-6, atol=1e-9),
            )
        )
    return rows


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
