chapter: I.8
title: 2½-D depth-of-field simulation for computer animation
pages: "36-38"
tests:
  - tests/image/test_dof.py
benchmarks: [bench_dof]
claims:
  - id: i-8-layers-composite
    page: 37
    source: gem
    claim: The scene is stratified into non-intersecting groups rendered separately with an opacity mask and recombined by compositing; the method is independent of the hidden-surface technique (unblurred layers composited give the ordinary picture).
    status: confirmed
    tests:
      - tests/image/test_dof.py::test_sharp_layers_give_the_z_buffered_picture_bit_for_bit
      - tests/image/test_dof.py::test_over_is_associative_with_identity_and_limits
    section: The code
  - id: i-8-vignetting
    page: 37
    source: gem
    claim: Filtering that does not compensate for the unknown area outside the image causes vignetting; recalculating the filter weights wherever the mask is clipped by the border avoids it.
    status: confirmed
    tests:
      - tests/image/test_dof.py::test_renormalised_blur_keeps_constants_and_zero_padding_vignettes
      - tests/image/test_dof.py::test_sampled_gaussian_is_scipys_and_its_gradient_vanishes_at_zero
      - tests/image/test_dof.py::test_2d_kernels_match_scipy_convolve_and_brute_force
    section: The gem's claims, checked
  - id: i-8-exponential-filter
    page: 37
    source: gem
    claim: The blur uses a convolution mask similar to an exponential low-pass filter, at a level chosen freely, unrelated to the focal length of a simulated lens.
    status: not-checkable
    why: A design choice with no parameters given. The chapter provides the gem's radial exponential kernel and, as a physical choice, a Gaussian with the second moment of the thin lens's blur disc (both tested against scipy.ndimage).
  - id: i-8-matte-antialiasing
    page: 37
    source: gem
    claim: The opacity mask lets the foreground be matted onto the background without aliasing artefacts.
    status: confirmed
    tests:
      - tests/image/test_dof.py::test_alpha_matte_is_antialiased_a_binary_matte_is_not
      - tests/image/test_dof.py::test_premultiplied_blur_keeps_edges_straight_blur_darkens
    section: The gem's claims, checked
  - id: i-8-sharp-over-blurred
    page: 37
    source: gem
    claim: The impression of focus comes from unfiltered (in-focus) foreground objects matted on top of a blurred background.
    status: confirmed
    tests:
      - tests/image/test_dof.py::test_layered_blur_has_no_halo_but_the_single_image_gather_does
    section: The gem's claims, checked
  - id: i-8-restricted-visibility
    page: 37
    source: gem
    claim: The method does not integrate shading with depth of field but combines surface visibility with depth of field in a restricted way (a blurred foreground reveals the separately rendered layer behind it).
    status: confirmed
    tests:
      - tests/image/test_dof.py::test_blurred_foreground_reveals_the_layer_behind
    section: The gem's claims, checked
  - id: i-8-reversed-schedule
    page: 37
    source: gem
    claim: The foreground's blur is interpolated from small to the maximum over the frames and the background uses the same values in reverse order; the middle frame (Plate 3) has both layers blurred.
    status: confirmed
    tests:
      - tests/image/test_dof.py::test_schedule_is_reversed_and_the_middle_frame_blurs_both
    section: The gem's claims, checked
  - id: i-8-schedule-is-focal-plane
    page: 37
    source: gem
    claim: Pulling focus amounts to translating the focal plane from the foreground to the background over the frames; without a lens model the reversed blur schedule stands in for it.
    status: confirmed
    tests:
      - tests/image/test_dof.py::test_thin_lens_schedule_is_reversed_in_dioptres_not_in_distance
    section: The gem's claims, checked
  - id: i-8-related-work-citation
    page: 36
    source: gem
    claim: Previous depth-of-field simulation used a pinhole camera model (Potmesil and Chakravarty, 1982).
    status: not-checkable
    why: A bibliographic remark, and a fair one. Potmesil and Chakravarty render with a pinhole camera and then blur the picture with a lens-and-aperture model (SIGGRAPH '81; the journal version, which the gem cites, is 1982); the chapter's one-image gather blur is that kind of post-process.
  - id: i-8-text-slips
    page: 38
    source: gem
    claim: '"James Alvo", "animation firms", "changeof-focus".'
    status: not-checkable
    why: Misprints or scanning damage in the text we work from (James Arvo; animation films; change-of-focus); nothing to compute.
