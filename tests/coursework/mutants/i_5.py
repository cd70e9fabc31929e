"""Deliberately wrong solutions for the graded exercises of I.5; each must fail its tests cell."""

MUTANTS = {
    # Clusters by grid point only: every satellite of a grid point is merged, whichever sheet it lies on. That
    # is plain Compact Cubes again; it still halves the triangle count and is right on a single sheet, but the two
    # balls stay glued at the grid point between them (Euler characteristic 3, a non-manifold vertex).
    "i-5-unfuse-solution": '''
def compact_unfused(verts, faces, grid_shape):
    """Compact Cubes with one vertex per satellite cluster: (new_verts (n, 3), new_faces (m, 3))."""
    verts, faces = np.asarray(verts, np.float64), np.asarray(faces)
    label = np.unique(np.asarray(cc.satellites(verts, grid_shape)), return_inverse=True)[1].reshape(-1)
    k = label.max() + 1
    size = np.bincount(label, minlength=k)
    centre = np.stack([np.bincount(label, verts[:, i], minlength=k) for i in range(3)], 1) / size[:, None]
    lf = label[faces]
    lf = lf[(lf[:, 0] != lf[:, 1]) & (lf[:, 1] != lf[:, 2]) & (lf[:, 0] != lf[:, 2])]
    used, inverse = np.unique(lf, return_inverse=True)
    return centre[used], inverse.reshape(-1, 3)
''',
}
