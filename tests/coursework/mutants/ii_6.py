"""Deliberately wrong solutions for the graded exercises of II.6; each must fail its tests cell."""

MUTANTS = {
    # The green field's top bit miscounted: bit 5 (the lowest green bit) instead of bit 10. Still an involution
    # and an xor with one constant, red and blue move by half their range, but green moves by a single level.
    "ii-6-rgb565-solution": '''
def flip565(p):
    """Reverse RGB565 pixels (uint16, any shape) by toggling the top bit of each channel."""
    ### BEGIN SOLUTION
    p = jnp.asarray(p)
    return jnp.bitwise_xor(p, jnp.asarray((1 << 15) | (1 << 5) | (1 << 4), p.dtype))
    ### END SOLUTION
''',
}
