"""Deliberately wrong solutions for the graded exercises of III.5; each must fail its tests cell."""

MUTANTS = {
    # Blends the rotation matrices entrywise instead of by slerp: the end points and the determinant
    # survive, but two pure rotations no longer follow the slerp path (the blend shrinks as it turns).
    "iii-5-polar-solution": '''
def polar_interpolate(L0, L1, u):
    \'\'\'Polar-decomposition interpolation of 3x3 maps L0, L1 (det > 0) at parameters u, shape (n,) -> (n, 3, 3).\'\'\'
    ### BEGIN SOLUTION
    def polar(L):
        U, sigma, Vt = jnp.linalg.svd(jnp.asarray(L))
        return U @ Vt, Vt.T @ jnp.diag(sigma) @ Vt

    Q0, S0 = polar(L0)
    Q1, S1 = polar(L1)
    u = jnp.asarray(u)[:, None, None]
    return (Q0 + u * (Q1 - Q0)) @ (S0 + u * (S1 - S0))
    ### END SOLUTION
''',
    # Wraps every angle on its own instead of the steps: the zero mark comes back at ±180°.
    "iii-5-unwrap-solution": '''
def unwrap_keys(angles):
    \'\'\'Shift each key angle (radians, shape (K,)) by a multiple of 2 pi so that every step is the shortest turn.\'\'\'
    ### BEGIN SOLUTION
    angles = jnp.asarray(angles)
    wrapped = angles - 2 * jnp.pi * jnp.floor((angles + jnp.pi) / (2 * jnp.pi))
    return wrapped.at[0].set(angles[0])
    ### END SOLUTION
''',
}
