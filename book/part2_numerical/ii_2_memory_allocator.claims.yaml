chapter: II.2
title: A simple fast memory allocator
pages: "49-50"
tests:
  - tests/numerical/test_arena.py
benchmarks: [bench_arena]
claims:
  - id: ii-2-linked-blocks
    page: 49
    source: gem
    claim: The package keeps a linked list of blocks and allocates from them sequentially; when a block is exhausted it moves to the next block, and when there is none it gets a new one from malloc().
    status: confirmed
    tests:
      - tests/numerical/test_arena.py::test_pool_makes_the_c_choices_once_the_defects_are_fixed
      - tests/numerical/test_arena.py::test_pool_invariants_on_random_operation_sequences
    section: The code
  - id: ii-2-reset-and-free
    page: 49
    source: gem
    claim: A pool can be freed (all its memory returned with free()) or reset (nothing freed, the high-water mark rewound), after which its memory is reused without being allocated again.
    status: confirmed
    tests:
      - tests/numerical/test_arena.py::test_a_reset_pool_holds_the_largest_demand_in_whole_blocks
      - tests/numerical/test_arena.py::test_after_a_reset_the_same_requests_get_the_same_places_and_no_new_blocks
      - tests/numerical/test_arena.py::test_defect_1_free_pool_reads_freed_headers_and_ours_does_not
    section: Two pools in a ray tracer
  - id: ii-2-multiple-pools
    page: 49
    source: gem
    claim: The programmer can create several pools and switch between them.
    status: confirmed
    tests:
      - tests/numerical/test_arena.py::test_defect_5_one_global_pool_lets_a_library_clobber_its_caller
    section: Errata
  - id: ii-2-fast
    page: 49
    source: gem
    claim: Memory allocation is fast.
    status: confirmed
    tests:
      - tests/numerical/test_arena.py::test_alloc_reset_mark_release_do_constant_work_and_never_touch_the_buffer
    section: The gem's claims, checked
  - id: ii-2-locality
    page: 49
    source: gem
    claim: Data is likely to have greater locality.
    status: confirmed
    tests:
      - tests/numerical/test_arena.py::test_pool_invariants_on_random_operation_sequences
      - tests/numerical/test_arena.py::test_particle_emission_under_scan_equals_a_python_list
      - tests/numerical/test_arena.py::test_defect_3_an_exact_fit_is_rejected_by_the_c_and_accepted_by_ours
    section: The maths
  - id: ii-2-no-free-routine
    page: 49
    source: gem
    claim: No free routine is needed for each data structure, and the code of many operations became simpler.
    status: not-checkable
    why: A statement about the structure of client code (Hill's ray tracer), not about the allocator; the chapter's simulation and particle loop need no per-object free, which illustrates it but proves nothing general.
  - id: ii-2-reset-simple
    page: 49
    source: gem
    claim: Resetting the pool is extremely simple and may replace many calls to free().
    status: confirmed
    tests:
      - tests/numerical/test_arena.py::test_alloc_reset_mark_release_do_constant_work_and_never_touch_the_buffer
      - tests/numerical/test_arena.py::test_after_a_reset_the_same_requests_get_the_same_places_and_no_new_blocks
    section: The maths
  - id: ii-2-fewer-leaks
    page: "49-50"
    source: gem
    claim: Space leaks are less likely; in the ray tracer all space leaks were eradicated.
    status: confirmed
    tests:
      - tests/numerical/test_arena.py::test_after_a_reset_the_same_requests_get_the_same_places_and_no_new_blocks
      - tests/numerical/test_arena.py::test_defect_1_free_pool_reads_freed_headers_and_ours_does_not
    section: Two pools in a ray tracer
  - id: ii-2-residency
    page: 49
    source: gem
    claim: Individual structures cannot be freed, which may increase the program's residency.
    status: confirmed
    tests:
      - tests/numerical/test_arena.py::test_a_reset_pool_holds_the_largest_demand_in_whole_blocks
      - tests/numerical/test_arena.py::test_pool_invariants_on_random_operation_sequences
    section: Two pools in a ray tracer
  - id: ii-2-ran-faster
    page: 50
    source: gem
    claim: With the package the ray tracer ran faster, though not spectacularly, because it spends most of its time computing intersections.
    status: not-checkable
    why: Hill's ray tracer and the 1991 malloc it was compared with are not available, and timings are never test assertions. The chapter measures the same trade today in Python, NumPy, JAX and (where a C compiler is installed) C, malloc/free against a bump pointer (section "The gem's claims, checked") and the benchmark bench_arena times the JAX arena against NumPy.
    section: The gem's claims, checked
  - id: ii-2-code-free-pool
    page: 50
    source: code
    claim: AllocFreePool returns every block and header of the current pool to the system.
    status: corrected
    correction: Its loop runs `free(hdr); hdr = hdr->next;`, reading each header after freeing it, a heap use after free on every call (AddressSanitizer reports it). Read `next` before `free(hdr)`.
    tests:
      - tests/numerical/test_arena.py::test_defect_1_free_pool_reads_freed_headers_and_ours_does_not
      - tests/numerical/test_arena.py::test_defect_1_addresssanitizer_sees_the_use_after_free
    section: Errata
  - id: ii-2-code-size-check
    page: 50
    source: code
    claim: Alloc(n) returns n bytes inside a block of the pool.
    status: corrected
    correction: There is no size check; a request larger than the 100 KiB block size gets a new block and runs past its end. A request larger than a block must be an error (or get a block of its own).
    tests:
      - tests/numerical/test_arena.py::test_defect_2_a_request_larger_than_a_block
    section: Errata
  - id: ii-2-code-exact-fit
    page: 50
    source: code
    claim: A block is used until it cannot hold the next request.
    status: corrected
    correction: The test `free >= end` also moves on when the request would end exactly at the block's end, so a request that exactly fills a block goes to a new one and the tail is wasted; the fit test is `start + n <= end`.
    tests:
      - tests/numerical/test_arena.py::test_defect_3_an_exact_fit_is_rejected_by_the_c_and_accepted_by_ours
      - tests/numerical/test_arena.py::test_overflow_flag_is_set_exactly_when_the_request_does_not_fit
    section: Errata
  - id: ii-2-code-alignment
    page: 50
    source: code
    claim: Sizes are rounded up to a multiple of 4 bytes to keep allocations aligned.
    status: corrected
    correction: Four bytes misalign `double` and SIMD data on today's ABIs, where malloc guarantees 16; align to 16 by default and allow a larger alignment per request.
    tests:
      - tests/numerical/test_arena.py::test_defect_4_four_byte_alignment_misaligns_doubles
    section: Errata
  - id: ii-2-code-global
    page: 50
    source: code
    claim: Several pools are handled by AllocInit and AllocSetPool.
    status: corrected
    correction: The current pool is a single global variable, so the API is not reentrant, and code that switches pools without switching back makes its caller allocate from (and lose data in) the wrong pool. Pass pools explicitly.
    tests:
      - tests/numerical/test_arena.py::test_defect_5_one_global_pool_lets_a_library_clobber_its_caller
    section: Errata
