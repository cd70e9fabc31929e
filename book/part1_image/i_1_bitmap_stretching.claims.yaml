chapter: I.1
title: Fast bitmap stretching
pages: "4-7"
tests:
  - tests/image/test_stretch.py
benchmarks: [bench_stretch]
extra_pages: []
claims:
  - id: i-1-stretcher-reinterpretation
    page: 5
    source: gem
    claim: >-
      Read as 1-D coordinates, Bresenham's first-octant stepper stretches a source line (length dy) onto a destination line (length dx), selecting one source pixel per destination pixel in a uniform way.
    status: confirmed
    tests:
      - tests/image/test_stretch.py::test_closed_form_is_round_half_up_of_i_dy_over_dx
      - tests/image/test_stretch.py::test_scan_equals_closed_form_for_all_sizes_up_to_64
      - tests/image/test_stretch.py::test_c_reference_model_equals_closed_form_in_all_four_directions
    section: The maths
  - id: i-1-closed-form
    page: "5-6"
    source: gem
    claim: >-
      The source pixel selected for destination pixel i (derived here, not stated in the gem) is s_i = floor(i dy/dx + 1/2) = floor((2 i dy + dx)/(2 dx)), for enlarging and diminishing alike.
    status: confirmed
    tests:
      - tests/image/test_stretch.py::test_closed_form_is_round_half_up_of_i_dy_over_dx
      - tests/image/test_stretch.py::test_scan_equals_closed_form_for_all_sizes_up_to_64
    section: The maths
  - id: i-1-enlarge-diminish
    page: "5-6"
    source: gem
    claim: >-
      dx > dy enlarges the source line, dy > dx diminishes it, and dx = dy reproduces it.
    status: confirmed
    tests:
      - tests/image/test_stretch.py::test_index_map_properties_magnify_minify_identity
    section: The maths
  - id: i-1-uniform-selection
    page: 5
    source: gem
    claim: >-
      The source pixels are selected uniformly.
    status: corrected
    correction: >-
      The positions are evenly spaced, but because end points map to end points the two end source pixels are read about half as often as the interior ones when enlarging (first ⌈dx/2dy⌉, last ⌊dx/2dy⌋ + 1 times, interior ⌊dx/dy⌋ or ⌈dx/dy⌉); an integer zoom n_dst = k n_src (k ≥ 3) therefore gives uneven blocks, e.g. 3 → 9 pixels reads them 2, 4, 3 times. Even replication needs n_dst − 1 = k (n_src − 1).
    tests:
      - tests/image/test_stretch.py::test_use_counts_when_magnifying
      - tests/image/test_stretch.py::test_integer_zoom_replicates_unevenly_and_the_gems_own_zoom_evenly
    section: The maths
  - id: i-1-second-octant
    page: 5
    source: gem
    claim: >-
      The line pseudocode also works in the second octant, but the lines are not continuous since x always advances by 1; this suits the stretcher.
    status: confirmed
    tests:
      - tests/image/test_stretch.py::test_second_octant_lines_are_not_continuous
    section: The maths
  - id: i-1-line-pseudocode-count
    page: "4-5"
    source: gem
    claim: >-
      The printed line procedure (for i ← 1, i <= dx) draws the line from (x1, y1) to (x2, y2).
    status: corrected
    correction: >-
      It writes dx pixels, from x1 to x2 − 1, and never the end point (x2, y2); a line with both end points needs dx + 1 iterations.
    tests:
      - tests/image/test_stretch.py::test_printed_line_misses_its_end_point
    section: Errata
  - id: i-1-stretch-pseudocode-count
    page: 6
    source: gem
    claim: >-
      The printed Stretch pseudocode (for i ← 0, i < dx) stretches the source line onto the destination line x1 to x2.
    status: corrected
    correction: >-
      It writes only dx of the dx + 1 destination pixels (the C code has d <= dx) and writes nothing when dx = 0.
    tests:
      - tests/image/test_stretch.py::test_printed_pseudocode_writes_dx_pixels_and_nothing_for_dx_0
    section: Errata
  - id: i-1-pseudocode-typos
    page: 6
    source: gem
    claim: >-
      The Stretch pseudocode reads ReadPixel(yl, yr), e ← e − dx^2, e ← e + dv, and sign(n) tests x.
    status: corrected
    correction: >-
      Read ReadPixel(y1, yr), e ← e − dx2 (the doubled dx), e ← e + dy (the doubled dy) and a sign(n) that tests n. Read literally, dx^2 gives wrong indices for most lengths. (Possibly damage in the text we work from.)
    tests:
      - tests/image/test_stretch.py::test_printed_typos_read_literally_break_the_stepper
    section: Errata
  - id: i-1-sign-zero
    page: "6-7"
    source: gem
    claim: >-
      sign need not return 0 for a zero difference, because then dx or dy is 0, which is a line of length 1 and needs no special case.
    status: refuted
    correction: >-
      For dx = 0 (a one-pixel destination) the C code's loop never ends, whatever sign returns: e starts at 2dy ≥ 0 and e −= 2dx never makes it negative. RectStretch hangs for a one-row or one-column destination. dy = 0 is harmless. Ours reads the first source pixel for n_dst = 1.
    tests:
      - tests/image/test_stretch.py::test_c_stretch_never_returns_for_a_one_pixel_destination_and_ours_does
    section: Errata
  - id: i-1-integer-only
    page: "6-7"
    source: gem
    claim: >-
      The stretcher uses only integer arithmetic, with no multiplications or divisions.
    status: confirmed
    tests:
      - tests/image/test_stretch.py::test_loop_uses_only_integer_additions_and_comparisons
    section: The gem's claims, checked
  - id: i-1-fast
    page: "6-7"
    source: gem
    claim: >-
      The stretcher is very efficient and fast (suited to real-time painting programs).
    status: not-checkable
    why: >-
      A statement about 1990 CPUs, where a multiply and a divide per pixel were expensive. Today the index map is computed once per size and the cost is the gather; the benchmark (bench_stretch) compares it with jax.image.resize, Pillow and OpenCV (INTER_NEAREST and INTER_NEAREST_EXACT), each first checked against its own rule, for information only.
    section: The gem's claims, checked
  - id: i-1-rect-stretch
    page: "411-413"
    source: code
    claim: >-
      RectStretch enlarges or diminishes a source rectangle onto a destination rectangle, flipping when the corners are given in reverse order.
    status: confirmed
    tests:
      - tests/image/test_stretch.py::test_rect_stretch_matches_the_c_reference_model
    section: The code
  - id: i-1-circle-stretch
    page: "411-413"
    source: code
    claim: >-
      CircleStretch wraps a rectangle onto a filled Bresenham circle, stretching one source row onto each horizontal chord.
    status: confirmed
    tests:
      - tests/image/test_stretch.py::test_circle_half_widths_match_the_c_circle_loop
      - tests/image/test_stretch.py::test_circle_stretch_matches_the_c_reference_model
      - tests/image/test_stretch.py::test_circle_area_and_channels
    section: Stretching onto a circle
  - id: i-1-circle-source-rows
    page: "411-413"
    source: code
    claim: >-
      CircleStretch's source rectangle is (SBMINX, 0) to (SBMAXX, 2r − 1).
    status: corrected
    correction: >-
      The disc has 2r + 1 rows and the loop reads source rows 0 to 2r, one row past the documented rectangle, for every r ≥ 1 (circle_stretch asks for 2r + 1 rows).
    tests:
      - tests/image/test_stretch.py::test_circle_stretch_matches_the_c_reference_model
    section: Errata
  - id: i-1-circle-small-radius
    page: "411-413"
    source: code
    claim: >-
      CircleStretch stretches onto a circle of any radius r.
    status: corrected
    correction: >-
      For r = 0 and r = 1 it never returns; a chord of one pixel (the only chord for r = 0, the top and bottom rows for r = 1) calls Stretch2Lines with dx = 0. For r ≥ 2 every chord has at least 3 pixels. Ours handles r = 0 and 1.
    tests:
      - tests/image/test_stretch.py::test_c_circle_stretch_never_returns_for_r_0_and_1_and_ours_does
    section: Errata
  - id: i-1-trapezium
    page: 7
    source: gem
    claim: >-
      The stretcher can wrap rectangular parts of bitmaps onto other shapes built from horizontal spans, such as the trapezium of a rotated, perspective-projected rectangle.
    status: confirmed
    tests:
      - tests/image/test_stretch.py::test_span_stretch_onto_a_trapezium_under_jit
    section: Stretching onto a circle
  - id: i-1-errata-prototypes
    page: "411-413"
    source: errata
    claim: >-
      The code for this gem needs ANSI prototypes and (int) casts inside abs() to compile cleanly.
    status: not-checkable
    why: >-
      A fix to compiling the C code; nothing numerical follows from it, and this book does not compile the C code.
    section: Errata
