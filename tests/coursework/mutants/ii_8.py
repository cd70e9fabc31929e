"""Deliberately wrong solutions for the graded exercises of II.8; each must fail its tests cell."""

MUTANTS = {
    # Always completes the frame with the same helper axis e_0. For random u, v the result is right (orthonormal,
    # orthogonal, positively oriented), so the visible tests pass; but when e_0 lies in the plane of u and v,
    # cross(u, v, e_0) = 0 and the normalisation gives NaN: the hidden structured pairs (e_0, e_1) catch it.
    "ii-8-normal-plane-solution": '''
def normal_plane(u, v):
    """Rows n1, n2 (shape (2, 4)): orthonormal, orthogonal to u and v, with det[u, v, n1, n2] > 0."""
    ### BEGIN SOLUTION
    u, v = jnp.asarray(u, jnp.float32), jnp.asarray(v, jnp.float32)
    n1 = wedge.cross_nd(jnp.stack([u, v, jnp.eye(4)[0]]))
    n1 = n1 / jnp.linalg.norm(n1)
    n2 = wedge.cross_nd(jnp.stack([u, v, n1]))
    return jnp.stack([n1, n2 / jnp.linalg.norm(n2)])
    ### END SOLUTION
''',
}
