chapter: II.9
title: Face-connected line segments in n dimensions
pages: "89-92"
tests:
  - tests/numerical/test_ndline.py
benchmarks: [bench_ndline]
claims:
  - id: ii-9-path-length
    page: 90
    source: gem
    claim: A face-connected shortest path between lattice points P and Q has m = sum |q_i - p_i| steps; neighbours are lattice points with n - 1 coordinates in common (4-connection in 2-D, 6-connection in 3-D), and the path generated from P reaches Q.
    status: confirmed
    tests:
      - tests/numerical/test_ndline.py::test_path_is_face_connected_ends_at_q_and_every_voxel_meets_the_segment
      - tests/numerical/test_ndline.py::test_edge_cases
    section: The gem's claims, checked
  - id: ii-9-voxels-of-the-segment
    page: 89
    source: gem
    claim: The generated sequence represents the segment in the discrete space (a rasterisation of the line as a path of neighbouring lattice points).
    status: confirmed
    tests:
      - tests/numerical/test_ndline.py::test_path_is_face_connected_ends_at_q_and_every_voxel_meets_the_segment
      - tests/numerical/test_ndline.py::test_exhaustive_small_lines_equal_the_rational_order_and_the_c_model
    section: The gem's claims, checked
  - id: ii-9-classical-2d
    page: 89
    source: gem
    claim: In two dimensions the algorithm coincides with any classical 4-connected straight-line drawing algorithm (true up to the tie rule; with ties to x the classical closest-neighbour line is identical).
    status: confirmed
    tests:
      - tests/numerical/test_ndline.py::test_2d_equals_the_classical_4_connected_line
    section: The gem's claims, checked
  - id: ii-9-uniform
    page: "89, 91"
    source: gem
    claim: Among all discrete segments joining the two points the path's directions are uniformly distributed, the occurrences of each direction as evenly spaced as possible.
    status: confirmed
    tests:
      - tests/numerical/test_ndline.py::test_steps_of_each_axis_are_as_evenly_spaced_as_possible
    section: The gem's claims, checked
  - id: ii-9-definition-order
    page: 90
    source: gem
    claim: The path is defined by ordering the points of the segment at t = h/n_i (h = 1..n_i), ties to the smaller dimension, and this is what the algorithm generates.
    status: corrected
    correction: "The counters (and the C code) order the events at $t = (h - \\tfrac12)/n_i$, the crossings of the voxel faces; the printed $t = h/n_i$ gives another line (for $n = (1, 3)$: `1011` versus `1101`). The definition should read $t = (2h - 1)/(2n_i)$."
    tests:
      - tests/numerical/test_ndline.py::test_printed_definition_is_a_different_order_and_the_c_code_follows_the_faces
    section: Errata
  - id: ii-9-counters
    page: 92
    source: gem
    claim: Integer counters d_i, started at half their increment, with the increment added to the smallest one at each step (its axis emitted), until all d_i >= 2l, generate the line; without the half start the path is another rasterisation.
    status: confirmed
    tests:
      - tests/numerical/test_ndline.py::test_exhaustive_small_lines_equal_the_rational_order_and_the_c_model
      - tests/numerical/test_ndline.py::test_random_lines_in_4d_and_5d_equal_the_rational_order_and_the_c_model
      - tests/numerical/test_ndline.py::test_printed_definition_is_a_different_order_and_the_c_code_follows_the_faces
    section: The gem's claims, checked
  - id: ii-9-printed-increments
    page: 92
    source: gem
    claim: "The values n'_{i'} = 2n''_i are used, the cells start at n'_{i'}/2, and the procedure runs until every d_i reaches 2l + n''_{i'}."
    status: corrected
    correction: "The primes are mixed up: with $n'_i = l/n_i$ the increment is $n''_i = 2n'_i$, the start $n''_i/2 = n'_i$, and after its $n_i$ steps a counter holds $(2n_i + 1)\\,n'_i = 2l + n'_i$ (not $2l + n''_i$)."
    tests:
      - tests/numerical/test_ndline.py::test_counters_start_at_n_prime_and_end_at_2l_plus_n_prime
    section: Errata
  - id: ii-9-common-multiple
    page: 92
    source: gem
    claim: Instead of the least common multiple of the n_i (computable in O(n log k) by table lookup) any simple common multiple can be used.
    status: confirmed
    tests:
      - tests/numerical/test_ndline.py::test_product_common_multiple_overflows_int32_and_ours_stays_exact
    section: The maths
  - id: ii-9-c-follows-faces
    page: 92
    source: code
    claim: ndline.c (Init/Incr, the product of the lengths as common multiple, first minimum on ties) generates the gem's line.
    status: confirmed
    tests:
      - tests/numerical/test_ndline.py::test_exhaustive_small_lines_equal_the_rational_order_and_the_c_model
      - tests/numerical/test_ndline.py::test_random_lines_in_4d_and_5d_equal_the_rational_order_and_the_c_model
    section: The gem's claims, checked
  - id: ii-9-c-overflow
    page: 92
    source: code
    claim: ndline.c's common multiple, the product of the non-zero lengths in int arithmetic, serves for any end points.
    status: refuted
    correction: "The product overflows 32-bit integers (four axes of about 300 give $8.1\\cdot10^9$) and the wrapped counters give a wrong line. A product that fits is not safe either: the counters are compared with $2l$ and end at $2l + n'_i$, so they wrap once $l$ passes about $2^{30}$ (lengths 250, 250, 200, 100: $l = 1.25\\cdot10^9$, no step at all). The module compares $(2k_i + 1)n_j < (2k_j + 1)n_i$ exactly in 64-bit products built from 32-bit pieces, with no common multiple, for any lengths below $2^{31}$."
    tests:
      - tests/numerical/test_ndline.py::test_product_common_multiple_overflows_int32_and_ours_stays_exact
      - tests/numerical/test_ndline.py::test_c_code_fails_already_when_twice_the_product_overflows
      - tests/numerical/test_ndline.py::test_long_lines_whose_cross_products_overflow_int32
      - tests/numerical/test_ndline.py::test_lines_of_2_to_the_31_steps_or_more_are_rejected_and_flagged_under_jit
    section: Errata
  - id: ii-9-c-end-marker
    page: 92
    source: code
    claim: Incr safely marks the end of the line by returning -1.
    status: refuted
    correction: The final call executes its update with the index -1 before returning, reading and writing D[-1] out of bounds (and reading N[-1] and S[-1]). The module's fixed-capacity scan marks the steps after the end with (-1, 0) by selection, never by indexing, and keeps the end point.
    tests:
      - tests/numerical/test_ndline.py::test_c_code_reads_and_writes_d_minus_1_on_the_final_call_and_ours_does_not
      - tests/numerical/test_ndline.py::test_capacity_overflow_is_reported_and_the_prefix_is_right
    section: Errata
