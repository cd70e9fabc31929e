"""Pool ("bump") allocation, after Steve Hill's simple fast memory allocator (GG III, II.2, pp. 49-50).

Two halves, one policy:

* **A plain-Python model of the gem's pools.** :class:`Bump` is one block: a capacity and a high-water
  mark ``top``; an allocation rounds ``top`` up to the alignment and bumps it. :class:`BlockPool` is the
  gem's pool: a list of blocks used one after the other, reset in O(1) (the blocks are kept and reused)
  or freed as a whole. The model fixes the defects of the book's C code (see *Notes*).
* **The JAX counterpart.** JAX arrays are immutable and XLA owns memory, so a program that must produce a
  variable amount of data under ``jit`` preallocates: an :class:`Arena` is a fixed-capacity buffer with a
  bump index, a pytree that can be carried through ``lax.scan`` / ``lax.while_loop``. :func:`alloc`,
  :func:`push`, :func:`reset`, :func:`mark` and :func:`release` are pure functions returning a new arena.

Failures that depend on the arena's *state* (a request that does not fit, a release to a mark above the
top) are never exceptions and never silent: the request is refused, nothing changes, and a sticky bit is
set in ``status`` (:data:`OVERFLOW`, :data:`INVALID`), eagerly and under ``jit`` alike. Arguments that are
wrong in themselves (a negative size, a capacity or alignment below 1, rows of the wrong shape) raise
``ValueError`` when they are concrete; traced, they set :data:`INVALID` and change nothing.

Notes
-----
Defects of the book's C code (``alloc.c``) that this module does not repeat, each with a test in
``tests/numerical/test_arena.py``:

1. ``AllocFreePool`` frees a block header and then reads its ``next`` field (a use after free).
   :meth:`BlockPool.free_all` frees every block once and reads nothing afterwards.
2. A request larger than a block is not checked: it runs off the end of its block.
   :meth:`BlockPool.alloc` raises ``ValueError``.
3. The fit test ``free >= end`` rejects an allocation that would exactly fill a block. Here a request fits
   when ``start + n <= capacity``.
4. Sizes are rounded to 4 bytes, too little for ``double`` and SIMD data. :class:`BlockPool` aligns to 16
   bytes by default, and every call can ask for a larger power of two.
5. The current pool is one global variable. Here a pool is an object; pools never interfere.

References
----------
S. Hill, "A simple fast memory allocator", in D. Kirk (ed.), *Graphics Gems III*, pp. 49-50, 1992.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import is_concrete

__all__ = [
    "OVERFLOW",
    "INVALID",
    "round_up",
    "Bump",
    "Allocation",
    "BlockPool",
    "Arena",
    "create",
    "alloc",
    "push",
    "reset",
    "mark",
    "release",
    "live_mask",
]

OVERFLOW = 1  #: status bit: a request did not fit and was refused
INVALID = 2  #: status bit: a traced argument was invalid, or a release went above the top; nothing changed


_I32_MAX = int(np.iinfo(np.int32).max)


def round_up(x, align):
    """The smallest multiple of ``align`` that is ``>= x`` (Python integers; ``align >= 1``, any value, not only powers of two).

    Exact for Python integers. (The JAX :func:`alloc` does not use it: in int32, ``x + align - 1`` can wrap.)
    """
    if isinstance(align, (int, np.integer)) and align < 1:
        raise ValueError(f"align must be >= 1, got {align}")
    return (x + align - 1) // align * align


def _check_count(n, name="n"):
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {n!r}")
    if n < 0:
        raise ValueError(f"{name} must be >= 0, got {n}")


def _check_align(align):
    if isinstance(align, (bool, np.bool_)) or not isinstance(align, (int, np.integer)) or align < 1:
        raise ValueError(f"align must be an integer >= 1, got {align!r}")


# ------------------------------------------------------------------------------------------------
# the plain-Python model


class Bump:
    """One block of ``capacity`` units with a high-water mark: the bump allocator, in plain Python.

    It is the exact model of :class:`Arena` (same offsets, same status bits) and the block of
    :class:`BlockPool`.

    Parameters
    ----------
    capacity : int
        Size of the block (bytes for :class:`BlockPool`, rows for an :class:`Arena`), ``>= 1``.

    Attributes
    ----------
    top : int
        The first unused unit; allocations live in ``[0, top)``.
    status : int
        Sticky bits :data:`OVERFLOW` and :data:`INVALID`.
    """

    def __init__(self, capacity: int):
        _check_count(capacity, "capacity")
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.top = 0
        self.status = 0

    def fits(self, n: int, align: int = 1) -> bool:
        """Whether ``alloc(n, align)`` would succeed (an exact fill does)."""
        return round_up(self.top, align) + n <= self.capacity

    def alloc(self, n: int, align: int = 1) -> int | None:
        """Reserve ``n`` units at a multiple of ``align``; the offset, or ``None`` (and :data:`OVERFLOW`) if it does not fit."""
        _check_count(n)
        _check_align(align)
        if not self.fits(n, align):
            self.status |= OVERFLOW
            return None
        start = round_up(self.top, align)
        self.top = start + n
        return start

    def reset(self) -> None:
        """Forget every allocation in O(1) (the status bits stay)."""
        self.top = 0

    def mark(self) -> int:
        """The current top, to :meth:`release` to later."""
        return self.top

    def release(self, m: int) -> None:
        """Forget the allocations made since ``mark() == m``; a mark above the top sets :data:`INVALID` and does nothing.

        Marks are plain integers, used in LIFO order: a stale mark (from before a reset or a release below it)
        is detected when it lies above the top, not when it lies below (:class:`BlockPool` detects both).
        """
        _check_count(m, "m")
        if m > self.top:
            self.status |= INVALID
            return
        self.top = m


@dataclasses.dataclass(frozen=True)
class Allocation:
    """A handle to ``size`` bytes at ``offset`` in block number ``block`` of a :class:`BlockPool`."""

    id: int
    block: int
    offset: int
    size: int


class BlockPool:
    """The gem's pool: blocks of ``block_size`` bytes, allocated from one after the other, reset or freed at once.

    The allocation policy of GG III, II.2 (p. 49): bump the current block; when a request does not fit,
    move to the next block, reusing one that a :meth:`reset` left behind, else getting a new one from
    ``malloc``. Unlike the book's C code, a request that exactly fills a block fits, a request larger
    than a block is an error, the alignment is 16 bytes by default, freeing reads nothing it has freed,
    and each pool is its own object.

    Parameters
    ----------
    block_size : int
        Bytes per block (the C code uses 100 KiB), a multiple of ``align``.
    align : int
        Default alignment of every allocation, in bytes (16 suits ``double`` and SIMD data).
    max_blocks : int or None
        Refuse (status :data:`OVERFLOW`, result ``None``) rather than take more blocks than this.
    malloc, free : callables, optional
        Where blocks come from and go to: ``malloc(nbytes) -> block storage`` and ``free(storage)``.
        The default gives each block a ``bytearray``.

    Notes
    -----
    Handles are checked: :meth:`view` refuses an allocation that a :meth:`reset`, :meth:`release` or
    :meth:`free_all` has reclaimed (in C such a pointer silently aliases newer data).
    """

    def __init__(self, block_size: int = 100 * 1024, align: int = 16, max_blocks: int | None = None, malloc=None, free=None):
        _check_align(align)
        _check_count(block_size, "block_size")
        if block_size < align or block_size % align:
            raise ValueError(f"block_size must be a positive multiple of align={align}, got {block_size}")
        if max_blocks is not None:
            _check_count(max_blocks, "max_blocks")
            if max_blocks < 1:
                raise ValueError(f"max_blocks must be >= 1 or None, got {max_blocks}")
        self.block_size, self.align, self.max_blocks = int(block_size), int(align), max_blocks
        self._malloc = malloc if malloc is not None else bytearray
        self._free = free if free is not None else (lambda storage: None)
        self.blocks: list[Bump] = []  # the pool's blocks, in order
        self.storage: list = []  # what malloc returned for each block
        self.current = 0  # index of the block allocations come from
        self.status = 0
        self._ids = itertools.count()
        self._live: list[int] = []  # ids of the live allocations, oldest first (they die in LIFO order)
        self._live_set: set[int] = set()

    # -- allocation
    def alloc(self, n: int, align: int | None = None) -> Allocation | None:
        """Reserve ``n`` bytes (aligned to ``align``, default the pool's); the handle, or ``None`` past ``max_blocks``."""
        _check_count(n)
        align = self.align if align is None else align
        _check_align(align)
        if n > self.block_size:
            raise ValueError(f"a request of {n} bytes cannot fit in a block of {self.block_size} bytes")
        if self.block_size % align:
            raise ValueError(f"align={align} must divide block_size={self.block_size}")
        if not self.blocks:
            self._new_block()
        b = self.blocks[self.current]
        if not b.fits(n, align):
            if self.current + 1 < len(self.blocks):  # reuse a block a reset left behind
                self.current += 1
                self.blocks[self.current].reset()
            elif self.max_blocks is not None and len(self.blocks) >= self.max_blocks:
                self.status |= OVERFLOW
                return None
            else:
                self._new_block()
                self.current = len(self.blocks) - 1
            b = self.blocks[self.current]
        offset = b.alloc(n, align)
        a = Allocation(next(self._ids), self.current, offset, n)
        self._live.append(a.id)
        self._live_set.add(a.id)
        return a

    def _new_block(self):
        self.storage.append(self._malloc(self.block_size))
        self.blocks.append(Bump(self.block_size))

    # -- reclaiming
    def reset(self) -> None:
        """Discard every allocation in O(1) (amortised): keep the blocks, rewind to the first one."""
        self.current = 0
        if self.blocks:
            self.blocks[0].reset()  # later blocks are rewound when they are reached again
        self._live.clear()
        self._live_set.clear()

    def mark(self) -> tuple:
        """A position to :meth:`release` to: (block, top, number of live allocations, id of the last one)."""
        top = self.blocks[self.current].top if self.blocks else 0
        return (self.current, top, len(self._live), self._live[-1] if self._live else None)

    def release(self, m: tuple) -> None:
        """Discard the allocations made since ``mark()`` returned ``m``.

        A mark is valid while the allocations that were live when it was taken still are; a stale one (taken
        before a reset, a free_all or a release below it) sets :data:`INVALID` and changes nothing.
        """
        block, top, count, last = m
        if count > len(self._live) or (count > 0 and self._live[count - 1] != last):
            self.status |= INVALID
            return
        if self.blocks:
            self.current = block
            self.blocks[block].top = top
        while len(self._live) > count:
            self._live_set.discard(self._live.pop())

    def free_all(self) -> None:
        """Return every block to ``free`` once (no block is touched after it is freed); the pool stays usable."""
        storage, self.storage, self.blocks = self.storage, [], []
        for s in storage:
            self._free(s)
        self.current = 0
        self._live.clear()
        self._live_set.clear()

    # -- inspection
    def is_live(self, a: Allocation) -> bool:
        """Whether ``a`` has not been reclaimed by a reset, release or free_all."""
        return a.id in self._live_set

    def view(self, a: Allocation) -> memoryview:
        """The bytes of a live allocation (``ValueError`` for a reclaimed one)."""
        if not self.is_live(a):
            raise ValueError(f"allocation {a.id} was reclaimed by reset, release or free_all")
        return memoryview(self.storage[a.block])[a.offset : a.offset + a.size]

    @property
    def reserved(self) -> int:
        """Bytes held from ``malloc`` (the pool's residency)."""
        return len(self.blocks) * self.block_size

    @property
    def in_use(self) -> int:
        """Bytes below the high-water marks: the ``top`` of every block up to the current one, summed (the unused tails of earlier blocks are not counted)."""
        if not self.blocks:
            return 0
        return sum(b.top for b in self.blocks[: self.current]) + self.blocks[self.current].top


# ------------------------------------------------------------------------------------------------
# the JAX arena


class Arena(NamedTuple):
    """A fixed-capacity buffer with a bump index: JAX's way to allocate under ``jit``.

    A ``NamedTuple``, hence a pytree: carry it through ``lax.scan``, ``lax.while_loop``, ``vmap``.

    Attributes
    ----------
    buf : Array, shape (capacity, *row_shape)
        The storage; rows ``[0, top)`` are in use.
    top : Array, int32, shape ()
        The first unused row.
    status : Array, int32, shape ()
        Sticky bits: :data:`OVERFLOW` (a request was refused for lack of room) and :data:`INVALID`.
    """

    buf: jax.Array
    top: jax.Array
    status: jax.Array

    @property
    def capacity(self) -> int:
        return self.buf.shape[0]


def create(capacity: int, row_shape=(), dtype=jnp.float32, fill=0) -> Arena:
    """An empty :class:`Arena` of ``capacity`` rows of shape ``row_shape``.

    Parameters
    ----------
    capacity : int
        Number of rows, ``1 <= capacity < 2**31 - 1`` (static; ``top`` is an int32).
    row_shape : tuple of int
        Shape of one row (``()`` for scalars, ``(3,)`` for points).
    dtype : dtype
        Element type of the buffer.
    fill : scalar
        Initial value of every row.

    Raises
    ------
    ValueError
        If ``capacity`` is not an integer in ``[1, 2**31 - 1)`` or ``row_shape`` has a negative entry.
    """
    _check_count(capacity, "capacity")
    if not 1 <= capacity < _I32_MAX:
        raise ValueError(f"capacity must be >= 1 and < 2**31 - 1 (an int32 top), got {capacity}")
    if isinstance(row_shape, (int, np.integer)):
        row_shape = (row_shape,)
    try:
        row_shape = tuple(row_shape)
    except TypeError:
        raise ValueError(f"row_shape must be a tuple of integers >= 0, got {row_shape!r}") from None
    if any((not isinstance(s, (int, np.integer))) or s < 0 for s in row_shape):
        raise ValueError(f"row_shape must be a tuple of integers >= 0, got {row_shape}")
    return Arena(jnp.full((capacity, *row_shape), fill, dtype), jnp.int32(0), jnp.int32(0))


def _concrete_check(n, name, lo=0):
    if is_concrete(n):
        arr = np.asarray(n)
        if arr.shape != () or not (np.issubdtype(arr.dtype, np.integer)):
            raise ValueError(f"{name} must be an integer scalar, got {n!r}")
        if int(arr) < lo:
            raise ValueError(f"{name} must be >= {lo}, got {int(arr)}")
        if int(arr) > _I32_MAX:
            raise ValueError(f"{name} must fit in int32 (at most {_I32_MAX}), got {int(arr)}")
    else:
        if jnp.shape(n) != () or not jnp.issubdtype(jnp.asarray(n).dtype, jnp.integer):
            raise ValueError(f"{name} must be an integer scalar under jit, got {jnp.asarray(n).dtype}{jnp.shape(n)}")


def _i32(x):
    """An integer scalar as int32, saturating at the ends of the int32 range instead of wrapping.

    Concrete values were range-checked already; this matters for traced int64 (x64) and unsigned values, where a
    plain ``astype`` would turn ``2**32 + 3`` into 3. Saturated values are refused by the callers' own tests
    (a size or count of ``2**31 - 1`` never fits, a mark of ``2**31 - 1`` lies above every top).
    """
    if not isinstance(x, jax.Array) and isinstance(x, (int, np.integer)):
        return jnp.int32(int(x))  # concrete and already checked to lie in the int32 range
    x = jnp.asarray(x)
    if x.dtype == jnp.int32:
        return x
    info = jnp.iinfo(x.dtype)
    if info.max > _I32_MAX:
        x = jnp.minimum(x, jnp.asarray(_I32_MAX, x.dtype))
    if info.min < -_I32_MAX - 1:
        x = jnp.maximum(x, jnp.asarray(-_I32_MAX - 1, x.dtype))
    return x.astype(jnp.int32)


def alloc(arena: Arena, n, align=1):
    """Reserve ``n`` rows of the arena, starting at a multiple of ``align``.

    Parameters
    ----------
    arena : Arena
    n : int or int32 Array, shape ()
        Number of rows (may be traced).
    align : int or int32 Array, shape ()
        Alignment of the first row, ``>= 1`` (any integer, may be traced).

    Returns
    -------
    arena : Arena
        With ``top = round_up(top, align) + n`` if that is ``<= capacity``; otherwise unchanged except for
        the :data:`OVERFLOW` bit.
    offset : int32 Array, shape ()
        The first reserved row, or ``-1`` when the request was refused.

    Notes
    -----
    Concrete ``n < 0``, ``align < 1`` or values beyond int32 raise ``ValueError``; traced, negative values
    set :data:`INVALID` and the request is refused (offset ``-1``), and wider integers (int64 under x64,
    unsigned) saturate rather than wrap, so a size beyond int32 is refused with :data:`OVERFLOW`. The fit
    test is written so that no intermediate can overflow int32, whatever ``align``. Runs in O(1): only
    ``top`` and ``status`` change, not ``buf``.
    """
    _concrete_check(n, "n", 0)
    _concrete_check(align, "align", 1)
    n, align = _i32(n), _i32(align)
    bad = (n < 0) | (align < 1)
    safe_align = jnp.maximum(align, 1)
    pad = (safe_align - arena.top % safe_align) % safe_align  # start = top + pad = round_up(top, align)
    free = arena.capacity - arena.top
    room = (pad <= free) & (n <= free - pad)  # never forms top + align - 1 or start + n: no int32 wrap
    start = arena.top + pad
    ok = room & ~bad
    status = arena.status | jnp.where(bad, INVALID, 0) | jnp.where(~bad & ~room, OVERFLOW, 0)
    top = jnp.where(ok, start + n, arena.top)
    return Arena(arena.buf, top.astype(jnp.int32), status.astype(jnp.int32)), jnp.where(ok, start, -1).astype(jnp.int32)


def push(arena: Arena, rows, count=None, align=1):
    """Allocate ``count`` rows and write the first ``count`` rows of ``rows`` there.

    Parameters
    ----------
    arena : Arena
    rows : Array, shape (k, *row_shape)
        Candidate rows (``k`` static); only the first ``count`` are stored.
    count : int or int32 Array, shape (), optional
        How many rows to keep, ``0 <= count <= k`` (default ``k``; may be traced).
    align : int or int32 Array
        Alignment of the first row.

    Returns
    -------
    arena : Arena
        The rows written at ``offset``; refused requests write nothing (see :func:`alloc`).
    offset : int32 Array, shape ()
        First row written, or ``-1``.

    Notes
    -----
    The write is a scatter with ``mode="drop"`` whose indices point past the buffer for the rows not kept,
    so a refused or partial push never overwrites live rows (``lax.dynamic_update_slice`` would clamp its
    start index and overwrite them). A traced ``count`` outside ``[0, k]`` sets :data:`INVALID` (a wider
    integer saturates first, it never wraps into range); a concrete one raises ``ValueError``.
    """
    rows = jnp.asarray(rows, arena.buf.dtype)
    if rows.ndim != arena.buf.ndim or rows.shape[1:] != arena.buf.shape[1:]:
        raise ValueError(f"rows must have shape (k, {', '.join(map(str, arena.buf.shape[1:]))}), got {rows.shape}")
    k = rows.shape[0]
    if count is None:
        count = k
    _concrete_check(count, "count", 0)
    if is_concrete(count) and int(count) > k:
        raise ValueError(f"count must be <= {k} (the number of rows given), got {int(count)}")
    count = _i32(count)
    too_many = count > k
    arena, offset = alloc(arena, jnp.where(too_many, -1, count), align)
    i = jnp.arange(k, dtype=jnp.int32)
    idx = jnp.where((offset >= 0) & (i < count), offset + i, arena.capacity)  # capacity = out of bounds: dropped
    return arena._replace(buf=arena.buf.at[idx].set(rows, mode="drop")), offset


def reset(arena: Arena) -> Arena:
    """Forget every allocation in O(1): ``top = 0``; the buffer and the status bits stay."""
    return arena._replace(top=jnp.zeros_like(arena.top))


def mark(arena: Arena) -> jax.Array:
    """The current top (int32), for :func:`release`."""
    return arena.top


def release(arena: Arena, m) -> Arena:
    """Forget the rows allocated since ``mark(arena) == m``: ``top = m``.

    A mark above the current top (a stale mark, from before a reset) or below 0 sets :data:`INVALID` and
    changes nothing; a concrete negative ``m`` or one beyond int32 raises ``ValueError`` (traced, a wider integer
    saturates and is refused as above the top). Marks are integers used in LIFO order: a stale mark that lies
    below the top cannot be told from a valid one (the same rule as :class:`Bump`; :class:`BlockPool` tells
    them apart). A generation counter would not cure it without also refusing valid nested marks; an exact
    test needs a stack of the marks.
    """
    _concrete_check(m, "m", 0)
    m = _i32(m)
    ok = (m >= 0) & (m <= arena.top)
    return arena._replace(top=jnp.where(ok, m, arena.top), status=arena.status | jnp.where(ok, 0, INVALID).astype(jnp.int32))


def live_mask(arena: Arena) -> jax.Array:
    """Boolean mask of shape ``(capacity,)``: which rows lie below ``top`` (use it to reduce over the live rows)."""
    return jnp.arange(arena.capacity) < arena.top
