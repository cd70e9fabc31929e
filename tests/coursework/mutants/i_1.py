"""Deliberately wrong solutions for the graded exercises of I.1; each must fail its tests cell."""

MUTANTS = {
    # Forgets the 1/2 of round-half-up: counts the readers of floor(i dy / dx) (truncation, the first reader
    # of pixel j taken as ceil(j dx / dy)). The counts still add up to n_dst and have the right shape, but the
    # end pixels get the wrong shares (3 -> 9 gives 4, 4, 1 instead of 2, 4, 3): the histogram test catches it.
    "i-1-counts-solution": '''
def my_use_counts(n_dst, n_src):
    """Number of destination pixels reading each source pixel (n_src,), for the stepper of length n_dst."""
    ### BEGIN SOLUTION
    dx, dy = n_dst - 1, n_src - 1
    if dx == 0 or dy == 0:
        counts = np.zeros(n_src, dtype=np.int64)
        counts[0] = n_dst
        return counts
    dtype = np.int64 if 2 * n_src * n_dst < 2**63 else object
    j = np.arange(1, n_src).astype(dtype)
    first = np.concatenate([np.zeros(1, dtype), -((-j * dx) // dy), np.full(1, n_dst, dtype)])
    return np.diff(np.minimum(first, n_dst)).astype(np.int64)
    ### END SOLUTION
''',
}
