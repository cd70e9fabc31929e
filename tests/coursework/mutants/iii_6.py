"""Deliberately wrong solutions for the graded exercises of III.6; each must fail its tests cell."""

MUTANTS = {
    # The subgroup algorithm with the square roots forgotten (r1 = 1 - X0, r2 = X0), normalised so
    # that the quaternions are still unit: E[q q^T] = I/4 holds exactly (Bingham's test is blind to
    # it), but the rotation angles are far from (theta - sin theta)/pi.
    "iii-6-sampler-solution": '''
def my_uniform_quaternions(key, n):
    """n uniform unit quaternions (w, x, y, z), shape (n, 4), from the jax.random key `key`."""
    ### BEGIN SOLUTION
    x0, x1, x2 = jax.random.uniform(key, (3, n))
    r1, r2 = 1.0 - x0, x0
    t1, t2 = 2 * jnp.pi * x1, 2 * jnp.pi * x2
    q = jnp.stack([jnp.cos(t2) * r2, jnp.sin(t1) * r1, jnp.cos(t1) * r1, jnp.sin(t2) * r2], axis=1)
    return q / jnp.linalg.norm(q, axis=1, keepdims=True)
    ### END SOLUTION
''',
}
