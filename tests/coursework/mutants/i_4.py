"""Deliberately wrong solutions for the graded exercises of I.4; each must fail its tests cell."""

MUTANTS = {
    # The gem's own mistake carried over to the new palette: a random integer 0..step (step + 1 outcomes)
    # compared with "remainder <= q". The outputs are on the palette and deterministic, but the bump
    # probability falls as the remainder grows, so the mean over the table is not v (a sawtooth): the
    # exact-mean assertion fails at once.
    "i-4-palette-solution": '''
def my_dither(v, j, n, step):
    """Dither levels v (0..255) to multiples of step, bumping when j/n < (v mod step)/step; integer arrays."""
    v, j = jnp.asarray(v, jnp.int32), jnp.asarray(j, jnp.int32)
    a, r = v // step, v % step
    q = (j * (step + 1)) // n
    return jnp.minimum(step * (a + (r <= q)), 255 // step * step)
''',
}
