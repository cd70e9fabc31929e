"""Deliberately wrong solutions for the graded exercises of III.7; each must fail its tests cell."""

MUTANTS = {
    # The right half is returned in de Casteljau order (last points of the rounds, not reversed):
    # it starts at P[-1] instead of at B(s).
    "iii-7-subdivide-solution": '''
def subdivide(P, s):
    \'\'\'Split the Bézier curve with control points P ((k+1, d)) at s: returns (left, right), each (k+1, d).\'\'\'
    ### BEGIN SOLUTION
    P = jnp.asarray(P)
    left, right = [P[0]], [P[-1]]
    level = P
    for _ in range(P.shape[0] - 1):
        level = (1 - s) * level[:-1] + s * level[1:]
        left.append(level[0])
        right.append(level[-1])
    return jnp.stack(left), jnp.stack(right)
    ### END SOLUTION
''',
    # Ignores the middle row of an even degree: always blames the first flagged entry of the pair.
    "iii-7-typo-solution": '''
def locate_table_error(table):
    \'\'\'(row i, numerator index j) of the single wrong numerator table[i][1 + j] in a C-layout table of M^-1.\'\'\'
    ### BEGIN SOLUTION
    k = len(table) - 1
    nums = [list(row[1:]) for row in table]
    i = next(r for r, row in enumerate(table) if sum(row[1:]) != row[0])
    flagged = [j for j in range(k + 1) if nums[i][j] != nums[k - i][k - j]]
    if not flagged:
        return i, k - i
    return i, flagged[0]
    ### END SOLUTION
''',
}
