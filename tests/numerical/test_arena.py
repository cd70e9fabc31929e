"""Tests for gems.numerical.arena (GG III, II.2, Hill's simple fast memory allocator).

Three references: ``CModel`` below, a plain-Python model of what the book's C code does (written from the
notes' description, defects included, on a simulated heap that records reads of freed records); a small C
program of the same free loop compiled with AddressSanitizer; and :class:`arena.Bump`, the model the JAX
arena is compared with, operation by operation, on random operation sequences (hypothesis).
"""

from __future__ import annotations

import platform
import shutil
import subprocess

import hypothesis.strategies as hs
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from jax import lax
from jax.test_util import check_grads

from gems.numerical import arena as ar

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True)


# ---------------------------------------------------------------------------------------------
# a model of the book's C code, defects and all


class SimHeap:
    """A flat address space: ``malloc`` hands out records or byte ranges, and every access is checked."""

    def __init__(self):
        self.next_addr, self.records, self.live, self.freed = 16, {}, set(), set()
        self.use_after_free, self.double_free = [], []

    def malloc(self, size=None, **fields):
        addr = self.next_addr
        self.next_addr += max(size or 32, 1)
        self.records[addr] = dict(fields)
        self.live.add(addr)
        return addr

    def free(self, addr):
        if addr in self.freed:
            self.double_free.append(addr)
        self.live.discard(addr)
        self.freed.add(addr)

    def read(self, addr, field):
        if addr in self.freed:
            self.use_after_free.append((addr, field))
        return self.records[addr][field]

    def write(self, addr, field, value):
        if addr in self.freed:
            self.use_after_free.append((addr, field))
        self.records[addr][field] = value


class CModel:
    """What alloc.c does (notes, II.2): one global current pool of 100 KiB blocks, sizes rounded to 4 bytes."""

    def __init__(self, heap, block_size=100 * 1024, align=4, exact_fit_bug=True):
        self.heap, self.block_size, self.align, self.exact_fit_bug = heap, block_size, align, exact_fit_bug
        self.root = None  # the global variable holding the current pool

    def _block(self):
        start = self.heap.malloc(self.block_size)
        return self.heap.malloc(next=None, start=start, free=start, end=start + self.block_size)

    def init(self):  # AllocInit: a new pool becomes current, the previous one is returned
        first = self._block()
        old, self.root = self.root, self.heap.malloc(first=first, current=first)
        return old

    def set_pool(self, p):  # AllocSetPool
        old, self.root = self.root, p
        return old

    def alloc(self, n):  # Alloc: no size check; "free >= end" moves on even on an exact fit
        h, a = self.heap, self.align
        n = (n + a - 1) // a * a
        cur = h.read(self.root, "current")
        ptr = h.read(cur, "free")
        h.write(cur, "free", ptr + n)
        full = ptr + n >= h.read(cur, "end") if self.exact_fit_bug else ptr + n > h.read(cur, "end")
        if full:
            nxt = h.read(cur, "next")
            if nxt is not None:
                h.write(nxt, "free", h.read(nxt, "start"))
            else:
                nxt = self._block()
                h.write(cur, "next", nxt)
            h.write(self.root, "current", nxt)
            ptr = h.read(nxt, "free")
            h.write(nxt, "free", ptr + n)
        return ptr

    def reset(self):  # AllocReset: the first block becomes current; only its free pointer is rewound
        first = self.heap.read(self.root, "first")
        self.heap.write(self.root, "current", first)
        self.heap.write(first, "free", self.heap.read(first, "start"))

    def free_pool(self):  # AllocFreePool: free(hdr); hdr = hdr->next;
        h = self.heap
        hdr = h.read(self.root, "first")
        while hdr is not None:
            h.free(h.read(hdr, "start"))
            h.free(hdr)
            hdr = h.read(hdr, "next")  # reads the header it has just freed
        h.free(self.root)
        self.root = None

    def blocks(self):
        """(start, end) of every block of the current pool, in order."""
        out, hdr = [], self.heap.read(self.root, "first")
        while hdr is not None:
            out.append((self.heap.read(hdr, "start"), self.heap.read(hdr, "end")))
            hdr = self.heap.read(hdr, "next")
        return out

    def locate(self, ptr):
        """(block index, offset) of an address."""
        for i, (s, e) in enumerate(self.blocks()):
            if s <= ptr < e or ptr == s:
                return i, ptr - s
        raise AssertionError(f"address {ptr} is in no block")


# ---------------------------------------------------------------------------------------------
# the five defects of the C code, shown on the model and fixed in ours


