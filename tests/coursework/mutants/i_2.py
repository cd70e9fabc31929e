"""Deliberately wrong solutions for the graded exercises of I.2; each must fail its tests cell."""

MUTANTS = {
    # The classic slip in Poisson summation for a stretched kernel: g(x) = s f(s x) has transform f^(nu / s),
    # not f^(nu s). The series then samples the filter's spectrum inside its main lobe, so the predicted ripple
    # is huge and does not vanish at s = 1/2; the mean (the area) is still right, so only a real check catches it.
    "i-2-poisson-solution": '''
def dc_gain_series(fhat, s, c, terms=200):
    """Sum_j s f(s (c - j)) by Poisson summation: fhat(0) + 2 sum_k fhat(k / s) cos(2 pi k c), k = 1..terms."""
    ### BEGIN SOLUTION
    k = np.arange(1, terms + 1)
    c = np.asarray(c, float)
    return fhat(0.0) + 2 * np.sum(fhat(k * s)[:, None] * np.cos(2 * np.pi * np.outer(k, c.ravel())), axis=0).reshape(c.shape)
    ### END SOLUTION
''',
}
