chapter: II.6
title: A generic pixel selection mechanism
pages: "77-79"
tests:
  - tests/numerical/test_pixelflip.py
benchmarks: []
claims:
  - id: ii-6-complement-near
    page: 77
    source: gem
    claim: "The ones complement F(p) = -1 - p is an involution, but mid-level pairs (127 and 128 on 8 bits) are nearly equal."
    status: confirmed
    tests:
      - tests/numerical/test_pixelflip.py::test_full_complement_maps_127_to_128_and_frac_fixed_points
      - tests/numerical/test_pixelflip.py::test_ciede2000_grey_ramp_xor_top_beats_complement
    section: The idea
  - id: ii-6-frac-fixed-point
    page: 77
    source: gem
    claim: "Newman and Sproull's F_c(p) = frac(c - p) fails the second criterion: the pixel c/2 maps onto itself."
    status: corrected
    correction: "True, and (c + 1)/2 is a second fixed point (c = 0.3 fixes 0.15 and 0.65): a mirror of the circle has two."
    tests:
      - tests/numerical/test_pixelflip.py::test_no_constant_serves_depths_1_to_8_with_a_quarter_and_newman_sproull_fixed_levels
      - tests/numerical/test_pixelflip.py::test_full_complement_maps_127_to_128_and_frac_fixed_points
    section: The idea
  - id: ii-6-top-bit-half
    page: 77
    source: gem
    claim: "Complementing only the uppermost bit swaps the interval's halves without mirroring, displacing every pixel by half the interval."
    status: confirmed
    tests:
      - tests/numerical/test_pixelflip.py::test_the_four_bit_failure_of_0x85_and_its_correction
      - tests/numerical/test_pixelflip.py::test_docstring_theorem_top_bit_is_necessary_not_sufficient
      - tests/numerical/test_pixelflip.py::test_full_complement_maps_127_to_128_and_frac_fixed_points
    section: The maths
  - id: ii-6-involution
    page: 77
    source: gem
    claim: "The xor reversal satisfies F(F(p)) = p and leaves no pixel unchanged."
    status: confirmed
    tests:
      - tests/numerical/test_pixelflip.py::test_involution_and_no_fixed_point_for_every_uint8_and_uint16_value
      - tests/numerical/test_pixelflip.py::test_uint32_random_and_packed_rgb_roundtrip
    section: The maths
  - id: ii-6-colour-map
    page: 78
    source: gem
    claim: "With a monotonic colour map the pair members are far apart in colour too, so the pairs stay visually distinct."
    status: confirmed
    tests:
      - tests/numerical/test_pixelflip.py::test_ciede2000_grey_ramp_xor_top_beats_complement
    section: How different do the pairs look?
  - id: ii-6-constants
    page: "78-79"
    source: gem
    claim: "The constants are 133 = hex 85, 8750469 = hex 858585 and 34181 = hex 8585."
    status: confirmed
    tests:
      - tests/numerical/test_pixelflip.py::test_printed_decimal_and_hex_constants_agree
    section: The gem's claims, checked
  - id: ii-6-0x85-depths
    page: 78
    source: gem
    claim: "x xor 0x85 complements the topmost bit of one-, four- or eight-bit pixels without knowledge of the precision."
    status: refuted
    correction: "0x85 holds bits 7, 2, 0: the top bits of 1-, 3- and 8-bit pixels. On 4-bit pixels it is p ^ 5, moving some pixels by only 3 of 15 levels; 0x89 (bits 7, 3, 0) does what the text says, and of all 255 byte constants it alone has the largest worst move over depths 1, 4 and 8 (7 of 15 levels at depth 4)."
    tests:
      - tests/numerical/test_pixelflip.py::test_top_bits_covered_printed_vs_corrected
      - tests/numerical/test_pixelflip.py::test_the_four_bit_failure_of_0x85_and_its_correction
    section: Errata
  - id: ii-6-extra-bits
    page: 78
    source: gem
    claim: "On a higher-precision pixel the constant also complements low bits, which are sufficiently removed to be of little consequence."
    status: confirmed
    tests:
      - tests/numerical/test_pixelflip.py::test_min_displacement_closed_form_is_exhaustive_for_depths_1_to_16
    section: The gem's claims, checked
  - id: ii-6-bit-12
    page: 78
    source: gem
    claim: "Three copies of hex 85 also introduce a toggle at bit 12, useful for extended monochrome precision."
    status: refuted
    correction: "0x858585 sets bits 0, 2, 7, 8, 10, 15, 16, 18, 23 (none is the top bit of a 12-bit pixel, and bit 12 counted from 0 is in neither triple); on a 12-bit pixel 0x858585 moves some pixels by only 635 of 4095 levels. 0x898989 has the twelfth bit (bit 11 counted from 0) and moves every 12-bit pixel by at least 1655."
    tests:
      - tests/numerical/test_pixelflip.py::test_top_bits_covered_printed_vs_corrected
      - tests/numerical/test_pixelflip.py::test_the_four_bit_failure_of_0x85_and_its_correction
    section: Errata
  - id: ii-6-subcubes
    page: 78
    source: gem
    claim: "pixelflip swaps the eight subcubes of the colour cube about mid-grey, each keeping its orientation; xor -1 adds a central inversion with a stationary point at mid-grey."
    status: confirmed
    tests:
      - tests/numerical/test_pixelflip.py::test_pixelflip2_colour_pairs_on_the_cube_corners
      - tests/numerical/test_pixelflip.py::test_full_complement_maps_127_to_128_and_frac_fixed_points
    section: The code
  - id: ii-6-pixelflip2-pairs
    page: 79
    source: gem
    claim: "pixelflip2 (hex 8585) leaves blue alone and turns the subcubes a half-turn about the blue axis, pairing red-green, blue-white, cyan-magenta and yellow-black."
    status: confirmed
    tests:
      - tests/numerical/test_pixelflip.py::test_pixelflip2_colour_pairs_on_the_cube_corners
      - tests/numerical/test_pixelflip.py::test_uint32_random_and_packed_rgb_roundtrip
    section: The code
  - id: ii-6-16-bit-covered
    page: 79
    source: gem
    claim: "With hex 8585 all monochrome and lookup cases (precision at most 16 bits) are covered implicitly."
    status: corrected
    correction: "0x8585 toggles the top bits of 1-, 3-, 8-, 9-, 11- and 16-bit pixels only; 4-bit and 12-bit pixels are not served (0x8989 serves 1, 4, 8, 9, 12, 16)."
    tests:
      - tests/numerical/test_pixelflip.py::test_top_bits_covered_printed_vs_corrected
    section: The gem's claims, checked