def test_defect_1_free_pool_reads_freed_headers_and_ours_does_not():
    heap = SimHeap()
    c = CModel(heap)
    c.init()
    c.alloc(100)
    c.reset()
    c.alloc(100)
    c.free_pool()
    assert heap.use_after_free, "the C model's free loop reads hdr->next after free(hdr)"
    assert heap.use_after_free[0][1] == "next"

    heap = SimHeap()
    pool = ar.BlockPool(block_size=1024, malloc=lambda n: heap.malloc(n), free=heap.free)
    for _ in range(3):  # three blocks
        pool.alloc(1000)
    pool.reset()
    pool.alloc(10)
    pool.free_all()
    assert heap.use_after_free == [] and heap.double_free == []
    assert heap.live == set(), "every block is returned, once"
    a = pool.alloc(10)  # the pool stays usable (the C's root is NULL after AllocFreePool)
    assert pool.is_live(a) and len(pool.blocks) == 1


C_POOL = r"""
#include <stdlib.h>
#include <stdio.h>
/* a pool of blocks as the notes describe alloc.c; FIXED selects the corrected free loop */
typedef struct Block { struct Block *next; char *start, *free, *end; } Block;
static Block *new_block(size_t size) {
    Block *b = malloc(sizeof *b);
    b->start = b->free = malloc(size); b->end = b->start + size; b->next = NULL; return b;
}
int main(int argc, char **argv) {
    Block *first = new_block(1024), *cur = first;
    int requests = atoi(argv[1]);
    for (int i = 0; i < requests; i++) {    /* 600-byte requests: one block each */
        if (cur->free + 600 > cur->end) { cur->next = new_block(1024); cur = cur->next; }
        cur->free += 600;
    }
    Block *hdr = first;
    while (hdr) {
        free(hdr->start);
#ifdef FIXED
        Block *next = hdr->next; free(hdr); hdr = next;
#else
        free(hdr); hdr = hdr->next;
#endif
    }
    puts("freed");
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_defect_1_addresssanitizer_sees_the_use_after_free(tmp_path):
    src = tmp_path / "pool.c"
    src.write_text(C_POOL)
    results = {}
    for name, flags in [("book", []), ("fixed", ["-DFIXED"])]:
        exe = tmp_path / name
        build = subprocess.run(["cc", "-O0", "-g", "-fsanitize=address", *flags, str(src), "-o", str(exe)], capture_output=True, text=True)
        if build.returncode != 0:
            pytest.skip(f"AddressSanitizer unavailable: {build.stderr[:200]}")
        results[name] = subprocess.run([str(exe), "5"], capture_output=True, text=True, env={"ASAN_OPTIONS": "detect_leaks=1"})
    assert results["book"].returncode != 0 and "heap-use-after-free" in results["book"].stderr
    assert results["fixed"].returncode == 0 and "AddressSanitizer" not in results["fixed"].stderr
    assert results["fixed"].stdout.strip() == "freed"
    libc, version = platform.libc_ver()
    if libc == "glibc" and tuple(map(int, version.split(".")[:2])) >= (2, 32):
        # glibc keeps its free-list link in the first word of a freed chunk (where `next` lives), scrambled by
        # safe-linking since 2.32: without a sanitizer the book's loop follows that value and crashes, for a
        # pool of one block as for five
        native = tmp_path / "native"
        subprocess.run(["cc", "-O0", str(src), "-o", str(native)], check=True)
        for requests in ("1", "5"):
            run = subprocess.run([str(native), requests], capture_output=True, text=True)
            assert run.returncode != 0 and "freed" not in run.stdout, requests


def test_defect_2_a_request_larger_than_a_block():
    heap = SimHeap()
    c = CModel(heap)
    c.init()
    ptr = c.alloc(200 * 1024)
    (s0, e0), (s1, e1) = c.blocks()
    assert s1 <= ptr < e1 and ptr + 200 * 1024 > e1, "the C hands out memory that runs 100 KiB past its block"
    pool = ar.BlockPool()
    with pytest.raises(ValueError, match="cannot fit"):
        pool.alloc(200 * 1024)
    a = pool.alloc(100 * 1024)  # the largest request that fits
    assert (a.offset, a.size) == (0, 100 * 1024)


def test_defect_3_an_exact_fit_is_rejected_by_the_c_and_accepted_by_ours():
    c = CModel(SimHeap(), block_size=1024)
    c.init()
    where = [c.locate(c.alloc(256)) for _ in range(4)]
    assert where[:3] == [(0, 0), (0, 256), (0, 512)] and where[3] == (1, 0), "the fourth quarter goes to a new block"
    pool = ar.BlockPool(block_size=1024)
    where = [(a.block, a.offset) for a in (pool.alloc(256) for _ in range(4))]
    assert where == [(0, 0), (0, 256), (0, 512), (0, 768)] and len(pool.blocks) == 1
    assert pool.in_use == 1024


def test_defect_4_four_byte_alignment_misaligns_doubles():
    c = CModel(SimHeap())
    c.init()
    c.alloc(4)
    _, off = c.locate(c.alloc(8))
    assert off == 4 and off % 8 != 0, "a double at offset 4"
    pool = ar.BlockPool()
    pool.alloc(4)
    assert pool.alloc(8).offset == 16
    assert pool.alloc(1, align=64).offset == 64
    with pytest.raises(ValueError):
        ar.BlockPool(block_size=1000, align=16)  # blocks must hold whole aligned units


def test_defect_5_one_global_pool_lets_a_library_clobber_its_caller():
    heap = SimHeap()
    c = CModel(heap, block_size=1024)
    c.init()  # the application's pool
    mine = c.alloc(64)
    c.init()  # a library makes its own pool current and forgets to restore the old one
    c.reset()
    second = c.alloc(64)  # the application's next allocation lands in the library's pool...
    c.reset()  # ...which the library resets
    libs = c.alloc(64)
    assert second == libs, "two live objects share memory"
    assert mine != second
    app, lib = ar.BlockPool(block_size=1024), ar.BlockPool(block_size=1024)
    a1 = app.alloc(64)
    lib.alloc(100)
    lib.reset()
    a2 = app.alloc(64)
    lib.alloc(64)
    lib.reset()
    assert app.is_live(a1) and app.is_live(a2) and (a1.offset, a2.offset) == (0, 64)


# ---------------------------------------------------------------------------------------------
# the pool's policy: apart from the defects it is the C's, and its invariants hold


def _alloc_sizes():
    return hs.lists(hs.integers(0, 400), min_size=1, max_size=40)


@SETTINGS
@given(_alloc_sizes(), _alloc_sizes())
def test_pool_makes_the_c_choices_once_the_defects_are_fixed(first, second):
    c = CModel(SimHeap(), block_size=1024, align=16, exact_fit_bug=False)
    c.init()
    pool = ar.BlockPool(block_size=1024, align=16)
    for n in first:
        assert c.locate(c.alloc(n)) == (lambda a: (a.block, a.offset))(pool.alloc(n))
    c.reset()
    pool.reset()
    for n in second:
        assert c.locate(c.alloc(n)) == (lambda a: (a.block, a.offset))(pool.alloc(n))
    assert len(c.blocks()) == len(pool.blocks)


_pool_op = hs.one_of(
    hs.tuples(hs.just("alloc"), hs.integers(0, 300), hs.sampled_from([None, 1, 4, 8, 16, 64])),
    hs.tuples(hs.just("reset")),
    hs.tuples(hs.just("mark")),
    hs.tuples(hs.just("release"), hs.integers(0, 5)),
    hs.tuples(hs.just("free")),
)


@SETTINGS
@given(hs.lists(_pool_op, max_size=60))
def test_pool_invariants_on_random_operation_sequences(ops):
    pool = ar.BlockPool(block_size=1024, align=8)
    live, marks, nblocks = [], [], 0
    for step, op in enumerate(ops):
        if op[0] == "alloc":
            _, n, align = op
            before = (pool.current, pool.blocks[pool.current].top if pool.blocks else 0)
            a = pool.alloc(n, align)
            eff = pool.align if align is None else align
            assert a.offset % eff == 0 and a.offset + n <= 1024 and a.size == n
            if a.block != before[0] and pool.blocks and before[1] > 0:
                # moved on: the block left behind could not hold the request (tail < request + alignment - 1)
                assert 1024 - before[1] < n + eff - 1
            elif a.block == before[0] and pool.blocks:
                # locality: in the same block, the allocation starts at the first aligned byte after the last one
                assert a.offset == ar.round_up(before[1], eff)
            pool.view(a)[:] = bytes([step % 251 + 1]) * n
            live.append((a, step % 251 + 1))
        elif op[0] == "reset":
            pool.reset()
        elif op[0] == "mark":
            marks.append(pool.mark())
        elif op[0] == "release" and marks:
            pool.release(marks[-1 - op[1] % len(marks)])
        elif op[0] == "free":
            pool.free_all()
            nblocks = 0
        assert len(pool.blocks) >= nblocks, "blocks are kept until free_all"
        nblocks = len(pool.blocks)
        live = [(a, v) for a, v in live if pool.is_live(a)]
        spans = sorted((a.block, a.offset, a.offset + a.size) for a, _ in live if a.size)
        for (b0, _, e0), (b1, s1, _) in zip(spans, spans[1:]):
            assert b0 != b1 or e0 <= s1, "two live allocations overlap"
        for a, v in live:  # the bytes written into every live allocation are intact
            assert bytes(pool.view(a)) == bytes([v]) * a.size
        assert pool.in_use <= pool.reserved
    if pool.status & ar.INVALID:  # only a stale mark can set it
        assert any(o[0] == "release" for o in ops)


@SETTINGS
@given(_alloc_sizes(), hs.integers(1, 3))
def test_after_a_reset_the_same_requests_get_the_same_places_and_no_new_blocks(sizes, repeats):
    pool = ar.BlockPool(block_size=1024)
    first = [(a.block, a.offset) for a in map(pool.alloc, sizes)]
    blocks = len(pool.blocks)
    for _ in range(repeats):
        old = pool.alloc(1)
        pool.reset()
        assert not pool.is_live(old)
        with pytest.raises(ValueError, match="reclaimed"):
            pool.view(old)
        assert [(a.block, a.offset) for a in map(pool.alloc, sizes)] == first
    assert len(pool.blocks) <= blocks + 1


@SETTINGS
@given(hs.lists(_alloc_sizes(), min_size=1, max_size=6))
def test_a_reset_pool_holds_the_largest_demand_in_whole_blocks(epochs):
    # the residency the gem trades for speed: after epochs separated by resets, a pool holds exactly as many blocks
    # as the most demanding epoch needed on its own; no epoch costs a malloc once a larger one has been served
    pool, alone = ar.BlockPool(block_size=1024), []
    for sizes in epochs:
        fresh = ar.BlockPool(block_size=1024)
        for n in sizes:
            fresh.alloc(n)
        alone.append(len(fresh.blocks))
        held = len(pool.blocks)
        for n in sizes:
            pool.alloc(n)
        assert len(pool.blocks) == max(held, alone[-1]), "blocks a reset left behind are reused before malloc"
        assert pool.reserved >= pool.in_use
        pool.reset()
    assert len(pool.blocks) == max(alone) and pool.reserved == 1024 * max(alone)


def test_pool_edge_cases_and_bad_input():
    pool = ar.BlockPool(block_size=64, align=16, max_blocks=2)
    pool.reset()  # reset of a fresh pool
    assert pool.alloc(0).offset == 0 and pool.alloc(0).offset == 0
    assert pool.alloc(64).block == 0, "an exact fill of the first block"
    assert pool.alloc(64).block == 1
    assert pool.alloc(1) is None and pool.status == ar.OVERFLOW, "max_blocks reached: refused and flagged"
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError):
            pool.alloc(bad)
    with pytest.raises(ValueError):
        pool.alloc(8, align=0)
    with pytest.raises(ValueError):
        pool.alloc(8, align=48)  # does not divide the block size
    for kwargs in ({"block_size": 0}, {"align": 0}, {"max_blocks": 0}, {"block_size": 8, "align": 16}):
        with pytest.raises(ValueError):
            ar.BlockPool(**kwargs)
    # stale marks: from before a reset, and from above a release that was followed by new allocations
    pool = ar.BlockPool(block_size=1024, align=16)
    pool.alloc(50), pool.alloc(50)
    stale = pool.mark()
    pool.reset()
    big, small = pool.alloc(150), pool.alloc(10)
    pool.release(stale)
    assert pool.status == ar.INVALID and pool.is_live(big) and pool.alloc(10).offset == 176, "refused, nothing moved"
    pool = ar.BlockPool(block_size=1024, align=16)
    m0 = (pool.alloc(50), pool.mark())[1]
    m1 = (pool.alloc(50), pool.mark())[1]
    pool.release(m0)
    a = pool.alloc(150)
    pool.release(m1)
    assert pool.status == ar.INVALID and pool.is_live(a)
    pool.release(m0)  # still valid: LIFO
    assert pool.status == ar.INVALID and not pool.is_live(a) and pool.alloc(8).offset == 64
    b = ar.Bump(8)
    b.release(3)
    assert b.status == ar.INVALID and b.top == 0
    with pytest.raises(ValueError):
        ar.Bump(0)


# ---------------------------------------------------------------------------------------------
# the JAX arena against the Python model, operation by operation

CAP, K, L, R = 32, 4, 48, 4  # capacity, rows per push, operations per sequence, mark registers
NOOP, ALLOC, PUSH, RESET, MARK, RELEASE = range(6)


def _interpret(ops):
    """Run an (L, 3) int32 program [code, a, b] on a (CAP, 2) arena with lax.scan; per-step offset, top, status."""

    def step(carry, x):
        arena, regs = carry
        code, a, b, t = x[0], x[1], x[2], x[3]
        rows = jnp.stack([jnp.full((K,), t), jnp.arange(K)], axis=1).astype(jnp.float32)
        branches = [
            lambda: (arena, regs, jnp.int32(-2)),
            lambda: (*((lambda r: (r[0], regs, r[1]))(ar.alloc(arena, a, b))),),
            lambda: (*((lambda r: (r[0], regs, r[1]))(ar.push(arena, rows, a, b))),),
            lambda: (ar.reset(arena), regs, jnp.int32(-2)),
            lambda: (arena, regs.at[a].set(ar.mark(arena)), jnp.int32(-2)),
            lambda: (ar.release(arena, regs[a]), regs, jnp.int32(-2)),
        ]
        arena, regs, off = lax.switch(code, branches)
        return (arena, regs), jnp.stack([off, arena.top, arena.status])

    t = jnp.arange(L, dtype=jnp.int32)[:, None]
    (arena, _), out = lax.scan(step, (ar.create(CAP, (2,)), jnp.zeros(R, jnp.int32)), jnp.concatenate([ops, t], 1))
    return arena, out


interpret = jax.jit(_interpret)


def _reference(ops):
    bump, regs, buf, out = ar.Bump(CAP), [0] * R, np.zeros((CAP, 2), np.float32), []
    for t, (code, a, b) in enumerate(ops):
        off = -2
        if code == ALLOC:
            off = bump.alloc(a, b)
        elif code == PUSH:
            off = bump.alloc(a, b)
            if off is not None:
                buf[off : off + a] = np.stack([np.full(a, t), np.arange(a)], 1)
        elif code == RESET:
            bump.reset()
        elif code == MARK:
            regs[a] = bump.mark()
        elif code == RELEASE:
            bump.release(regs[a])
        out.append((-1 if off is None else off, bump.top, bump.status))
    return buf, np.array(out, np.int32)


_op = hs.one_of(
    hs.tuples(hs.just(ALLOC), hs.integers(0, 12), hs.sampled_from([1, 2, 3, 4, 8])),
    hs.tuples(hs.just(PUSH), hs.integers(0, K), hs.sampled_from([1, 2, 4])),
    hs.tuples(hs.just(RESET), hs.just(0), hs.just(1)),
    hs.tuples(hs.just(MARK), hs.integers(0, R - 1), hs.just(1)),
    hs.tuples(hs.just(RELEASE), hs.integers(0, R - 1), hs.just(1)),
)


@settings(max_examples=150, deadline=None, derandomize=True)
@given(hs.lists(_op, min_size=1, max_size=L))
def test_jax_arena_agrees_with_the_model_and_keeps_its_invariants(ops):
    ops = list(ops) + [(NOOP, 0, 1)] * (L - len(ops))
    arena, out = interpret(jnp.asarray(ops, jnp.int32))
    buf, ref = _reference(ops)
    out = np.asarray(out)
    np.testing.assert_array_equal(out, ref)  # every offset, top and status bit
    # invariants, from the JAX outputs alone: aligned, inside the buffer, live allocations disjoint
    live, regs = [], [0] * R
    for (code, a, b), (off, top, _) in zip(ops, out):
        if code in (ALLOC, PUSH) and off >= 0:
            assert off % b == 0 and off + a <= CAP
            live.append((off, off + a))
        elif code == RESET:
            live = []
        elif code == MARK:
            regs[a] = top
        elif code == RELEASE and top == regs[a]:
            live = [(s, e) for s, e in live if e <= top]
        assert 0 <= top <= CAP and all(e <= top for _, e in live)
        spans = sorted(s for s in live if s[1] > s[0])
        assert all(e0 <= s1 for (_, e0), (s1, _) in zip(spans, spans[1:]))
    # the buffer holds exactly what the model wrote
    np.testing.assert_array_equal(np.asarray(arena.buf), buf)


def test_overflow_flag_is_set_exactly_when_the_request_does_not_fit():
    tops, ns, aligns = np.meshgrid(np.arange(0, 11), np.arange(0, 13), np.arange(1, 6), indexing="ij")
    tops, ns, aligns = (x.ravel().astype(np.int32) for x in (tops, ns, aligns))

    def one(top, n, align):
        a = ar.create(10)._replace(top=top)
        a, off = ar.alloc(a, n, align)
        return off, a.top, a.status

    off, top, status = (np.asarray(x) for x in jax.jit(jax.vmap(one))(tops, ns, aligns))
    start = -(-tops // aligns) * aligns
    fits = start + ns <= 10
    np.testing.assert_array_equal(status, np.where(fits, 0, ar.OVERFLOW))
    np.testing.assert_array_equal(off, np.where(fits, start, -1))
    np.testing.assert_array_equal(top, np.where(fits, start + ns, tops))
    assert fits[(tops == 6) & (ns == 4) & (aligns == 1)].all(), "an exact fill fits"


def _primitives(jaxpr):
    """Names of every primitive in a jaxpr, nested jaxprs (jit, scan, cond bodies) included."""
    names = set()
    for e in jaxpr.eqns:
        names.add(e.primitive.name)
        for v in e.params.values():
            for sub in v if isinstance(v, (tuple, list)) else [v]:
                inner = getattr(sub, "jaxpr", sub)
                if hasattr(inner, "eqns"):
                    names |= _primitives(inner)
    return names


def test_particle_emission_under_scan_equals_a_python_list():
    steps, cap = 10_000, 24_000
    rng = np.random.default_rng(2)
    counts = rng.integers(0, K + 1, steps).astype(np.int32)

    @jax.jit
    def emit(counts, cap_arena):
        def step(arena, x):
            t, c = x
            rows = jnp.stack([jnp.full((K,), t), jnp.arange(K)], 1).astype(jnp.float32)
            return ar.push(arena, rows, c)

        return lax.scan(step, cap_arena, (jnp.arange(steps, dtype=jnp.int32), counts))

    expect = [(t, i) for t, c in enumerate(counts) for i in range(c)]
    arena, offsets = emit(counts, ar.create(cap, (2,)))
    top = int(arena.top)
    assert top == len(expect) and int(arena.status) == 0
    np.testing.assert_array_equal(np.asarray(arena.buf[:top]), np.array(expect, np.float32))
    np.testing.assert_array_equal(np.asarray(offsets), np.concatenate([[0], np.cumsum(counts)[:-1]]))
    # too small: the pushes that do not fit are refused, the flag is raised, nothing earlier is overwritten
    small, offsets = emit(counts, ar.create(1000, (2,)))
    assert int(small.status) == ar.OVERFLOW
    bump, kept = ar.Bump(1000), []
    for t, c in enumerate(counts):
        if bump.alloc(int(c)) is not None:
            kept += [(t, i) for i in range(c)]
    assert int(small.top) == bump.top == len(kept)
    np.testing.assert_array_equal(np.asarray(small.buf[: len(kept)]), np.array(kept, np.float32))
    inner = _primitives(jax.make_jaxpr(emit)(counts, ar.create(cap, (2,))).jaxpr)
    assert "scan" in inner and "scatter" in inner, inner
    assert not any("callback" in p or "infeed" in p for p in inner), "no host round trip in the loop"


def test_alloc_reset_mark_release_do_constant_work_and_never_touch_the_buffer():
    # "memory allocation is fast": an allocation is a few scalar integer operations, whatever the capacity
    sizes = []
    for cap in (10, 10**6):
        arena = jax.eval_shape(lambda: ar.create(cap, (3,)))
        for fn in (lambda a: ar.alloc(a, 7, 4)[0], ar.reset, lambda a: ar.release(a, ar.mark(a))):
            closed = jax.make_jaxpr(fn)(arena)
            jaxpr = closed.jaxpr
            assert jaxpr.outvars[0] is jaxpr.invars[0], "the buffer passes through untouched"
            assert all(v.aval.shape == () for e in jaxpr.eqns for v in e.outvars), "only scalar work"
            sizes.append(len(jaxpr.eqns))
    assert sizes[:3] == sizes[3:], "the same work for 10 rows and for a million"


def test_mark_release_reset_and_invalid_requests_under_jit():
    @jax.jit
    def prog(n, m):
        a = ar.create(16)
        a, _ = ar.alloc(a, 5)
        m0 = ar.mark(a)
        a, o1 = ar.alloc(a, n)  # traced size (negative -> INVALID)
        a = ar.release(a, m)  # traced mark (above top -> INVALID)
        a2 = ar.release(ar.reset(a), m0)  # a stale mark after reset
        return a.top, a.status, o1, a2.top, a2.status

    top, status, o1, top2, status2 = map(int, prog(jnp.int32(3), jnp.int32(5)))
    assert (top, status, o1, top2, status2) == (5, 0, 5, 0, ar.INVALID)
    top, status, o1, _, _ = map(int, prog(jnp.int32(-1), jnp.int32(9)))
    assert (top, status, o1) == (5, ar.INVALID, -1)
    a, off = jax.jit(ar.push)(ar.create(8), jnp.ones(4), jnp.int32(7))  # count > k, traced
    assert (int(off), int(a.top), int(a.status)) == (-1, 0, ar.INVALID) and not np.asarray(a.buf).any()
    m = ar.live_mask(ar.alloc(ar.create(6), 4)[0])
    np.testing.assert_array_equal(np.asarray(m), [1, 1, 1, 1, 0, 0])


def test_bad_static_input_raises_outside_jit():
    a = ar.create(8, (3,))
    for kwargs in ({"capacity": 0}, {"capacity": 2.5}, {"capacity": 4, "row_shape": (-1,)},
                   {"capacity": 4, "row_shape": 2.0}, {"capacity": 4, "row_shape": (2.0,)}):
        with pytest.raises(ValueError):
            ar.create(**kwargs)
    assert ar.create(4, 3).buf.shape == (4, 3), "an int row_shape is one dimension"
    with pytest.raises(ValueError, match="align"):
        ar.round_up(5, 0)
    with pytest.raises(ValueError, match=">= 0"):
        ar.alloc(a, -1)
    with pytest.raises(ValueError, match="align"):
        ar.alloc(a, 1, 0)
    with pytest.raises(ValueError, match="integer"):
        ar.alloc(a, 1.5)
    with pytest.raises(ValueError, match="shape"):
        ar.push(a, jnp.ones((2, 4)))
    with pytest.raises(ValueError, match="<= 2"):
        ar.push(a, jnp.ones((2, 3)), 3)
    with pytest.raises(ValueError):
        ar.release(a, -1)
    with pytest.raises(ValueError, match="under jit"):
        jax.jit(lambda n: ar.alloc(a, n))(1.0)
    # eager overflow is a flag, as under jit, not an exception
    b, off = ar.alloc(a, 9)
    assert int(off) == -1 and int(b.status) == ar.OVERFLOW


def test_vmap_dtypes_and_the_gradient_of_a_push(x64):
    pushes = jax.jit(jax.vmap(lambda a, r, c: ar.push(a, r, c)))
    arenas = jax.vmap(lambda _: ar.create(6, (), jnp.float64))(jnp.arange(3))
    arenas, offs = pushes(arenas, jnp.arange(12.0).reshape(3, 4), jnp.array([1, 4, 0], jnp.int32))
    arenas, offs2 = pushes(arenas, -jnp.ones((3, 4)), jnp.array([4, 4, 4], jnp.int32))
    buf = np.asarray(arenas.buf)
    assert buf.dtype == np.float64
    np.testing.assert_array_equal(np.asarray(offs), [0, 0, 0])
    np.testing.assert_array_equal(np.asarray(offs2), [1, -1, 0])
    np.testing.assert_array_equal(buf, [[0, -1, -1, -1, -1, 0], [4, 5, 6, 7, 0, 0], [-1, -1, -1, -1, 0, 0]])
    np.testing.assert_array_equal(np.asarray(arenas.status), [0, ar.OVERFLOW, 0])
    ints, _ = ar.push(ar.create(4, (2,), jnp.int16), jnp.ones((1, 2), jnp.int16))
    assert ints.buf.dtype == jnp.int16 and int(ints.top) == 1
    # the stored rows are a linear function of the pushed rows: d buf / d rows is a 0/1 selection
    f = jax.jit(lambda r: ar.push(ar.create(5, (), jnp.float64)._replace(top=jnp.int32(2)), r, 2)[0].buf)
    check_grads(f, (jnp.array([0.5, -1.0, 2.0], jnp.float64),), order=1, modes=["fwd", "rev"])
    jac = np.asarray(jax.jacfwd(f)(jnp.ones(3, jnp.float64)))
    np.testing.assert_array_equal(jac, [[0, 0, 0], [0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0]])


I32 = np.iinfo(np.int32)


def test_arguments_outside_int32_are_refused_never_wrapped(x64):
    a = ar.alloc(ar.create(8), 2)[0]
    # concrete: a clear ValueError, not a wrapped int32 (2**32 + 3 used to allocate 3 rows)
    for call in (lambda: ar.alloc(a, np.int64(2**32 + 3)), lambda: ar.alloc(a, 2**40),
                 lambda: ar.alloc(a, 1, np.int64(2**33)), lambda: ar.release(a, np.int64(2**32 + 1)),
                 lambda: ar.push(a, jnp.ones(4), np.uint64(2**32 + 2))):
        with pytest.raises(ValueError, match="int32"):
            call()
    with pytest.raises(ValueError):
        ar.create(2**31 - 1)
    # traced wide or unsigned integers saturate: too big to fit is OVERFLOW, a mark above the top INVALID
    f = jax.jit(lambda arena, n, al: ar.alloc(arena, n, al))
    for n, al, expect in [(np.int64(2**32 + 3), np.int64(1), (-1, 2, ar.OVERFLOW)),
                          (np.uint32(2**31), np.uint32(1), (-1, 2, ar.OVERFLOW)),
                          (np.int64(1), np.int64(2**40), (-1, 2, ar.OVERFLOW)),
                          (np.int64(-(2**32) + 3), np.int64(1), (-1, 2, ar.INVALID))]:
        b, off = f(a, jnp.asarray(n), jnp.asarray(al))
        assert (int(off), int(b.top), int(b.status)) == expect, (n, al)
    b = jax.jit(ar.release)(a, jnp.asarray(np.int64(2**32 + 1)))
    assert (int(b.top), int(b.status)) == (2, ar.INVALID)
    b, off = jax.jit(lambda c: ar.push(a, jnp.ones(4), c))(jnp.asarray(np.uint32(2**32 - 3)))
    assert (int(off), int(b.top), int(b.status)) == (-1, 2, ar.INVALID)


def test_large_alignments_do_not_overflow_the_round_up():
    # top + align - 1 used to wrap in int32: align 2**31 - 1 at top 2 gave offset 2, misaligned, and "fitted"
    tops = np.array([0, 1, 2, 5, 9, 10], np.int32)
    aligns = np.array([1, 3, 7, 2**30, 2**30 + 1, 2**31 - 2, I32.max], np.int32)
    tt, aa = (x.ravel() for x in np.meshgrid(tops, aligns, indexing="ij"))

    def one(top, align):
        b, off = ar.alloc(ar.create(10)._replace(top=top), 1, align)
        return off, b.top, b.status

    off, top, status = (np.asarray(x) for x in jax.jit(jax.vmap(one))(tt, aa))
    start = [-(-int(t) // int(al)) * int(al) for t, al in zip(tt, aa)]  # Python integers: exact
    fits = np.array([s + 1 <= 10 for s in start])
    np.testing.assert_array_equal(off, np.where(fits, start, -1))
    np.testing.assert_array_equal(status, np.where(fits, 0, ar.OVERFLOW))
    np.testing.assert_array_equal(top, np.where(fits, np.array(start) + 1, tt))
    b, off = ar.alloc(ar.create(10)._replace(top=jnp.int32(2)), 1, I32.max)
    assert (int(off), int(b.status)) == (-1, ar.OVERFLOW)


def test_stale_marks_what_each_side_detects():
    # documented limitation of the integer marks of Bump and the JAX arena: a stale mark is refused when it lies
    # above the top, and taken for a valid one when the arena has regrown past it; BlockPool refuses both
    for regrow in (2, 9):
        a = ar.alloc(ar.create(16), 6)[0]
        stale = ar.mark(a)
        a = ar.alloc(ar.reset(a), regrow)[0]
        b = ar.release(a, stale)
        if regrow < 6:
            assert (int(b.top), int(b.status)) == (regrow, ar.INVALID)
        else:
            assert (int(b.top), int(b.status)) == (6, 0), "undetectable with a bare integer mark"
        bump = ar.Bump(16)
        bump.alloc(6)
        m = bump.mark()
        bump.reset()
        bump.alloc(regrow)
        bump.release(m)
        assert (bump.top, bump.status) == (int(b.top), int(b.status)), "the model agrees"
        pool = ar.BlockPool(block_size=64, align=1)
        pool.alloc(6)
        m = pool.mark()
        pool.reset()
        kept = pool.alloc(regrow)
        pool.release(m)
        assert pool.status == ar.INVALID and pool.is_live(kept), "the pool's marks catch both"
