chapter: I.3
title: Optimization of bitmap scaling operations
pages: "17-19"
tests:
  - tests/image/test_bitscale.py
  - tests/image/test_bitpack.py
benchmarks: [bench_bitscale]
claims:
  - id: i-3-scale-factors
    page: 17
    source: gem
    claim: Reductions in eighths give the scale factors 7/8 = 87.5 %, 6/8 = 75 %, 5/8 = 62.5 %, 4/8 = 50 %, 3/8 = 37.5 % and 2/8 = 25 %.
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_table_sizes_of_the_text
    section: The gem's claims, checked
  - id: i-3-table-accumulator
    page: 17
    source: gem
    claim: Each source byte indexes a table giving its k reduced bits, which are shifted into an accumulator; whenever it holds at least 8 bits the leftmost 8 are written as an output byte.
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_scan_accumulator_equals_the_vectorised_path_with_the_flush
      - tests/image/test_bitscale.py::test_scan_accumulator_for_the_16_bit_table
      - tests/image/test_bitscale.py::test_subsampling_equals_numpy_indexing_and_rows_are_the_gems
    section: The code
  - id: i-3-flush
    page: 17
    source: gem
    claim: The bits remaining in the accumulator at the end of a scanline are shifted into position and flushed out.
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_scan_accumulator_equals_the_vectorised_path_with_the_flush
      - tests/image/test_bitscale.py::test_c_model_agrees_where_the_c_code_is_right_and_loses_the_tails
    section: The gem's claims, checked
  - id: i-3-skip-rows
    page: 17
    source: gem
    claim: Whole scanlines are skipped by the scale factor, e.g. 5 of every 8 processed at 5/8; bitmap.c keeps rows y mod 4 in {0, 1, 3} (6/8), y mod 8 in {1, 4, 7} (3/8) and y mod 16 in {1, 3, 5, 8, 10, 12, 14} (7/16).
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_subsampling_equals_numpy_indexing_and_rows_are_the_gems
    section: The gem's claims, checked
  - id: i-3-inversion-free
    page: 18
    source: gem
    claim: Inverting the bits stored in the table gives photometric inversion for free during rescaling.
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_inversion_is_free_and_commutes_with_scaling
    section: The code
  - id: i-3-zeros-typo
    page: 18
    source: gem
    claim: With the inverted table, "0000000b" maps to 11111b instead of 00000b.
    status: corrected
    correction: The byte is 00000000b (eight zeros; the text prints seven), and the five output bits belong to the 5/8 table, whose inverted entry 0 is 11111b.
    tests:
      - tests/image/test_bitscale.py::test_inversion_is_free_and_commutes_with_scaling
    section: Errata
  - id: i-3-filter-better
    page: 18
    source: gem
    claim: A table that simulates filtering or weighted averaging within the byte (Fig. 1b) is better than direct subsampling (Fig. 1a).
    status: corrected
    correction: "Only in part. On a rendered fax page at 3/8 the gem's filtered table breaks fewer strokes (fewer glyph pieces, more 2-pixel lines kept), but its pixel error against an area-averaged reduction is no smaller, it darkens the page (ties go to black), and it erases every 1-pixel vertical line, where subsampling keeps 3 of the 8 offsets."
    tests:
      - tests/image/test_bitscale.py::test_filtered_table_breaks_fewer_strokes_but_darkens_and_erases_1px_lines
    section: The gem's claims, checked
  - id: i-3-mirror-rotate
    page: 18
    source: gem
    claim: Reversing the order of the bits in the table, with a different storage order, flips the image left to right or rotates it by 180 degrees.
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_reversed_table_read_right_to_left_mirrors_the_reduction
      - tests/image/test_bitscale.py::test_rotate180_is_numpy_rot90_twice_and_the_c_loses_the_tail
      - tests/image/test_bitpack.py::test_mirror_rows_keeps_the_tail
    section: The code
  - id: i-3-table-memory
    page: 18
    source: gem
    claim: A 16-bit table takes 128Kb of memory rather than the 256 bytes of the 8-bit table.
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_table_sizes_of_the_text
    section: The gem's claims, checked
  - id: i-3-sixteenths
    page: 18
    source: gem
    claim: A 16-bit table allows scale factors in sixteenths (the code's 7/16).
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_scan_accumulator_for_the_16_bit_table
      - tests/image/test_bitscale.py::test_c_model_agrees_where_the_c_code_is_right_and_loses_the_tails
    section: The code
  - id: i-3-code-tables
    page: "425-428"
    source: code
    claim: "The tables of bitmap.c: redux_6_of_8 keeps pixels 0, 2, 3, 4, 6, 7 of a byte; redux_3_of_8 is the weighted majority (2,3,2,1), (1,2,2,1), (1,2,2,3) of overlapping pixel groups; redux_7_of_16 copies pixels 1, 3, 5, 10, 12 and ORs the pairs (7, 8), (14, 15); bit_reverse_byte reverses a byte."
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_gem_tables_are_bit_exact_with_bitmap_c
      - tests/image/test_bitscale.py::test_gem_tables_follow_their_rules_in_the_c_bit_numbering
      - tests/image/test_bitscale.py::test_make_lut_against_a_brute_force_rational_reference
    section: The code
  - id: i-3-code-tail
    page: "425-427"
    source: code
    claim: The scale_bitmap routines flush the bits left at the end of each scanline, as the text describes.
    status: corrected
    correction: "bitmap.c never flushes: the bit count restarts at every row and the leftover bits are dropped (6 bits a row at 6/8 and 3 at 3/8 for a 200-pixel row), and only xsize/8 whole bytes are read, so a partial last byte is ignored. gems.image.bitscale keeps both."
    tests:
      - tests/image/test_bitscale.py::test_c_model_agrees_where_the_c_code_is_right_and_loses_the_tails
    section: Errata
  - id: i-3-code-cast
    page: 427
    source: code
    claim: scale_bitmap_7_of_16 writes each 16-bit output word as *dp++ = bitbuf >> (bits - 16), keeping the 16 bits below the top of the accumulator.
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_c_model_agrees_where_the_c_code_is_right_and_loses_the_tails
      - tests/image/test_bitscale.py::test_c_model_7_of_16_cast_precedence_and_byte_order
    section: Errata
  - id: i-3-code-endian
    page: 427
    source: code
    claim: scale_bitmap_7_of_16 reads the rows as unsigned short words with the leftmost pixel in bit 15.
    status: corrected
    correction: That holds only on a big-endian machine; on a little-endian one the bytes of every word are swapped on input and on output and the reduction is wrong. Assemble the 16-bit units from two bytes explicitly.
    tests:
      - tests/image/test_bitscale.py::test_c_model_7_of_16_cast_precedence_and_byte_order
    section: Errata
  - id: i-3-code-rotate
    page: 428
    source: code
    claim: rotate_bitmap_180 rotates a bitmap by 180 degrees (rows bottom-up, bytes right to left through bit_reverse_byte).
    status: corrected
    correction: Right for widths that are multiples of 8; otherwise the partial last byte is skipped and the mirrored rows start at the wrong bit. Shift out the padding after reversing (gems.image.bitscale.rotate180).
    tests:
      - tests/image/test_bitscale.py::test_rotate180_is_numpy_rot90_twice_and_the_c_loses_the_tail
    section: Errata
  - id: i-3-errata-bitbuf
    page: "425-427"
    source: errata
    claim: bitbuf is used before being set in the three scale_bitmap routines; initialise it to 0 before use.
    status: confirmed
    tests:
      - tests/image/test_bitscale.py::test_c_model_agrees_where_the_c_code_is_right_and_loses_the_tails
    section: Errata
