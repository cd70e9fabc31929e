chapter: I.7
title: Compositing black-and-white bitmaps
pages: "34-35"
tests:
  - tests/image/test_bitcomp.py
benchmarks: []
claims:
  - id: i-7-encoding
    page: 34
    source: gem
    claim: Two bits per pixel (alpha, beta) encode black (1, 0), white (1, 1) and transparent (0, 0), with (0, 1) undefined.
    status: confirmed
    tests:
      - tests/image/test_bitcomp.py::test_encode_decode_round_trip_and_validity
    section: The idea
  - id: i-7-white-ocr
    page: 34
    source: gem
    claim: The encoding table gives white as "1 I".
    status: corrected
    correction: It is 1 1, the only reading consistent with beta <= alpha and with the formulas of Table 1. Probably damage in the text we work from.
    tests:
      - tests/image/test_bitcomp.py::test_encode_decode_round_trip_and_validity
      - tests/image/test_bitcomp.py::test_twelve_operators_equal_premultiplied_porter_duff_exhaustively
    section: Errata
  - id: i-7-porter-duff
    page: 34
    source: gem
    claim: The table is the full-colour compositing algebra of Porter and Duff (1984) simplified to a two-bit domain, with Boolean formulas for R_alpha and R_beta.
    status: confirmed
    tests:
      - tests/image/test_bitcomp.py::test_twelve_operators_equal_premultiplied_porter_duff_exhaustively
    section: The code
  - id: i-7-table-1
    page: 35
    source: gem
    claim: "Table 1: clear (0, 0); P (Pa, Pb); Q (Qa, Qb); P over Q (Pa + Qa, Pb + ~Pa Qb); P in Q (Pa Qa, Qa Pb); P out Q (Pa ~Qa, ~Qa Pb); P atop Q (Qa, Qa Pb + ~Pa Qb); P xor Q (Pa ^ Qa, ~Qa Pb + ~Pa Qb)."
    status: confirmed
    tests:
      - tests/image/test_bitcomp.py::test_table_1_formulas_as_printed
      - tests/image/test_bitcomp.py::test_twelve_operators_equal_premultiplied_porter_duff_exhaustively
    section: The gem's claims, checked
  - id: i-7-descriptions
    page: 35
    source: gem
    claim: P atop Q is (P in Q) u (Q out P) and P xor Q is (P out Q) u (Q out P); in and out let Q's alpha act as a matte for P.
    status: confirmed
    tests:
      - tests/image/test_bitcomp.py::test_table_1_formulas_as_printed
      - tests/image/test_bitcomp.py::test_algebra_on_random_bitmaps
    section: The gem's claims, checked
  - id: i-7-whole-bitmap
    page: 34
    source: gem
    claim: The Boolean operations can be executed for an entire bitmap at once with a sequence of standard bitblt operations.
    status: confirmed
    tests:
      - tests/image/test_bitcomp.py::test_packed_words_equal_the_pixelwise_result
      - tests/image/test_bitcomp.py::test_every_program_computes_its_operator_and_none_is_longer_than_needed
    section: The code
  - id: i-7-bitblt-count
    page: 34
    source: gem
    claim: The total number of bitblts required ranges from two to four, depending on the operation.
    status: confirmed
    tests:
      - tests/image/test_bitcomp.py::test_every_program_computes_its_operator_and_none_is_longer_than_needed
      - tests/image/test_bitcomp.py::test_with_eight_transfer_modes_p_out_q_needs_four_blts
      - tests/image/test_bitcomp.py::test_without_beta_le_alpha_three_blts_no_longer_suffice_for_atop_and_xor
    section: The gem's claims, checked
  - id: i-7-mirrored-operators
    page: 35
    source: gem
    claim: Table 1 lists eight operations (clear, P, Q, over, in, out, atop, xor); Porter and Duff's other four (Q over P, Q in P, Q out P, Q atop P) are the same formulas with P and Q exchanged.
    status: confirmed
    tests:
      - tests/image/test_bitcomp.py::test_algebra_on_random_bitmaps
    section: Errata
  - id: i-7-figure-column
    page: 35
    source: gem
    claim: The figures in the table depict the effect of each operation on two sample bitmaps, grey marking transparency.
    status: not-checkable
    why: The Figure column of Table 1 is lost in the text we work from (garbled glyphs); the chapter recreates it with its own P and Q.
  - id: i-7-uses
    page: 35
    source: gem
    claim: Over is ideal for drawing cursors; in tiles a building with a brick texture; atop paints texture onto an existing bitmap incrementally.
    status: not-checkable
    why: Recommendations of use; the operator properties behind them (over keeps P where it is opaque, in/out matte P by Q, atop keeps Q's coverage) are checked under the Table 1 claims.
