"""Deliberately wrong solutions for the graded exercises of I.3; each must fail its tests cell."""

MUTANTS = {
    # The tent centred at j n / k instead of (j + 1/2) n / k - 1/2: the textbook slip of forgetting that pixel
    # centres sit at half-integers. Every entry is still a monotone k-bit number with white -> white and
    # black -> black, but the filter leans to the left, so the mirror-symmetry test fails.
    "i-3-triangle-solution": '''
def triangle_lut(k, n=8):
    """The 2**n-entry reduction table of k output pixels per n input pixels under a tent filter (weighted majority)."""
    j, p = np.arange(k)[:, None], np.arange(n)[None, :]
    weights = np.maximum(0, 2 * n - np.abs(2 * k * p - 2 * n * j))
    return bs.make_lut(weights, 0.5)
''',
}
