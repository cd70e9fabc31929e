"""Deliberately wrong solutions for the graded exercises of III.6; each must fail its tests cell."""

MUTANTS = {
    # The hat-box trick applied to the wrong variable: the angle drawn as theta = arccos(1 - 2u), the
    # polar angle of a uniform point of the sphere (density sin(theta)/2), instead of inverting the
    # Haar CDF (theta - sin theta)/pi. The axis is right, the quaternions are unit and deterministic,
    # but the angle test rejects the angles: too many medium turns, too few near pi.
    "iii-6-axis-angle-solution": '''
def my_axis_angle(key, n):
    """n Haar rotations as (axis, angle): a uniform unit axis (n, 3) and an angle (n,) with CDF (t - sin t)/pi."""
    ### BEGIN SOLUTION
    u = jax.random.uniform(key, (n, 3))
    z, phi = 2.0 * u[:, 0] - 1.0, 2 * jnp.pi * u[:, 1]
    rho = jnp.sqrt(jnp.maximum(1.0 - z * z, 0.0))
    axis = jnp.stack([rho * jnp.cos(phi), rho * jnp.sin(phi), z], axis=1)
    return axis, jnp.arccos(1.0 - 2.0 * u[:, 2])
    ### END SOLUTION
''',
}
