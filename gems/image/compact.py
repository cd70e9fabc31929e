"""Compact Cubes: collapsing an edge-interpolated isocontour onto the sampling grid (GG III, I.5).

Moore and Warren's post-process for any *edge-based interpolation* contourer (Marching Squares,
Marching Cubes): every contour vertex lies on a grid edge and is declared a **satellite** of the
nearer endpoint of that edge. Then

1. (topology) every triangle whose three vertices are satellites of three *distinct* grid points
   becomes the triangle of those grid points; every other triangle collapses to an edge or a point
   and is dropped;
2. (geometry) every grid point that is used is moved to the **mean of its satellites**.

Tiny triangles around a grid point vanish into the point, slivers along a grid edge become edges,
and the mesh that is left has fewer, better-shaped elements.

The per-vertex maths is JAX with static shapes (jit- and vmap-able): :func:`satellites` (which grid
point each vertex belongs to), :func:`satellite_means` (the moved grid points, by a segment sum over
the ``prod(grid_shape)`` grid points), :func:`collapse_faces` (the faces in grid-point indices and
which of them survive), :func:`compact_padded` (the whole post-process with output capacities equal
to the input sizes), :func:`edge_vertices` (the Marching-Cubes vertex as a function of the field
values, so that the moved positions are differentiable in the samples) and
:func:`triangle_quality`. The variable-size parts run on the host in NumPy: :func:`compact_cubes`
and :func:`compact_squares` (the 2-D version for ``skimage.measure.find_contours``), and the mesh
topology checks :func:`euler_characteristic`, :func:`edge_face_counts`,
:func:`nonmanifold_vertices`.

Coordinates are grid-index units (the convention of ``skimage.measure.marching_cubes`` with unit
spacing and of ``find_contours``): grid point ``(i, j, k)`` sits at position ``(i, j, k)`` and its
linear index is ``np.ravel_multi_index((i, j, k), grid_shape)`` (C order).

References: D. Moore and J. Warren, "Compact isocontours from sampled data", Graphics Gems III,
pp. 23-28 (1992); W. Lorensen and H. Cline, "Marching cubes", SIGGRAPH 1987.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_trailing_shape, is_concrete
from gems.safe_math import safe_div

__all__ = [
    "satellites",
    "satellite_means",
    "collapse_faces",
    "compact_padded",
    "compact_cubes",
    "compact_squares",
    "edge_endpoints",
    "edge_vertices",
    "triangle_quality",
    "euler_characteristic",
    "edge_face_counts",
    "nonmanifold_vertices",
]


# --------------------------------------------------------------------------------------------
# input checks (eager only for values)


_MAX_POINTS = 2**31 - 1  # linear grid indices are int32


def _grid_shape(grid_shape, dim=None) -> tuple[int, ...]:
    try:
        raw = tuple(grid_shape)
        shape = tuple(int(s) for s in raw)
    except (TypeError, ValueError) as err:
        raise ValueError(f"grid_shape must be a tuple of ints, got {grid_shape!r}") from err
    if any(s != r for s, r in zip(shape, raw)):
        raise ValueError(f"grid_shape must have integer entries, got {grid_shape!r}")
    if not shape or any(s < 1 for s in shape):
        raise ValueError(f"grid_shape must have positive entries, got {shape}")
    if dim is not None and len(shape) != dim:
        raise ValueError(f"grid_shape must have {dim} entries for points of dimension {dim}, got {shape}")
    if int(np.prod(shape, dtype=object)) > _MAX_POINTS:
        raise ValueError(f"grid_shape {shape} has more than 2**31 - 1 grid points (int32 linear indices)")
    return shape


def _points(verts, name="verts"):
    v = as_float(verts, name)
    if v.ndim < 2 or v.shape[-1] not in (2, 3):
        raise ValueError(f"{name} must have shape (..., V, 2) or (..., V, 3), got {tuple(v.shape)}")
    return v


def _check_inside(v, shape, name="verts"):
    if is_concrete(v) and v.size:
        a = np.asarray(v)
        if not np.isfinite(a).all():
            raise ValueError(f"{name} must be finite, got NaN or inf")
        hi = np.asarray(shape) - 1
        if (a < 0).any() or (a > hi).any():
            raise ValueError(f"{name} must lie inside the grid [0, n-1] of grid_shape {shape}, got values in [{a.min()}, {a.max()}]")


def _faces(faces, n_verts, name="faces"):
    f = jnp.asarray(faces)
    if not jnp.issubdtype(f.dtype, jnp.integer):
        raise ValueError(f"{name} must be integer vertex indices, got dtype {f.dtype}")
    check_trailing_shape(f, (3,), name)
    if is_concrete(f) and f.size:
        a = np.asarray(f)
        if a.min() < 0 or a.max() >= n_verts:
            raise ValueError(f"{name} index vertices 0..{n_verts - 1}, got indices in [{a.min()}, {a.max()}]")
    return f.astype(jnp.int32)


# --------------------------------------------------------------------------------------------
# the JAX core (static shapes)


def satellites(verts, grid_shape):
    """The grid point each contour vertex is a satellite of: its nearest grid point.

    Parameters
    ----------
    verts : (..., V, D) float, D = 2 or 3
        Contour vertices in grid-index coordinates (on grid edges, as an edge-interpolating
        contourer produces them).
    grid_shape : tuple of D ints
        The shape of the sampled array (static).

    Returns
    -------
    gid : (..., V) int32
        Linear (C-order) index of the nearest grid point, ``round`` with the tie rule
        ``floor(x + 0.5)``: a vertex exactly at an edge's midpoint goes to the endpoint with the
        larger index. The rule is a function of the position only, so every cell that shares the
        edge makes the same choice, as the gem requires (GG III, I.5, p. 25).

    Notes
    -----
    Under ``jit`` vertices outside the grid are clipped to its boundary (eagerly they raise).
    """
    v = _points(verts)
    shape = _grid_shape(grid_shape, v.shape[-1])
    _check_inside(v, shape)
    return _satellites(v, shape)


@partial(jax.jit, static_argnames=("shape",))
def _satellites(v, shape):
    idx = jnp.clip(jnp.floor(v + 0.5).astype(jnp.int32), 0, jnp.asarray(shape, jnp.int32) - 1)
    strides = np.cumprod((1,) + shape[:0:-1])[::-1].astype(np.int32)  # C-order strides
    return jnp.sum(idx * jnp.asarray(strides), axis=-1)


@partial(jax.jit, static_argnames=("num_points",))
def _segment_mean(verts, gid, num_points):
    sums = jax.ops.segment_sum(verts, gid, num_segments=num_points)
    counts = jax.ops.segment_sum(jnp.ones(gid.shape, verts.dtype), gid, num_segments=num_points)
    return safe_div(sums, counts[:, None]), counts


def satellite_means(verts, gid, num_points):
    """Step 2 of the gem: every grid point moved to the mean of its satellites.

    Parameters
    ----------
    verts : (V, D) float
        Contour vertices (grid-index units).
    gid : (V,) int
        Their grid points, from :func:`satellites`.
    num_points : int
        Number of grid points, ``prod(grid_shape)`` (static).

    Returns
    -------
    means : (num_points, D) float
        Mean satellite position of each grid point; zero for a grid point without satellites.
    counts : (num_points,) float
        Number of satellites of each grid point.

    Notes
    -----
    ``g <- (1/|S_g|) sum_{v in S_g} v`` (GG III, I.5, p. 25), a segment sum. Memory is
    ``O(num_points)``: every grid point gets a row (a 512^3 volume needs about 2 GB in float32). Differentiable in
    ``verts`` (linear); vmap over leading batch axes with ``jax.vmap``.
    """
    v = as_float(verts, "verts")
    gid = jnp.asarray(gid, jnp.int32)
    if v.ndim != 2 or gid.shape != v.shape[:1]:
        raise ValueError(f"verts must be (V, D) and gid (V,), got {tuple(v.shape)} and {tuple(gid.shape)}")
    if is_concrete(gid) and gid.size:
        g = np.asarray(gid)  # NumPy: also safe for a concrete array closed over by a jitted function
        if g.min() < 0 or g.max() >= int(num_points):
            raise ValueError(f"gid must lie in [0, {int(num_points) - 1}], got values in [{g.min()}, {g.max()}]")
    return _segment_mean(v, gid, int(num_points))


def collapse_faces(faces, gid):
    """Step 1 of the gem: each face in grid-point indices, and whether it survives.

    Parameters
    ----------
    faces : (..., F, 3) int
        Triangles as vertex indices.
    gid : (..., V) int
        Grid point of each vertex (:func:`satellites`).

    Returns
    -------
    grid_faces : (..., F, 3) int32
        The triangles with each vertex replaced by its grid point (orientation kept).
    keep : (..., F) bool
        True where the three grid points are distinct; the other faces collapse to an edge or a
        point and are dropped (GG III, I.5, p. 25).
    """
    gid = jnp.asarray(gid, jnp.int32)
    faces = _faces(faces, gid.shape[-1])
    return _collapse(faces, gid)


@jax.jit
def _collapse(faces, gid):
    g = jnp.take_along_axis(gid[..., None, :], faces.reshape(*faces.shape[:-2], 1, -1), axis=-1).reshape(faces.shape)
    keep = (g[..., 0] != g[..., 1]) & (g[..., 1] != g[..., 2]) & (g[..., 0] != g[..., 2])
    return g, keep


@partial(jax.jit, static_argnames=("grid_shape",))
def _compact_padded(verts, faces, n_verts, grid_shape):
    num = int(np.prod(grid_shape))
    cap = verts.shape[0]
    real = jnp.arange(cap) < n_verts
    gid = jnp.where(real, _satellites(verts, grid_shape), num)  # padding rows: an extra, unused segment
    means, _ = _segment_mean(verts, gid, num + 1)
    # each grid point is stored in the row of its first satellite (its representative vertex)
    rep = jax.ops.segment_min(jnp.arange(cap, dtype=jnp.int32), gid, num_segments=num + 1)
    g, keep = _collapse(faces, gid)
    new_faces = jnp.where(keep[:, None], rep[g], 0)
    vert_valid = jnp.zeros(cap, bool).at[jnp.where(keep[:, None], new_faces, cap)].set(True, mode="drop")
    new_verts = jnp.where(vert_valid[:, None], means[gid], 0)
    return new_verts, vert_valid, new_faces, keep


def compact_padded(verts, faces, grid_shape, n_verts=None):
    """Compact Cubes with static output capacities (jit-able; the host version is :func:`compact_cubes`).

    Parameters
    ----------
    verts : (V, 3) float
        Marching-Cubes vertices in grid-index coordinates (unit spacing, no offset).
    faces : (F, 3) int
        Triangles as vertex indices.
    grid_shape : tuple of 3 ints
        Shape of the sampled volume (static: ``prod(grid_shape)`` grid points are summed over).
    n_verts : int or int scalar array, optional
        Number of real vertices: rows ``n_verts:`` of ``verts`` are padding and are ignored (they
        must not be used by faces that should survive; pad ``faces`` with ``(0, 0, 0)`` rows,
        which always collapse). Default ``V``. Padding to a few fixed capacities lets one compiled
        function serve meshes of many sizes.

    Returns
    -------
    new_verts : (V, 3) float
        The used grid points moved to their satellites' mean. Grid point ``g`` is stored in row
        ``i``, the smallest index of a vertex that is a satellite of ``g``; the other rows are
        zero. A grid point is used when it is a corner of a surviving face.
    vert_valid : (V,) bool
        True for the rows that hold a used grid point.
    new_faces : (F, 3) int32
        Every face as indices into ``new_verts`` (orientation kept); zero rows for dropped faces.
    face_valid : (F,) bool
        True for the surviving faces (step 1 of the gem).

    Notes
    -----
    The number of used grid points never exceeds ``V`` (each has a satellite), so the capacities
    always suffice; only segment sums, a segment minimum, gathers and one scatter are compiled (no
    sort, no cumulative sum). :func:`compact_cubes` removes the holes on the host. Differentiable in ``verts`` for a fixed assignment of satellites (the positions
    are means). Under ``jit`` vertices outside the grid are clipped to it.
    """
    v = as_float(verts, "verts")
    check_trailing_shape(v, (3,), "verts")
    if v.ndim != 2:
        raise ValueError(f"verts must have shape (V, 3), got {tuple(v.shape)}")
    shape = _grid_shape(grid_shape, 3)
    _check_inside(v, shape)
    f = _faces(faces, v.shape[0])
    n = v.shape[0] if n_verts is None else n_verts
    if is_concrete(n) and not 0 <= int(n) <= v.shape[0]:
        raise ValueError(f"n_verts must lie in [0, {v.shape[0]}], got {n}")
    return _compact_padded(v, f, jnp.asarray(n, jnp.int32), shape)


def compact_cubes(verts, faces, grid_shape):
    """Compact Cubes (GG III, I.5): the collapsed mesh as NumPy arrays of their true sizes.

    Parameters
    ----------
    verts : (V, 3) float
        Marching-Cubes vertices, grid-index coordinates (``skimage.measure.marching_cubes`` with
        the default unit spacing).
    faces : (F, 3) int
        Its triangles.
    grid_shape : tuple of 3 ints
        Shape of the sampled volume.

    Returns
    -------
    new_verts : (n, 3) ndarray
        Moved grid points (n <= V), ordered by their first satellite in ``verts``.
    new_faces : (m, 3) ndarray of int
        Surviving triangles, orientation kept, in their input order.

    Examples
    --------
    >>> from skimage.measure import marching_cubes
    >>> x = np.indices((24, 24, 24)).astype(float) - 11.5
    >>> v, f, _, _ = marching_cubes(np.sqrt((x**2).sum(0)) - 8.3, 0.0)
    >>> cv, cf = compact_cubes(v, f, (24, 24, 24))
    >>> len(cf) < len(f)
    True
    """
    v = np.asarray(verts)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[-1] != 3:
        raise ValueError(f"verts must have shape (V, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[-1] != 3:
        raise ValueError(f"faces must have shape (F, 3), got {f.shape}")
    if not np.issubdtype(f.dtype, np.integer) and f.size:
        raise ValueError(f"faces must be integer vertex indices, got dtype {f.dtype}")
    # pad to power-of-two capacities, so that one compilation serves meshes of similar sizes
    cap_v, cap_f = _capacity(len(v)), _capacity(len(f))
    vp = np.zeros((cap_v, 3), v.dtype if np.issubdtype(v.dtype, np.floating) else np.float32)
    vp[: len(v)] = v
    fp = np.zeros((cap_f, 3), f.dtype if np.issubdtype(f.dtype, np.integer) else np.int32)  # empty faces: int32
    if f.size:
        fp[: len(f)] = f
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(f"faces index vertices 0..{len(v) - 1}, got indices in [{f.min()}, {f.max()}]")
    nv, vv, nf, fv = (np.asarray(a) for a in compact_padded(vp, fp, grid_shape, len(v)))
    rows = np.flatnonzero(vv)
    remap = np.full(len(vv), -1, np.int64)
    remap[rows] = np.arange(len(rows))
    return nv[rows], remap[nf[fv]]


def compact_squares(contours, grid_shape):
    """Compact Squares: the 2-D version, for the polylines of ``skimage.measure.find_contours``.

    Parameters
    ----------
    contours : list of (N_i, 2) float arrays
        Polylines in grid-index (row, column) coordinates; a closed one repeats its first point
        at the end, as ``find_contours`` returns it.
    grid_shape : tuple of 2 ints
        Shape of the sampled image.

    Returns
    -------
    new_contours : list of (M_i, 2) ndarrays
        Each polyline with consecutive satellites of one grid point merged into that grid point,
        moved to the mean of *all* its satellites (of every polyline: two polylines that share a
        grid point meet there). Closed polylines stay closed (first point repeated). A polyline
        that collapses to a single grid point is dropped.
    """
    shape = _grid_shape(grid_shape, 2)
    pieces = [np.asarray(c, dtype=np.float64) for c in contours]
    for i, c in enumerate(pieces):
        if c.size and (c.ndim != 2 or c.shape[1] != 2):
            raise ValueError(f"contours[{i}] must have shape (N, 2), got {c.shape}")
    pieces = [c.reshape(-1, 2) for c in pieces]
    if not pieces:
        return []
    closed = [len(c) > 2 and np.array_equal(c[0], c[-1]) for c in pieces]
    body = [c[:-1] if cl else c for c, cl in zip(pieces, closed)]
    allv = np.concatenate(body)
    _check_inside(allv, shape, "contours")
    # padded to a power-of-two length, so that one compilation serves contours of similar sizes
    num, cap = int(np.prod(shape)), _capacity(len(allv))
    padded = np.zeros((cap, 2), jnp.result_type(float))  # float64 under x64
    padded[: len(allv)] = allv
    gid = np.array(_satellites(jnp.asarray(padded), shape))
    gid[len(allv) :] = num  # padding rows: an extra, unused grid point
    means = np.asarray(_segment_mean(jnp.asarray(padded), jnp.asarray(gid), num + 1)[0])
    out, start = [], 0
    for c, cl in zip(body, closed):
        g = gid[start : start + len(c)]
        start += len(c)
        keep = np.ones(len(g), bool)
        keep[1:] = g[1:] != g[:-1]
        g = g[keep]
        if cl:
            while len(g) > 1 and g[0] == g[-1]:
                g = g[:-1]
        if len(g) < 2:
            continue
        if cl:
            g = np.append(g, g[0])
        out.append(means[g])
    return out


def edge_endpoints(verts):
    """The grid edge each edge-interpolated vertex lies on.

    Parameters
    ----------
    verts : (..., V, D) float
        Vertices on grid edges: at most one coordinate is fractional.

    Returns
    -------
    p0, p1 : (..., V, D) int32
        The edge's endpoints, ``p0 = floor(v)`` and ``p1 = p0 + e_axis`` along the fractional axis;
        ``p1 = p0`` for a vertex exactly at a grid point.

    Notes
    -----
    Eagerly, a vertex with two or more fractional coordinates (not on a grid edge) raises
    ``ValueError``; under ``jit`` it is given the edge along its largest fractional coordinate.
    """
    v = _points(verts)
    if is_concrete(v) and v.size:
        a = np.asarray(v)
        if not np.isfinite(a).all():
            raise ValueError("verts must be finite, got NaN or inf")
        off = ((a - np.floor(a)) > 0).sum(-1) > 1
        if off.any():
            raise ValueError(f"verts must lie on grid edges (at most one fractional coordinate); {int(off.sum())} do not, e.g. {a[off][0].tolist()}")
    return _edge_endpoints(v)


@jax.jit
def _edge_endpoints(v):
    p0 = jnp.floor(v)
    frac = v - p0
    axis = jnp.argmax(frac, axis=-1)
    step = (jax.nn.one_hot(axis, v.shape[-1], dtype=v.dtype) * (jnp.max(frac, axis=-1, keepdims=True) > 0)).astype(jnp.int32)
    p0 = p0.astype(jnp.int32)
    return p0, p0 + step


def edge_vertices(field, p0, p1, level=0.0):
    """Marching-Cubes vertices from the samples: the linear zero of ``field - level`` on each edge.

    Parameters
    ----------
    field : (n0, n1[, n2]) float
        The sampled function.
    p0, p1 : (V, D) int
        Edge endpoints (grid indices), from :func:`edge_endpoints`.
    level : float
        The isovalue ``c``.

    Returns
    -------
    verts : (V, D) float
        ``p0 + t (p1 - p0)`` with ``t = (c - F(p0)) / (F(p1) - F(p0))`` (Lorensen and Cline's
        interpolation; ``t = 0`` where ``F(p1) = F(p0)``, e.g. ``p1 = p0``).

    Notes
    -----
    Eagerly, endpoints outside the field raise ``ValueError``; under ``jit`` they are clamped to
    the field (JAX's gather rule), so the vertex is meaningless. Differentiable in ``field`` and ``level``; composed with :func:`satellite_means` it gives the
    moved grid points as a differentiable function of the samples (for a fixed satellite
    assignment, which is piecewise constant in the samples).
    """
    field = as_float(field, "field")
    p0, p1 = jnp.asarray(p0, jnp.int32), jnp.asarray(p1, jnp.int32)
    if p0.shape != p1.shape or p0.ndim < 1 or p0.shape[-1] != field.ndim:
        raise ValueError(f"p0 and p1 must both have shape (..., {field.ndim}), got {tuple(p0.shape)} and {tuple(p1.shape)}")
    if is_concrete(p0, p1) and p0.size:
        a, b = np.asarray(p0), np.asarray(p1)
        hi = np.asarray(field.shape) - 1
        if min(a.min(), b.min()) < 0 or (a > hi).any() or (b > hi).any():
            raise ValueError(f"p0 and p1 must index the field of shape {tuple(field.shape)}, got indices in [{min(a.min(), b.min())}, {max(a.max(), b.max())}]")
    return _edge_vertices(field, p0, p1, level)


@jax.jit
def _edge_vertices(field, p0, p1, level):
    f0 = field[tuple(jnp.moveaxis(p0, -1, 0))]
    f1 = field[tuple(jnp.moveaxis(p1, -1, 0))]
    t = safe_div(level - f0, f1 - f0)
    return p0.astype(field.dtype) + t[..., None] * (p1 - p0).astype(field.dtype)


def triangle_quality(verts, faces):
    """Shape measures of triangles: the smallest angle and the radius ratio.

    Parameters
    ----------
    verts : (V, 3) float
    faces : (F, 3) int

    Returns
    -------
    min_angle : (F,) float
        Smallest interior angle, radians (pi/3 for an equilateral triangle, 0 for a degenerate one).
    radius_ratio : (F,) float
        ``2 r / R`` (inradius over half the circumradius): 1 for an equilateral triangle, 0 for a
        degenerate one; ``16 A^2 / (P a b c)`` with area A and perimeter P.

    Notes
    -----
    A triangle of zero area (collinear or coincident corners) has both measures 0. Eagerly, NaN or
    infinite vertices raise ``ValueError``; under ``jit`` they give NaN.
    """
    v = as_float(verts, "verts")
    check_trailing_shape(v, (3,), "verts")
    f = _faces(faces, v.shape[-2])
    if is_concrete(v) and v.size and not np.isfinite(np.asarray(v)).all():
        raise ValueError("verts must be finite, got NaN or inf")
    if is_concrete(v, f) and f.ndim == 2 and v.ndim == 2:
        # eagerly, pad to power-of-two sizes so that one compilation serves meshes of similar sizes
        n_v, n_f = v.shape[0], f.shape[0]
        cv, cf = _capacity(n_v), _capacity(n_f)
        a, r = _quality(jnp.asarray(np.pad(np.asarray(v), ((0, cv - n_v), (0, 0)))), jnp.asarray(np.pad(np.asarray(f), ((0, cf - n_f), (0, 0)))))
        return a[:n_f], r[:n_f]
    return _quality(v, f)


def _capacity(k: int) -> int:
    """The power of two at or above ``k`` (at least 1)."""
    return 1 << max(int(k) - 1, 0).bit_length()


@jax.jit
def _quality(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    ea, eb, ec = c - b, a - c, b - a  # edges opposite a, b, c
    la, lb, lc = (jnp.sqrt(jnp.sum(e * e, -1)) for e in (ea, eb, ec))
    area2 = jnp.sqrt(jnp.sum(jnp.cross(eb, ec) ** 2, -1))  # twice the area
    # each angle by atan2(|cross|, dot): accurate for thin triangles too
    ang_a = jnp.arctan2(area2, -jnp.sum(eb * ec, -1))
    ang_b = jnp.arctan2(area2, -jnp.sum(ec * ea, -1))
    ang_c = jnp.arctan2(area2, -jnp.sum(ea * eb, -1))
    min_angle = jnp.where(area2 > 0, jnp.minimum(jnp.minimum(ang_a, ang_b), ang_c), 0.0)  # 0 when degenerate
    ratio = safe_div(4.0 * area2**2, (la + lb + lc) * la * lb * lc)
    return min_angle, ratio


# --------------------------------------------------------------------------------------------
# host-side topology of a triangle mesh


def _host_faces(faces) -> np.ndarray:
    f = np.asarray(faces)
    if f.ndim != 2 or f.shape[1] != 3 or not np.issubdtype(f.dtype, np.integer):
        raise ValueError(f"faces must be an (F, 3) integer array, got shape {f.shape} and dtype {f.dtype}")
    if f.size and f.min() < 0:
        raise ValueError("faces must hold non-negative vertex indices")
    return f.astype(np.int64)


def _undirected_edges(f):
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    return np.sort(e, axis=1)


def edge_face_counts(faces):
    """How many faces share each undirected edge: ``(edges (E, 2), counts (E,))``.

    A closed 2-manifold has every count equal to 2; a boundary edge has 1; a fused or folded
    mesh has edges with 3 or more (or duplicated faces).
    """
    f = _host_faces(faces)
    if not len(f):
        return np.zeros((0, 2), np.int64), np.zeros(0, np.int64)
    return np.unique(_undirected_edges(f), axis=0, return_counts=True)


def euler_characteristic(faces):
    """``chi = V - E + F`` of a triangle mesh, counting only the vertices that faces use."""
    f = _host_faces(faces)
    if not len(f):
        return 0
    return int(len(np.unique(f)) - len(edge_face_counts(f)[0]) + len(f))


def nonmanifold_vertices(faces):
    """Vertices whose faces do not form one fan: ``(vertex ids, number of fans)``.

    The faces around a manifold vertex are connected through the edges that contain the vertex
    (one disc or half-disc). Where two sheets were fused at a grid point, its faces fall into two
    or more separate fans. The count is found by connected components of the mesh's corners.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    f = _host_faces(faces)
    if not len(f):
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    nf = len(f)
    corner_vertex = f.reshape(-1)  # corner 3i + k is vertex f[i, k]
    # every edge (u, w) of face i, with the corners of u and w in face i
    rows = []
    for k0, k1 in ((0, 1), (1, 2), (2, 0)):
        u, w = f[:, k0], f[:, k1]
        swap = u > w
        lo, hi = np.where(swap, w, u), np.where(swap, u, w)
        c_lo = 3 * np.arange(nf) + np.where(swap, k1, k0)
        c_hi = 3 * np.arange(nf) + np.where(swap, k0, k1)
        rows.append(np.stack([lo, hi, c_lo, c_hi], 1))
    r = np.concatenate(rows)
    r = r[np.lexsort((r[:, 1], r[:, 0]))]
    same = (r[1:, 0] == r[:-1, 0]) & (r[1:, 1] == r[:-1, 1])
    # link consecutive faces around each edge: their corners at both ends of the edge
    a = np.concatenate([r[:-1][same, 2], r[:-1][same, 3]])
    b = np.concatenate([r[1:][same, 2], r[1:][same, 3]])
    n = 3 * nf
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    pairs = np.unique(np.stack([corner_vertex, label], 1), axis=0)
    verts, fans = np.unique(pairs[:, 0], return_counts=True)
    bad = fans > 1
    return verts[bad], fans[bad]
