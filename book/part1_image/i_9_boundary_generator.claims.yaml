chapter: I.9
title: A fast boundary generator for composited regions
pages: "39-42"
tests:
  - tests/image/test_scallops.py
benchmarks: [bench_scallops]
claims:
  - id: i-9-analytic-quadratic
    page: 40
    source: gem
    claim: The direct analytical method (intersecting each new circle with the arcs of the previous ones) takes time growing with the square of the number of circles.
    status: confirmed
    tests:
      - tests/image/test_scallops.py::test_pair_tests_grow_quadratically_and_raster_work_linearly
    section: Quadratic versus linear
  - id: i-9-raster-linear
    page: 40
    source: gem
    claim: Filling every region and eroding once takes the fill time of all regions plus one erosion pass, growing linearly with the total filled area (checked on the book's span fill by counting every byte it writes; this book's vectorised fill does O(n H W) work instead).
    status: confirmed
    tests:
      - tests/image/test_scallops.py::test_pair_tests_grow_quadratically_and_raster_work_linearly
    section: Quadratic versus linear
  - id: i-9-already-filled
    page: 40
    source: gem
    claim: Testing whether a pixel is already filled by another region usually takes longer than writing it again.
    status: not-checkable
    why: A statement about the cost of reading versus writing a 1992 frame buffer; a vectorised fill on today's hardware evaluates a predicate per pixel and never tests.
  - id: i-9-erosion-rule
    page: 41
    source: gem
    claim: A filled pixel is eroded only when all four of its edge neighbours are filled with the same value; erosion to the background leaves just the boundary pixels.
    status: confirmed
    tests:
      - tests/image/test_scallops.py::test_erosion_equals_scipy_and_skimage_exhaustively_on_tiny_frames
      - tests/image/test_scallops.py::test_erosion_of_random_composited_discs_matches_references
    section: Independent references
  - id: i-9-erode-to-colour
    page: 41
    source: gem
    claim: Eroding to a value other than the background leaves the outline in the fill value and refills the interior with the erosion value.
    status: confirmed
    tests:
      - tests/image/test_scallops.py::test_jit_vmap_and_dtypes
      - tests/image/test_scallops.py::test_book_input_reproduces_the_x_clipping_bug_and_ours_fixes_it
    section: The code
  - id: i-9-border
    page: 41
    source: gem
    claim: A one-pixel border holding the fill value leaves the envelope open where the frame clips it; a background border draws a closed envelope.
    status: confirmed
    tests:
      - tests/image/test_scallops.py::test_open_and_closed_borders_differ_only_on_the_frame_edge
    section: Open and closed borders
  - id: i-9-nearest-pixel
    page: 41
    source: gem
    claim: The raster technique is accurate only to the nearest pixel.
    status: confirmed
    tests:
      - tests/image/test_scallops.py::test_envelope_is_within_a_pixel_of_the_analytic_arcs_and_outside_the_other_discs
    section: Accurate to the nearest pixel
  - id: i-9-midpoint-fill
    page: 40
    source: gem
    claim: Circles are filled by calling raster_fill from the midpoint circle algorithm with second-order differences.
    status: confirmed
    tests:
      - tests/image/test_scallops.py::test_midpoint_fill_equals_the_model_of_fill_circle_exhaustively_for_r_up_to_64
    section: The midpoint fill
  - id: i-9-span-table
    page: 41
    source: gem
    claim: A table of span widths of one circle, with a diameter at least twice the frame's largest dimension to stay within the Nyquist interval, can be scaled for circles of any size.
    status: not-checkable
    why: A rule of thumb without a stated error bound; the chapter leaves its measurement to an exercise.
  - id: i-9-x-clipping
    page: 40
    source: code
    claim: raster_fill clips each span to the frame with xr = MAX(xc + x, XMIN) and xl = MIN(xc - x, XMAX).
    status: corrected
    correction: The clipping is inverted (it should be MIN(..., XMAX) and MAX(..., XMIN)) and clips nothing; spans leaving the frame wrap into the neighbouring rows of the flat frame. The book's own circle (5, 5, 6) writes column 63 of rows 2 to 6. fill_circles clips correctly.
    tests:
      - tests/image/test_scallops.py::test_book_input_reproduces_the_x_clipping_bug_and_ours_fixes_it
    section: Errata
  - id: i-9-erode-overflow
    page: 41
    source: code
    claim: erode keeps three raster buffers of 64 + 2 bytes with a one-pixel border around each frame row.
    status: corrected
    correction: Filling the bottom border writes 64 + 2 bytes from offset 1 of the 66-byte buffer, one byte past its end, on every call. erode_frame pads the frame instead.
    tests:
      - tests/image/test_scallops.py::test_erode_overflows_its_row_buffer_by_one_byte
      - tests/image/test_scallops.py::test_in_place_three_buffer_erosion_equals_the_vectorised_one
    section: Errata
  - id: i-9-val4-overflow
    page: 41
    source: code
    claim: erode compares the sum of the four neighbours with val4 = 4 * val_fill to decide whether all four equal the fill value.
    status: corrected
    correction: val4 is an unsigned char, so for fill values of 64 or more 4 * val_fill wraps and nothing erodes (a disc of radius 10 filled with 255 keeps all its 349 pixels); for 64, 128 and 192 val4 is 0, so a filled pixel with four background neighbours is erased instead (a one-pixel circle vanishes); and a sum equal to 4 * val_fill does not mean four equal neighbours when the frame holds other values. erode_frame compares each neighbour.
    tests:
      - tests/image/test_scallops.py::test_val4_wraps_for_fill_values_of_64_and_more
    section: Errata
