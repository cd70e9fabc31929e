"""Deliberately wrong solutions for the graded exercises of III.2 (keyed by the solution cell's grade id)."""

MUTANTS = {
    # The column-vector habit carried into the row convention: solves L^t Omega^t = N^t instead of L Omega^t = N^t.
    "iii-2-split-solution": '''
def goldman_split_rowvec(M_row):
    """(A_row, Ms_row) with M_row = A_row @ Ms_row: affine [[L, 0], [T, 1]] then pure projective [[I, Omega^t], [0, d*]]."""
    M_row = np.asarray(M_row, dtype=float)
    L, N, T, d = M_row[:3, :3], M_row[:3, 3], M_row[3, :3], M_row[3, 3]
    omega = np.linalg.solve(L.T, N)
    A_row = np.eye(4)
    A_row[:3, :3], A_row[3, :3] = L, T
    Ms_row = np.eye(4)
    Ms_row[:3, 3], Ms_row[3, 3] = omega, d - T @ omega
    return A_row, Ms_row
''',
    # The outer product the wrong way round: (plane . light) I - plane light^T.
    "iii-2-shadow-solution": '''
def shadow_matrix(light, plane):
    """Column-vector 4x4 perspective projection from the homogeneous light onto the plane (a, b, c, delta)."""
    light = np.asarray(light, dtype=float)
    plane = np.asarray(plane, dtype=float)
    return (plane @ light) * np.eye(4) - np.outer(plane, light)
''',
}
