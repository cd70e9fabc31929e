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
    # Forgets the parallel-axis theorem: returns the tensor about the origin (diagonal) as if it were the tensor
    # about the centre of mass. Right for b = 0 and for the mass and the centre of mass; the products of inertia
    # M c_j c_k (hidden test) and the Monte Carlo check of the second moments catch it.
    "iii-8-density-solution": '''
def varying_density_body(a, e, n, rho0, b):
    """Mass, centre of mass (3,) and inertia tensor about it (3, 3) for the density rho0 (1 + b . x)."""
    ### BEGIN SOLUTION
    a, b = jnp.asarray(a), jnp.asarray(b)
    V = sq.ellipsoid_volume(a, e, n)
    i = sq.ellipsoid_second_moments(a, e, n)
    M = rho0 * V
    c = b * i / V
    I_origin = rho0 * jnp.diag(jnp.sum(i) - i)
    return M, c, I_origin
    ### END SOLUTION
''',
}
