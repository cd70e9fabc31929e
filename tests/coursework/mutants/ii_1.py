"""Deliberately wrong solutions for the graded exercises of II.1; each must fail its tests cell."""

MUTANTS = {
    # The root of the bucket's arithmetic midpoint, sqrt((L + U) / 2), instead of the minimax constant (the
    # harmonic mean of sqrt(L) and sqrt(U)). It looks centred and errs both ways, but the two ends do not
    # balance: the worst error exceeds the bucket's optimum by a second-order amount (about 2**-2n), far more
    # than the 2**-24 rounding allowance for the table sizes tested (the visible test fails at n = 1 already).
    "ii-1-minimax-solution": '''
def my_minimax_table(table_bits):
    """float32 table of 2**table_bits entries (uint32 fractions, 23 bits) holding the minimax constant of each bucket."""
    ### BEGIN SOLUTION
    half = 2 ** (table_bits - 1)
    j = np.arange(2 * half)
    scale = 1.0 + (j >= half)
    lower = scale * (1 + (j % half) / half)
    upper = lower + scale / half
    c = np.sqrt((lower + upper) / 2)
    return np.round((c - 1) * 2**23).astype(np.uint32)
    ### END SOLUTION
''',
}
