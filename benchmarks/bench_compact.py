"""Compact Cubes (GG III, I.5): ours vs VTK's grid vertex clustering (``vtkQuadricClustering``).

Compact Cubes is vertex clustering on the cells of the dual grid: the cubes of side 1 centred on the sample points.
VTK's ``vtkQuadricClustering`` (Lindstrom's out-of-core simplification, after Rossignac and Borrel's clustering) with
unit bins whose origin is ``(-0.5, -0.5, -0.5)`` therefore builds the *same* mesh topology, and places each cluster
at the point minimising its quadric error instead of at the satellites' mean; the check asserts equal vertex and
triangle counts. ``ours``: :func:`gems.image.compact.compact_padded` (jitted, float32, on the mesh padded to
power-of-two capacities; the padding removal on the host is not timed). ``peer``: the VTK filter on the same mesh
(float64 points; wrapping the arrays into a ``vtkPolyData`` is done once, not timed). ``floor``: reading the mesh
and writing an output of its size. Input: skimage's Marching Cubes of a gyroid (full: 48³, tiny: 16³).
"""

from __future__ import annotations

import numpy as np

from benchmarks._harness import compare, copy_floor
from gems.image.compact import _capacity, compact_padded

SIZES = {"tiny": 16, "full": 48}


def _gyroid(n):
    p = 2 * np.pi * (np.indices((n, n, n)).astype(np.float64) + 0.37) / 11.0
    return np.sin(p[0]) * np.cos(p[1]) + np.sin(p[1]) * np.cos(p[2]) + np.sin(p[2]) * np.cos(p[0])


def run(size: str = "full"):
    from gems.viz import pyvista as pv  # configures VTK before it loads
    from skimage.measure import marching_cubes
    from vtkmodules.vtkFiltersCore import vtkQuadricClustering

    import jax.numpy as jnp

    n = SIZES[size]
    shape = (n, n, n)
    v, f, _, _ = marching_cubes(_gyroid(n), 0.0)
    vp = np.zeros((_capacity(len(v)), 3), np.float32)
    vp[: len(v)] = v
    fp = np.zeros((_capacity(len(f)), 3), np.int32)
    fp[: len(f)] = f
    vp, fp, nv = jnp.asarray(vp), jnp.asarray(fp), jnp.int32(len(v))

    qc = vtkQuadricClustering()
    qc.SetInputData(pv.PolyData.from_regular_faces(v.astype(np.float64), f))
    qc.SetAutoAdjustNumberOfDivisions(False)
    qc.SetDivisionOrigin(-0.5, -0.5, -0.5)
    qc.SetDivisionSpacing(1.0, 1.0, 1.0)

    def peer():
        qc.Modified()
        qc.Update()
        return qc.GetOutput()

    def check(ours, out):
        _, vert_ok, _, face_ok = ours
        assert int(vert_ok.sum()) == out.GetNumberOfPoints() and int(face_ok.sum()) == out.GetNumberOfCells()

    return [
        compare(
            f"I.5 compact cubes (gyroid {n}^3, {len(f)} tri.)",
            size,
            lambda: compact_padded(vp, fp, shape, nv),
            "VTK vtkQuadricClustering (same bins)",
            peer,
            copy_floor((vp, fp), (len(vp), 3), jnp.float32),
            check=check,
        )
    ]
