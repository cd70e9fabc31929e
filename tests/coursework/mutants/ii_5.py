"""Deliberately wrong solutions for the graded exercises of II.5; each must fail its tests cell."""

MUTANTS = {
    # The cycle by seven's pattern extended by one register, but the last shear feeds back from b instead of
    # from a: d ^= b. The loop is still made of xors and still periodic, but its GF(2) matrix has no primitive
    # characteristic polynomial: from (1, 2, 4, 8) it returns after 7 steps, not 15.
    "ii-5-fifteen-solution": '''
def my_cycle15(a, b, c, d, n):
    """States (n, 4) of a four-register xor loop of period 15, the initial state first."""
    ### BEGIN SOLUTION
    def step(s, _):
        a, b, c, d = s
        a = a ^ b
        b = b ^ c
        c = c ^ d
        d = d ^ b
        return (a, b, c, d), jnp.stack(s, axis=-1)

    init = tuple(jnp.asarray(v, jnp.int32) for v in (a, b, c, d))
    _, states = jax.lax.scan(step, init, None, length=n)
    return states
    ### END SOLUTION
''',
}
