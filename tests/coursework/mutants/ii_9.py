"""Deliberately wrong solutions for the graded exercises of II.9; each must fail its tests cell."""

MUTANTS = {
    # The classic slip of a voxel traversal: t_max initialised to t_delta, as if the segment started on a voxel
    # face instead of inside its voxel. The path still runs from the right voxel to the right voxel by unit steps,
    # with the right number of steps, so the visible tests pass; the order of the steps is wrong for most real
    # start points, which the hidden exact comparison (and the voxels-meet-the-segment test) catch.
    "ii-9-voxel-walk-solution": '''
def voxel_walk(a, b):
    """Voxels (m + 1, n) of the segment a-b (real end points), in the order the segment enters them."""
    ### BEGIN SOLUTION
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    cell, end = np.round(a).astype(int), np.round(b).astype(int)
    d = b - a
    step = np.sign(end - cell).astype(int)
    moving = step != 0
    t_delta = np.full(len(a), np.inf)
    t_delta[moving] = 1.0 / np.abs(d[moving])
    t_max = t_delta.copy()
    out = [cell.copy()]
    for _ in range(int(np.abs(end - cell).sum())):
        i = int(np.argmin(np.where(cell != end, t_max, np.inf)))
        cell[i] += step[i]
        t_max[i] += t_delta[i]
        out.append(cell.copy())
    return np.array(out)
    ### END SOLUTION
''',
}
