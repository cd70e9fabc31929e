"""Deliberately wrong solutions for the graded exercises of III.8; each must fail its tests cell."""

MUTANTS = {
    # Forgets that the powers are doubled when integrating r: r^(2(p+q+s)+2) is integrated as if it were
    # r^(p+q+s+2), giving 1/(p+q+s+3). Right for the volume, wrong for every higher moment.
    "iii-8-moments-solution": '''
def superellipsoid_moment(a, e, n, p, q, s):
    """Integral of x^(2p) y^(2q) z^(2s) over the superellipsoid with radii a (3,) and exponents e, n >= 0."""
    ### BEGIN SOLUTION
    from jax.scipy.special import gammaln

    def x_beta(x, u, w):  # x * B(u x, w x), smooth at x = 0
        return (u + w) / (u * w) * jnp.exp(gammaln(1 + u * x) + gammaln(1 + w * x) - gammaln(1 + (u + w) * x))

    a = jnp.asarray(a)
    scale = 2 * a[0] ** (2 * p + 1) * a[1] ** (2 * q + 1) * a[2] ** (2 * s + 1) / (p + q + s + 3)
    return scale * x_beta(e, (2 * p + 1) / 2, (2 * q + 1) / 2) * x_beta(n, p + q + 1, (2 * s + 1) / 2)
    ### END SOLUTION
''',
    # Integrates z over the shells with r^2 dr (the volume's radial factor 1/3) instead of r^3 dr (1/4):
    # the hemisphere's centroid comes out at a3/2 instead of 3 a3/8.
    "iii-8-centroid-solution": '''
def half_centroid_height(a, e, n):
    """Height of the centroid of the half z >= 0 of the superellipsoid with radii a (3,) and exponents e, n >= 0."""
    ### BEGIN SOLUTION
    from jax.scipy.special import gammaln

    def x_beta(x, u, w):  # x * B(u x, w x), smooth at x = 0
        return (u + w) / (u * w) * jnp.exp(gammaln(1 + u * x) + gammaln(1 + w * x) - gammaln(1 + (u + w) * x))

    return jnp.asarray(a)[2] * x_beta(n, 1.0, 1.0) / x_beta(n, 1.0, 0.5)  # e cancels
    ### END SOLUTION
''',
}
