# Table of contents. One file per gem, grouped by the book's seven parts.
format: jb-book
root: book/preface
parts:
  - caption: Front matter
    chapters:
      - file: book/conventions
      - file: book/instructors
  - caption: "Part I: Image processing"
    chapters:
      - file: book/part1_image/index
        sections:
          - file: book/part1_image/i_1_bitmap_stretching
          - file: book/part1_image/i_2_filtered_rescaling
          - file: book/part1_image/i_3_bitmap_scaling
          - file: book/part1_image/i_4_color_reduction
          - file: book/part1_image/i_5_compact_isocontours
          - file: book/part1_image/i_6_isovalue_contours
          - file: book/part1_image/i_7_bitmap_compositing
          - file: book/part1_image/i_8_depth_of_field
          - file: book/part1_image/i_9_boundary_generator
  - caption: "Part II: Numerical and programming techniques"
    chapters:
      - file: book/part2_numerical/index
        sections:
          - file: book/part2_numerical/ii_1_fast_square_root
          - file: book/part2_numerical/ii_2_memory_allocator
          - file: book/part2_numerical/ii_3_rolling_ball
          - file: book/part2_numerical/ii_4_interval_arithmetic
          - file: book/part2_numerical/ii_5_cyclic_sequences
          - file: book/part2_numerical/ii_6_pixel_selection
          - file: book/part2_numerical/ii_7_nonuniform_warping
          - file: book/part2_numerical/ii_8_cross_product_nd
          - file: book/part2_numerical/ii_9_face_connected_lines
  - caption: "Part III: Modeling and transformations"
    chapters:
      - file: book/part3_modeling/index
        sections:
          - file: book/part3_modeling/iii_1_quaternion_spins
          - file: book/part3_modeling/iii_2_projective_decomposition
          - file: book/part3_modeling/iii_3_affine_decomposition
          - file: book/part3_modeling/iii_4_arvo_random_rotations
          - file: book/part3_modeling/iii_5_keyframing
          - file: book/part3_modeling/iii_6_uniform_random_rotations
          - file: book/part3_modeling/iii_7_bezier_interpolation
          - file: book/part3_modeling/iii_8_superquadrics
          - file: book/part3_modeling/superquadric_fitting
  - caption: Back matter
    chapters:
      - file: book/claims
      - file: book/bibliography
