"""Compact Cubes (GG III, I.5): ours vs VTK's grid vertex clustering and vs a NumPy clustering.

Compact Cubes is vertex clustering on the cells of the dual grid: the cubes of side 1 centred on the sample points.
Two rows:

* ``compact_padded`` (the jitted core, float32, on the mesh padded to power-of-two capacities; its outputs are the
  padded mesh, the host pass that removes the padding is not timed) vs VTK's ``vtkQuadricClustering`` with unit
  bins whose origin is ``(-0.5, -0.5, -0.5)`` and ``UseInputPoints`` on (its cheapest mode: each cluster is
  represented by one of its own vertices instead of the quadric minimiser). VTK builds the *same triangles*; it
  still accumulates a quadric per bin, so it does somewhat more work than the gem asks for. The check compares the
  triangles as triples of bins, not just the counts. Wrapping the arrays into a ``vtkPolyData`` is done once.
* ``compact_cubes`` (end to end: NumPy arrays in, the finished compact mesh out, host pass included) vs the same
  job in ten lines of NumPy (``np.unique`` + ``np.bincount``). The check compares the meshes (triangles as vertex
  positions, to 1e-4 cell).

``floor``: reading the mesh and writing an output of its size. Input: skimage's Marching Cubes of a gyroid
(full: 48³, tiny: 16³).
"""

from __future__ import annotations

import numpy as np

from benchmarks._harness import compare, copy_floor
from gems.image.compact import _capacity, compact_cubes, compact_padded

SIZES = {"tiny": 16, "full": 48}


def _gyroid(n):
    p = 2 * np.pi * (np.indices((n, n, n)).astype(np.float64) + 0.37) / 11.0
    return np.sin(p[0]) * np.cos(p[1]) + np.sin(p[1]) * np.cos(p[2]) + np.sin(p[2]) * np.cos(p[0])


def _numpy_clustering(v, f, shape):
    """The gem's two steps in NumPy: satellites by rounding, means by bincount, faces with distinct clusters."""
    gid = np.ravel_multi_index(np.floor(v + 0.5).astype(np.int64).T, shape)
    _, label = np.unique(gid, return_inverse=True)
    label = label.reshape(-1)
    means = np.stack([np.bincount(label, v[:, i]) for i in range(3)], 1) / np.bincount(label)[:, None]
    lf = label[f]
    lf = lf[(lf[:, 0] != lf[:, 1]) & (lf[:, 1] != lf[:, 2]) & (lf[:, 0] != lf[:, 2])]
    used, new_faces = np.unique(lf, return_inverse=True)
    return means[used], new_faces.reshape(-1, 3)


def _triangles(verts, faces):
    """A mesh as a sorted array of its triangles' corner positions (independent of vertex numbering)."""
    t = np.round(np.asarray(verts, np.float64)[np.asarray(faces)], 4).reshape(len(faces), -1)
    return t[np.lexsort(t.T[::-1])]


def vtk_grid_clustering(v, f):
    """VTK's ``vtkQuadricClustering`` set up as Compact Cubes: unit bins centred on the grid points, each cluster
    represented by one of its own input vertices (rounding a representative gives its bin). Call ``Update()``.

    Bare ``vtkmodules``, not pyvista: importing pyvista costs more CPU than the whole comparison.
    """
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
    from vtkmodules.vtkFiltersCore import vtkQuadricClustering

    poly, points, cells = vtkPolyData(), vtkPoints(), vtkCellArray()
    points.SetData(numpy_to_vtk(np.ascontiguousarray(v, np.float64), deep=True))
    cells.SetData(numpy_to_vtkIdTypeArray(np.arange(0, 3 * len(f) + 1, 3), deep=True),
                  numpy_to_vtkIdTypeArray(np.ascontiguousarray(np.reshape(f, -1), np.int64), deep=True))
    poly.SetPoints(points)
    poly.SetPolys(cells)
    qc = vtkQuadricClustering()
    qc.SetInputData(poly)
    qc.SetAutoAdjustNumberOfDivisions(False)
    qc.SetDivisionOrigin(-0.5, -0.5, -0.5)
    qc.SetDivisionSpacing(1.0, 1.0, 1.0)
    qc.SetUseInputPoints(True)
    return qc


def run(size: str = "full"):
    from skimage.measure import marching_cubes
    from vtkmodules.util.numpy_support import vtk_to_numpy

    import jax.numpy as jnp

    n = SIZES[size]
    shape = (n, n, n)
    v, f, _, _ = marching_cubes(_gyroid(n), 0.0)
    vp = np.zeros((_capacity(len(v)), 3), np.float32)
    vp[: len(v)] = v
    fp = np.zeros((_capacity(len(f)), 3), np.int32)
    fp[: len(f)] = f
    vp, fp, nv = jnp.asarray(vp), jnp.asarray(fp), jnp.int32(len(v))

    qc = vtk_grid_clustering(v, f)

    def peer():
        qc.Modified()
        qc.Update()
        return qc.GetOutput()

    def bins_of(points_, tris):
        g = np.ravel_multi_index(np.floor(np.asarray(points_) + 0.5).astype(np.int64).T, shape)[tris]
        g = np.sort(g, axis=1)
        return g[np.lexsort(g.T[::-1])]

    def check_vtk(ours, out):
        new_v, vert_ok, new_f, face_ok = (np.asarray(a) for a in ours)
        tris = vtk_to_numpy(out.GetPolys().GetConnectivityArray()).reshape(-1, 3)
        theirs = bins_of(vtk_to_numpy(out.GetPoints().GetData()), tris)
        # our grid point of each output row: the satellite of the row's representative vertex
        mine = bins_of(np.asarray(vp), new_f[face_ok])
        assert int(vert_ok.sum()) == out.GetNumberOfPoints() and np.array_equal(mine, theirs), "VTK disagrees"

    def check_numpy(ours, theirs):
        assert len(ours[1]) == len(theirs[1]) and np.allclose(_triangles(*ours), _triangles(*theirs), atol=2e-4)

    return [
        compare(
            f"I.5 compact cubes, jitted core (gyroid {n}^3, {len(f)} tri.)",
            size,
            lambda: compact_padded(vp, fp, shape, nv),
            "VTK vtkQuadricClustering (same bins, input points)",
            peer,
            copy_floor((vp, fp), (len(vp), 3), jnp.float32),
            check=check_vtk,
        ),
        compare(
            f"I.5 compact cubes, end to end (gyroid {n}^3)",
            size,
            lambda: compact_cubes(v, f, shape),
            "NumPy unique + bincount (the same job)",
            lambda: _numpy_clustering(v, f, shape),
            copy_floor((vp, fp), (len(vp), 3), jnp.float32),
            check=check_numpy,
        ),
    ]
