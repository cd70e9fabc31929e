"""Deliberately wrong solutions for the graded exercises of III.1 (quaternion interpolation with extra spins).

Each is a plausible mistake, and each must make its own exercise's tests cell fail.
"""

MUTANTS = {
    # Reads k off the angular *speed* alone: right for k >= 0, where |φ| = θ + kπ, but for k < 0 the
    # speed is |k|π - θ and the sign (the sense of rotation about the spin axis) is lost.
    "iii-1-spins-solution": '''
def infer_spins(A, B, omega):
    """Number k of extra spins of the spin-slerp from A to B (quaternions (4,)) whose world-frame
    angular velocity (3,) is omega (radians per unit of t, a few per cent of noise). Returns an int."""
    ### BEGIN SOLUTION
    A, B, omega = (np.asarray(x, dtype=float) for x in (A, B, omega))
    A, B = A / np.linalg.norm(A), B / np.linalg.norm(B)
    theta = np.arccos(abs(A @ B))
    speed = 0.5 * np.linalg.norm(omega)  # |φ|
    return int(np.round((speed - theta) / np.pi))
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
