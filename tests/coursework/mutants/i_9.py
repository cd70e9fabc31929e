"""Deliberately wrong solutions for the graded exercises of I.9; each must fail its tests cell."""

MUTANTS = {
    # Eight neighbours, but the frame padded with *filled* pixels (the book's "open" border) instead of
    # background: pixels on the frame's edge whose in-frame neighbours are all filled are wrongly eroded.
    # Right on every frame whose filled pixels stay away from the edge; the 3 x 3 frames catch it at once.
    "i-9-eight-solution": '''
def my_erode8_boundary(mask):
    "Filled pixels of mask (H, W) with a background pixel among their 8 neighbours; outside the frame is background."
    m = jnp.asarray(mask, bool)
    h, w = m.shape
    p = jnp.pad(m, 1, constant_values=True)
    inner = m
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            inner = inner & p[dy : dy + h, dx : dx + w]
    return m & ~inner
''',
}
