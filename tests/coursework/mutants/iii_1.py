"""Deliberately wrong solutions for the graded exercises of III.1 (quaternion interpolation with extra spins).

Each is a plausible mistake, and each must make its own exercise's tests cell fail.
"""

MUTANTS = {
    # Counts the extra turns in space on the sphere S³: φ = θ + 2kπ forgets the double cover, so
    # the path makes 2k extra turns and, for odd k, ends on B instead of -B.
    "iii-1-weights-solution": '''
def spin_weights(theta, alpha, k):
    """Weights (w_A, w_B) of spin-slerp: Slerp(A, B, k; alpha) = w_A A + w_B B.

    theta: angle between A and B on S³ (0 < theta <= π/2, B on A's hemisphere); alpha: interpolation
    parameter; both array-like, broadcasting together; k: integer number of extra spins.
    Returns two jax arrays of the broadcast shape.
    """
    ### BEGIN SOLUTION
    theta, alpha = jnp.asarray(theta), jnp.asarray(alpha)
    phi = theta + 2 * k * jnp.pi
    s = jnp.sin(theta)
    return jnp.sin(theta - alpha * phi) / s, jnp.sin(alpha * phi) / s
    ### END SOLUTION
''',
    # Restarts every segment at its stored key: the right rotations, but the quaternion curve
    # jumps to its antipode at keys where the previous segment ended on -key.
    "iii-1-keyframes-solution": '''
def spin_keyframes(keys, spins, s):
    """Orientation (4,) at the scalar parameter s in [0, n-1] along spin-slerps through keys (n, 4),
    with spins[i] extra spins on segment i; the quaternion path is continuous at the keys."""
    ### BEGIN SOLUTION
    keys = jnp.asarray(keys)
    n = keys.shape[0]
    i = min(int(np.floor(s)), n - 2)
    return quat.slerp(keys[i], keys[i + 1], s - i, int(spins[i]))
    ### END SOLUTION
''',
}
