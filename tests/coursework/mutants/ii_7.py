"""Deliberately wrong solutions for the graded exercises of II.7; each must fail its tests cell."""

MUTANTS = {
    # The gem's printed two-dimensional rule (p. 82): y drawn from F(x, y)/F(x, 1) with F the double integral
    # over [0, x] x [0, y], i.e. (x y + y^2)/(x + 1) = v, instead of the conditional (2 x y + y^2)/(2 x + 1) = v.
    # The marginal of x is right (the visible KS test passes); the hidden Jacobian identity and the chi-square
    # test of the joint law reject it.
    "ii-7-ramp-solution": '''
def warp_x_plus_y(uv):
    """Map uniform points uv (n, 2) of the unit square to points (n, 2) with density x + y."""
    ### BEGIN SOLUTION
    u, v = uv[:, 0], uv[:, 1]
    x = (-1.0 + jnp.sqrt(1.0 + 8.0 * u)) / 2.0
    y = (-x + jnp.sqrt(x * x + 4.0 * v * (x + 1.0))) / 2.0
    return jnp.stack([x, y], axis=1)
    ### END SOLUTION
''',
}
