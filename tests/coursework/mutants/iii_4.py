"""Deliberately wrong solutions for the graded exercises of III.4; each must fail its tests cell."""

MUTANTS = {
    # The square root on x3 forgotten and "repaired" to keep v a unit vector: v = (cos(phi) x3,
    # sin(phi) x3, sqrt(1 - x3^2)). M is still a rotation and x = (1/2, x2, 0) still gives the
    # identity, but the pole's height is 1 - 2 x3^2 (not uniform) and the volume factor varies.
    "iii-4-arvo-solution": '''
def my_arvo_matrix(x):
    """Arvo's rotation M = -H R for cube points x of shape (n, 3); returns (n, 3, 3)."""
    ### BEGIN SOLUTION
    x = jnp.asarray(x)
    t, phi, z = 2 * jnp.pi * x[:, 0], 2 * jnp.pi * x[:, 1], x[:, 2]
    c, s, zero, one = jnp.cos(t), jnp.sin(t), jnp.zeros_like(t), jnp.ones_like(t)
    R = jnp.stack([jnp.stack([c, s, zero], -1), jnp.stack([-s, c, zero], -1), jnp.stack([zero, zero, one], -1)], -2)
    v = jnp.stack([jnp.cos(phi) * z, jnp.sin(phi) * z, jnp.sqrt(1 - z * z)], -1)
    H = jnp.eye(3) - 2 * v[:, :, None] * v[:, None, :]
    return -H @ R
    ### END SOLUTION
''',
}
