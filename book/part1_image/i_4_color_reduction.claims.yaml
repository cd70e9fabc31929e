chapter: I.4
title: A simple color reduction filter
pages: "20-22"
tests:
  - tests/image/test_colorreduce.py
benchmarks: [bench_colorreduce]
claims:
  - id: i-4-mask-32-levels
    page: 20
    source: gem
    claim: Masking off the three least significant bits of each component leaves 32 of the 256 levels (15-bit colour), and smooth shading then shows colour stepping.
    status: confirmed
    tests:
      - tests/image/test_colorreduce.py::test_book_rule_leaves_values_from_248_unmasked_and_masks_the_rest
      - tests/image/test_colorreduce.py::test_local_means_on_a_ramp_rank_the_methods
    section: Comparing the methods
  - id: i-4-local-average
    page: 21
    source: gem
    claim: The variance is weighted so that the average of any local region of the filtered image is very close to the original 24-bit colour.
    status: refuted
    correction: The rule as printed and coded bumps by 8 with probability $(9-p)/9$ ($p = v \bmod 8$), so $E[\text{out} \mid v] - v = 8 - 17p/9$, a sawtooth from $+8$ to $-5.2$ in every band, $+1.39$ levels on average ($+8, 6.11, 4.22, 2.33, 0.44, -1.45, -3.34, -5.23$ exactly over the 1024 table levels). Bumping with probability $p/8$ (a random integer 0..7, bump if $q < p$) keeps the averages exactly.
    tests:
      - tests/image/test_colorreduce.py::test_book_rule_expectation_is_the_sawtooth_in_exact_rationals
      - tests/image/test_colorreduce.py::test_expected_output_equals_an_exhaustive_sweep_of_the_jitter_tables
      - tests/image/test_colorreduce.py::test_expected_output_with_the_gems_1024_tables_by_exhaustive_sweep
      - tests/image/test_colorreduce.py::test_monte_carlo_unbiased_rule_keeps_local_means_and_the_book_rule_does_not
      - tests/image/test_colorreduce.py::test_unbiased_rule_expectation_is_the_input_for_every_level_and_noise
    section: The gem's claims, checked
  - id: i-4-stepping-eliminated
    page: "20, 22"
    source: gem
    claim: The filter eliminates visible colour stepping, at the price of a slightly grainy image.
    status: corrected
    correction: The flat bands of truncation become grain, but the local mean still steps with the 8-level period, with a larger amplitude than truncation's (banding of the blurred error about twice truncation's on a smooth gradient). The unbiased variant, ordered dithering and Floyd–Steinberg remove it.
    tests:
      - tests/image/test_colorreduce.py::test_local_means_on_a_ramp_rank_the_methods
    section: Comparing the methods
  - id: i-4-nearest-level
    page: 21
    source: gem
    claim: A random number from 0 to 8 is compared with the remainder and the component is raised by 8 when the remainder is at most the number, which weights it toward the nearest level.
    status: corrected
    correction: The comparison has nine outcomes for eight remainders and favours the level below for every remainder above 4 (remainder 7, one level under the next band, is raised with probability 2/9 only); it is the source of the bias.
    tests:
      - tests/image/test_colorreduce.py::test_book_rule_expectation_is_the_sawtooth_in_exact_rationals
      - tests/image/test_colorreduce.py::test_book_rule_matches_the_reference_model_for_every_noise_level_and_an_offset
    section: Errata
  - id: i-4-fifteen-bits
    page: "20, 22"
    source: code
    claim: The filtered image has 15 significant bits per pixel (the lower three bits of each component are masked off).
    status: corrected
    correction: For noise levels 1..8 rgbvary.c leaves components 248..255 untouched, so 249..255 keep their low bits; only at noise level 0 is everything masked. The module's unbiased rule caps at 248 and always outputs multiples of 8.
    tests:
      - tests/image/test_colorreduce.py::test_book_rule_leaves_values_from_248_unmasked_and_masks_the_rest
      - tests/image/test_colorreduce.py::test_book_rule_is_bit_exact_with_the_compiled_c_code
    section: Errata
  - id: i-4-noise-zero-mean
    page: 21
    source: code
    claim: The added noise, 8((int)(u·2n + 0.5) − n) with u from the jitter table, varies the component around its value (zero mean).
    status: corrected
    correction: On the table's 1024 levels u = j/1024 the rounding is exactly symmetric only for noise levels 1, 2, 4, 8; for 3, 5, 6, 7 the mean step is −1/64, −1/32, −1/32, −3/64 of a level. The module's unbiased rule mirrors the rounding about u = 1/2, which makes it exactly zero.
    tests:
      - tests/image/test_colorreduce.py::test_book_rule_noise_is_zero_mean_only_for_some_levels
      - tests/image/test_colorreduce.py::test_unbiased_rule_expectation_is_the_input_for_every_level_and_noise
    section: The maths
  - id: i-4-noise-range-check
    page: 21
    source: code
    claim: The noise is added only when the result stays within 0..255.
    status: corrected
    correction: The one-sided rejection near the ends biases dark and bright levels further; flat black (v = 0) becomes 10 on average at noise level 2 (the bump alone makes it 8). The unbiased rule accepts a noise step only when its mirror image would also be accepted.
    tests:
      - tests/image/test_colorreduce.py::test_book_rule_expectation_is_the_sawtooth_in_exact_rationals
    section: Errata
  - id: i-4-same-perturbation
    page: 21
    source: gem
    claim: The jitter tables vary a pixel at a given (x, y) always by the same amount, so animations do not show a snowy effect.
    status: confirmed
    tests:
      - tests/image/test_colorreduce.py::test_jitter_is_keyed_to_the_position_so_tiles_and_frames_agree
    section: The gem's claims, checked
  - id: i-4-c-code
    page: "21-22"
    source: code
    claim: rgbvary(rgb, noise_level, x, y) with jitter_init's tables (filled by the C library's rand()).
    status: confirmed
    tests:
      - tests/image/test_colorreduce.py::test_book_rule_is_bit_exact_with_the_compiled_c_code
      - tests/image/test_colorreduce.py::test_glibc_rand_model_gives_the_known_first_values
      - tests/image/test_colorreduce.py::test_glibc_rand_takes_the_seed_as_an_unsigned_int
      - tests/image/test_colorreduce.py::test_book_rule_matches_the_reference_model_for_every_noise_level_and_an_offset
    section: The code
  - id: i-4-noise-level-2
    page: 21
    source: gem
    claim: Noise levels range from 0 (none) to 8; a noise level of 2 has worked well in practice.
    status: not-checkable
    why: A judgement of taste. Measured instead (section "The gem's claims, checked"), more noise adds grain and lowers SSIM without changing the gem's bias; the unbiased rule has its lowest banding without noise.
    tests:
      - tests/image/test_colorreduce.py::test_local_means_on_a_ramp_rank_the_methods
    section: The gem's claims, checked
  - id: i-4-plate-colours
    page: 20
    source: gem
    claim: Plate 1 is a 24-bit image with 2215 different colours; Plates 2 and 3 show it quantised to 256 colours without and with the filter.
    status: not-checkable
    why: The colour plates are not in the text this book works from.
  - id: i-4-errata-jittery
    page: 430
    source: errata
    claim: In the listing, the jittery macro must index the urany table (not uranx).
    status: not-checkable
    why: The printed listing is not in our text. The public rgbvary.c already reads urany, and so does gems.image.colorreduce.jitter; our outputs match the compiled code.
