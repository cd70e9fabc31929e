chapter: I.6
title: Generating isovalue contours from a pixmap
pages: "29-33"
tests:
  - tests/image/test_freeman.py
benchmarks: [bench_freeman]
claims:
  - id: i-6-fig-2b-chain
    page: 30
    source: gem
    claim: Fig. 2b lists "the 22 example vectors" of the contour of elevation 200 in Fig. 2a, printed as 222000110564577044443.
    status: corrected
    correction: The printed string has 21 digits and its steps sum to (1, 1), so it does not close. The book's contour.c (modelled line by line) and our tracer give the 22-vector chain 2220001105645757044443 from (1, 2), which closes; the printed string lost one 5.
    tests:
      - tests/image/test_freeman.py::test_fig_2a_gives_the_22_vector_chain_and_the_ocr_string_lost_a_digit
    section: "Fig. 2b: the 22 vectors"
  - id: i-6-walk-left-start
    page: 30
    source: gem
    claim: Started at x = 3, y = 2, the walk begins at x = 1, y = 2 and its first move is to x = 1, y = 3.
    status: confirmed
    tests:
      - tests/image/test_freeman.py::test_walk_left_start_and_first_move_of_the_example
    section: "Fig. 2b: the 22 vectors"
  - id: i-6-outermost-edge
    page: 29
    source: gem
    claim: In all cases the algorithm follows the outermost edge of the contour.
    status: refuted
    correction: When a hole of the region lies left of the seed in the seed's row, the walk left stops at the hole and the hole's boundary is traced (counter-clockwise, positive area). Starting at the leftmost sample of the seed's 8-connected component in that row (trace_outer) always gives the outer boundary.
    tests:
      - tests/image/test_freeman.py::test_gem_start_rule_traces_a_hole_when_one_lies_left_of_the_seed
      - tests/image/test_freeman.py::test_outer_trace_visits_exactly_the_pixels_4_adjacent_to_the_exterior
      - tests/image/test_freeman.py::test_outer_chain_is_opencv_findcontours_up_to_its_start
    section: The outermost edge
  - id: i-6-clockwise
    page: 29
    source: gem
    claim: The edge is followed clockwise until the path returns to its start, each vector pointing to an immediate neighbour.
    status: confirmed
    tests:
      - tests/image/test_freeman.py::test_closure_orientation_and_lattice_area_identity
      - tests/image/test_freeman.py::test_gem_start_rule_traces_a_hole_when_one_lies_left_of_the_seed
      - tests/image/test_freeman.py::test_outer_chain_is_opencv_findcontours_up_to_its_start
    section: Independent references
  - id: i-6-cases
    page: 29
    source: gem
    claim: The algorithm handles contours of a single sample, contours surrounding regions of another elevation, contours that are not closed curves (thin lines, walked out and back) and curves that touch themselves in loops.
    status: confirmed
    tests:
      - tests/image/test_freeman.py::test_single_pixel_lines_and_edges
      - tests/image/test_freeman.py::test_matches_the_model_of_contour_c_on_random_masks
      - tests/image/test_freeman.py::test_outer_trace_visits_exactly_the_pixels_4_adjacent_to_the_exterior
    section: Independent references
  - id: i-6-sample-c-outside
    page: 31
    source: gem
    claim: On arrival at a sample, the neighbour to the left of the heading (sample C of Fig. 3) is always outside, so the first probe is last_dir + 1 (even) or last_dir + 2 (odd), modulo 8.
    status: confirmed
    tests:
      - tests/image/test_freeman.py::test_sample_c_is_outside_at_every_step_of_every_trace
    section: Sample C is always outside
  - id: i-6-three-bits
    page: 31
    source: gem
    claim: Only three bits are needed to encode each direction vector.
    status: confirmed
    tests:
      - tests/image/test_freeman.py::test_pack3_uses_three_bits_per_vector_and_round_trips
    section: The code
  - id: i-6-single-sample
    page: 29
    source: code
    claim: For a region of one sample, contour.c returns a chain of one vector with the arbitrary direction 0.
    status: corrected
    correction: That chain does not close (its step leaves the sample). The natural answer is the empty chain, which trace_contour returns (n = 0, closed).
    tests:
      - tests/image/test_freeman.py::test_single_pixel_lines_and_edges
    section: Errata
  - id: i-6-termination-errata
    page: 31
    source: errata
    claim: The program stopped as soon as the path returned to its start; the errata fix (M. Beregov, 1997) stops only when, back at the start, the next direction equals the first one.
    status: confirmed
    tests:
      - tests/image/test_freeman.py::test_original_termination_cuts_chains_short_and_the_errata_rule_does_not
      - tests/image/test_freeman.py::test_matches_the_model_of_contour_c_on_random_masks
    section: Errata
  - id: i-6-storage-schemes
    page: 31-32
    source: gem
    claim: A memory-efficient version would count the vectors in a first pass, allocate, and retrace to pack them in 3 bits each; alternatively a linked list of blocks of packed vectors avoids the pre-scan while keeping speed; or the vectors can be streamed to a file.
    status: not-checkable
    why: Design advice about memory management in C, with no numbers to reproduce. The JAX version has a static buffer of max_len codes and a flag when it is too short, and pack3/unpack3 do the 3-bit packing; a count-then-retrace scheme works because the walk is deterministic (a retrace with a larger max_len gives the same prefix, tested).
    tests:
      - tests/image/test_freeman.py::test_max_len_overflow_is_flagged
    section: The code
  - id: i-6-offline-samples
    page: 31
    source: gem
    claim: The whole array need not fit in memory; in_cont may read samples from offline storage at random.
    status: not-checkable
    why: A remark about I/O; the tracer reads each sample it probes through one predicate, so it holds by construction, but nothing here runs off-line.
    section: The code
