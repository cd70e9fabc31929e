"""Deliberately wrong solutions for the graded exercises of II.2; each must fail its tests cell."""

MUTANTS = {
    # The gem's own exact-fit defect, moved to the traversal stack: a push is refused when it would fill the
    # stack's last entry (``top < stack_size - 1`` instead of ``top < stack_size``). Trees that need the whole
    # stack are flagged as overflowing; the visible test with a stack exactly as deep as the walk catches it.
    "ii-2-traversal-solution": '''
def my_preorder(left, right, stack_size):
    """Preorder of a binary tree (left, right: int32 (N,), -1 = none; root 0) with a stack of stack_size entries.
    Returns (order (N,) int32 padded with -1, count int32, overflow bool)."""
    left, right = jnp.asarray(left, jnp.int32), jnp.asarray(right, jnp.int32)
    n = left.shape[0]
    state = (jnp.zeros(stack_size, jnp.int32), jnp.int32(1), jnp.full(n, -1, jnp.int32), jnp.int32(0), jnp.bool_(False))

    def cond(s):
        return (s[1] > 0) & ~s[4]

    def body(s):
        stack, top, order, count, overflow = s
        top = top - 1
        node = stack[top]
        order, count = order.at[count].set(node), count + 1
        for child in (right[node], left[node]):
            want = (child >= 0) & ~overflow
            fits = top < stack_size - 1
            stack = stack.at[jnp.where(want & fits, top, stack_size)].set(child, mode="drop")
            top = jnp.where(want & fits, top + 1, top)
            overflow = overflow | (want & ~fits)
        return stack, top, order, count, overflow

    _, _, order, count, overflow = lax.while_loop(cond, body, state)
    return order, count, overflow
''',
}
