"""GG III.8: mass properties of many superquadrics, closed form against a fine triangle mesh.

Sizes: tiny 8 shapes on 32 × 16 meshes; full 512 shapes on 128 × 64 meshes (16 256 triangles each).

The job: for ``B`` random superquadric ellipsoids (and, in a second row, toroids) with radii in
[0.5, 2], exponents ``e, n`` in [0.3, 2.5] (and ``alpha`` in [1.3, 3]), compute the volume and the
body-frame inertia tensor (density 1).

* ours: Barr's closed forms, :func:`ellipsoid_volume` + :func:`ellipsoid_inertia` (resp. the toroid
  ones), jitted and batched over the ``B`` parameter sets, float64.
* peer: what a user without the closed forms would do: take a closed triangle mesh of each shape
  (here :func:`ellipsoid_mesh` on Barr's (u, v) grid, precomputed and *not* timed) and integrate
  over the tetrahedra (origin, a, b, c) with the divergence theorem in NumPy, float64:
  ``V = Σ det/6`` and ``∫x² = Σ det (a_x² + b_x² + c_x² + a_x b_x + b_x c_x + c_x a_x) / 60``.
  The peer's name in the table carries the mesh's largest relative error against the closed form
  over the batch: the mesh is not only slower but also only O(h²) accurate.
* floor: read the parameters, write a ``(B, 3, 3)`` array.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from benchmarks._harness import compare, copy_floor
from gems.transform.superquadric import (
    ellipsoid_inertia,
    ellipsoid_mesh,
    ellipsoid_volume,
    toroid_inertia,
    toroid_mesh,
    toroid_volume,
)

SIZES = {"tiny": (8, (32, 16)), "full": (512, (128, 64))}  # (shapes B, mesh resolution (nu, nv))


def mesh_mass_properties(points: np.ndarray, faces: np.ndarray) -> tuple[float, np.ndarray]:
    """Volume and inertia tensor (density 1, about the origin) of a closed outward-oriented mesh."""
    A, B, C = points[faces[:, 0]], points[faces[:, 1]], points[faces[:, 2]]
    det = np.einsum("ij,ij->i", A, np.cross(B, C))
    # ∫ p_i p_j over a tetrahedron (0, A, B, C) = det/120 · (Σ_v v_i v_j + (Σ_v v)_i (Σ_v v)_j)
    S = A + B + C
    second = sum((det[:, None] * X).T @ X for X in (A, B, C, S)) / 120.0
    return det.sum() / 6.0, np.trace(second) * np.eye(3) - second


def _params(B: int, toroid: bool):
    rng = np.random.default_rng(8)
    a = rng.uniform(0.5, 2.0, (B, 3))
    e, n = rng.uniform(0.3, 2.5, B), rng.uniform(0.3, 2.5, B)
    alpha = rng.uniform(1.3, 3.0, B) if toroid else None
    return a, alpha, e, n


def _row(size: str, toroid: bool):
    B, res = SIZES[size]
    a, alpha, e, n = _params(B, toroid)
    if toroid:
        points, faces = toroid_mesh(a, alpha, e, n, res)

        @jax.jit
        def ours_fn(a, alpha, e, n):
            return toroid_volume(a, alpha, e, n), toroid_inertia(a, alpha, e, n)

        args = tuple(jnp.asarray(x) for x in (a, alpha, e, n))
    else:
        points, faces = ellipsoid_mesh(a, e, n, res)

        @jax.jit
        def ours_fn(a, e, n):
            return ellipsoid_volume(a, e, n), ellipsoid_inertia(a, e, n)

        args = tuple(jnp.asarray(x) for x in (a, e, n))
    points = np.asarray(points, np.float64)

    def peer_fn():
        out = [mesh_mass_properties(P, faces) for P in points]
        return np.array([v for v, _ in out]), np.stack([I for _, I in out])

    V_exact, I_exact = (np.asarray(x) for x in ours_fn(*args))
    V_mesh, I_mesh = peer_fn()
    err = max(np.abs(V_mesh / V_exact - 1).max(), np.abs(np.diagonal(I_mesh, 0, 1, 2) / np.diagonal(I_exact, 0, 1, 2) - 1).max())

    def check(ours, peer):
        (Vo, Io), (Vp, Ip) = ours, peer
        np.testing.assert_allclose(np.asarray(Vo), Vp, rtol=0.05)
        np.testing.assert_allclose(np.diagonal(np.asarray(Io), 0, 1, 2), np.diagonal(Ip, 0, 1, 2), rtol=0.05)

    floor = copy_floor(args, (B, 3, 3), jnp.float64)
    kind = "toroid" if toroid else "ellipsoid"
    return compare(
        f"III.8 superq. {kind} V+I B={B}",
        size,
        lambda: ours_fn(*args),
        f"numpy mesh {res[0]}x{res[1]} (err {err:.1e})",
        peer_fn,
        floor,
        check=check,
    )


def run(size: str = "full"):
    with jax.enable_x64(True):
        return [_row(size, toroid=False), _row(size, toroid=True)]
