"""Deliberately wrong solutions for the graded exercises of I.6; each must fail its tests cell."""

MUTANTS = {
    # Pick's theorem with the chain's Euclidean length in place of its number of vertices: n/2 becomes
    # (axis steps + sqrt(2) diagonal steps)/2, rounded. Right on chains of axis steps only (a line, a
    # rectangle), wrong as soon as the chain has diagonals: the gem's Fig. 2a already fails.
    "i-6-pixels-solution": '''
def my_region_pixels(codes, n):
    "Pixels of the region enclosed by an outer Freeman chain (holes filled): codes[:n] are directions 0..7."
    c = np.asarray(codes)[: int(n)]
    steps = fr.DIRS[c].astype(np.int64)
    p = np.cumsum(steps, axis=0) - steps
    area = abs(int(np.sum(p[:, 0] * steps[:, 1] - p[:, 1] * steps[:, 0]))) / 2
    length = np.sum(c % 2 == 0) + np.sqrt(2) * np.sum(c % 2 == 1)
    return int(round(area + length / 2 + 1))
''',
}
