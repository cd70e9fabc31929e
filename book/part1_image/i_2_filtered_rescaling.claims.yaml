chapter: I.2
title: General filtered image rescaling
pages: "8-16"
tests:
  - tests/image/test_resample.py
benchmarks: [bench_resample]
extra_pages: []
claims:
  - id: i-2-two-pass-cost
    page: 8
    source: gem
    claim: Two separable passes cost O(W H (filter_width + filter_height)) against O(W H filter_width filter_height) for direct 2-D filtering.
    status: confirmed
    tests:
      - tests/image/test_resample.py::test_two_pass_cost_is_sum_not_product
      - tests/image/test_resample.py::test_separable_passes_equal_the_matrix_product_and_are_linear
    section: The gem's claims, checked
  - id: i-2-hermite-unit-volume
    page: 9
    source: gem
    claim: The default cubic 2|x|^3 - 3|x|^2 + 1 on [-1, 1] covers a unit volume at each sample when applied separably.
    status: confirmed
    tests:
      - tests/image/test_resample.py::test_unit_area_partition_of_unity_and_lanczos_exception
    section: The gem's claims, checked
  - id: i-2-minify-divide
    page: 10
    source: gem
    claim: When shrinking, stretching the filter by the reduction factor makes the sums proportionally greater, and dividing by the same factor compensates.
    status: corrected
    correction: Dividing by the factor compensates only on average. The unnormalised per-pixel gain ripples with period one source pixel (box 0.7 to 1.4, triangle about 0.91 to 1.12, B-spline 0.9960 to 1.0045 on the output grid, 0.9955 to 1.0045 over all centres, at s = 0.7) and is exact when 1/s is an integer for every filter that is a partition of unity (all of the gem's but Lanczos3). Dividing each list by its sum removes the ripple.
    tests:
      - tests/image/test_resample.py::test_dc_ripple_of_unnormalised_minification
      - tests/image/test_resample.py::test_gem_grid_is_jax_translation_half_one_minus_s
    section: The gem's claims, checked
  - id: i-2-printed-bounds
    page: 10
    source: gem
    claim: The contributors run from floor(center - width) to ceiling(center + width).
    status: confirmed
    tests:
      - tests/image/test_resample.py::test_book_bounds_add_only_zero_weight_taps
    section: The gem's claims, checked
  - id: i-2-missing-pseudocode
    page: 10
    source: gem
    claim: Pseudo-code follows that applies the precalculated contributions to scale a single destination row.
    status: corrected
    correction: The second pseudo-code block is missing from the text; it is the weighted sum dst[i] = sum_k w[i,k] src[idx[i,k]] over each list, applied to every row into an intermediate image and then to every column (as filter.c's zoom does).
    tests:
      - tests/image/test_resample.py::test_gem_convention_matches_filter_c
    section: Errata
  - id: i-2-box-replication
    page: 16
    source: gem
    claim: The box filter is equivalent to direct replication of pixel values.
    status: corrected
    correction: With the gem's grid (centre i/s) the blocks are shifted by half a block, so the first source pixel gets (s + 1)/2 copies at an odd integer factor s; with half-pixel centres the box replicates exactly.
    tests:
      - tests/image/test_resample.py::test_box_magnification_is_replication_shifted_by_half_a_block
    section: The gem's claims, checked
  - id: i-2-box-convolutions
    page: 16
    source: gem
    claim: The triangle and the cubic B-spline are the box convolved with itself once and three times.
    status: confirmed
    tests:
      - tests/image/test_resample.py::test_triangle_bell_bspline_are_repeated_box_convolutions
    section: The gem's claims, checked
  - id: i-2-lanczos3
    page: 16
    source: gem
    claim: Lanczos3 is a sinc function damped to zero outside -3..3, and rings.
    status: confirmed
    tests:
      - tests/image/test_resample.py::test_unit_area_partition_of_unity_and_lanczos_exception
      - tests/image/test_resample.py::test_quantization_modes_differ_as_documented
    section: The code
  - id: i-2-mitchell-compromise
    page: 16
    source: gem
    claim: The Mitchell filter with B = C = 1/3 is a good compromise between ringing and blurring.
    status: not-checkable
    why: A judgement of appearance. For one measurable task (the error of a shrink-and-enlarge round trip) the optimum found by gradient descent lies elsewhere, at B = -0.16, C = 0.76 (rounded).
    tests:
      - tests/image/test_resample.py::test_mitchell_parameters_can_be_fitted_by_gradient
    section: Fitting B and C with gradients
  - id: i-2-code-reproduced
    page: "8-16"
    source: code
    claim: filter.c's zoom (centre i/s, taps ceil(c - width) to floor(c + width), unnormalised weights, mirror boundary, rows then columns, each pass stored through (Pixel)CLAMP) gives the fzoom output, e.g. row 0 = 0 21 42 64 85 106 128 149 170 192 213 224 for fzoom -x 12 -y 4 -f t on an 8 x 4 ramp.
    status: confirmed
    tests:
      - tests/image/test_resample.py::test_fzoom_golden_row
      - tests/image/test_resample.py::test_gem_convention_matches_filter_c
      - tests/image/test_resample.py::test_float32_matches_filter_c_to_1e6_on_unit_range_data
      - tests/image/test_resample.py::test_contributions_equal_the_c_lists
      - tests/image/test_resample.py::test_quantized_passes_match_filter_c_and_filter_rcg
    section: The code
  - id: i-2-code-mirror
    page: "8-16"
    source: code
    claim: Source indices outside the row are mirrored with n = -j for j < 0 and n = 2 size - 1 - j for j >= size.
    status: corrected
    correction: One reflection is not enough when the filter reaches more than an image width outside (support larger than the image); filter.c then reads outside its row buffer. Repeating the reflections (period 2 size - 1) gives the same pixel wherever the C's index is valid and a defined one elsewhere.
    tests:
      - tests/image/test_resample.py::test_mirror_fix_for_support_larger_than_the_image
    section: Errata
  - id: i-2-code-allocation
    page: "8-16"
    source: code
    claim: Each contributor list has room for (int)(2 width + 1) entries.
    status: refuted
    correction: Rounding in center +- width can give one tap more than allocated (186 pixels to 4 with the default filter needs 94 entries and gets 93), a heap overflow. The lists here are sized from the actual tap count.
    tests:
      - tests/image/test_resample.py::test_c_allocates_too_few_contributors_sometimes
    section: Errata
  - id: i-2-code-truncation
    page: "8-16"
    source: code
    claim: Each pass stores its result through (Pixel)CLAMP(value, 0, 255).
    status: corrected
    correction: The cast truncates toward zero, after each of the two passes, which darkens the image by about half a grey level per pass; filter_rcg.c (Gardener, 1999) rounds and keeps constant regions exact. Both are reproduced (quantize="truncate" / "round"); the default keeps floats.
    tests:
      - tests/image/test_resample.py::test_quantization_modes_differ_as_documented
      - tests/image/test_resample.py::test_quantized_passes_match_filter_c_and_filter_rcg
    section: Errata
  - id: i-2-errata-free-loop
    page: 422
    source: errata
    claim: In the listing, the loop that frees the vertical filter weights should run to dst->ysize, not tmp->xsize.
    status: not-checkable
    why: Our source has no printed listing; the distributed filter.c already frees dst->ysize lists, and memory management has no counterpart in JAX.
    section: Errata
