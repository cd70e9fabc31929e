# Jupyter Book 1.x configuration (Sphinx underneath). Build with `make book`.
title: "Graphics Gems III, re-derived in JAX"
author: "The Graphics Gems III in JAX authors"
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns:
  - _build
  - .venv
  - "**/.ipynb_checkpoints"
  - README.md
  - CONTRIBUTING.md
  - tests
  - benchmarks
  - gems
  - requirements
  - booktools
  - coursework
  - "**/*.claims.yaml"

execute:
  # Notebooks are committed executed; nbval (make test) proves the stored outputs reproduce.
  execute_notebooks: "off"

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution

bibtex_bibfiles:
  - references.bib

sphinx:
  extra_extensions:
    - sphinx_exercise
    - booktools.sphinx_ext       # exercises numbered by chapter ("Exercise III.6.2")
    - sphinx-mathjax-offline     # MathJax 3 bundled into _static: equations render with no network
  # merge `config` into Jupyter Book's Sphinx settings instead of replacing them key by key, so that the theme
  # options below add to those made from `repository` and `launch_buttons`
  recursive_update: true
  config:
    html_theme_options:
      use_download_button: true  # .ipynb / .md / .pdf download on every page
    bibtex_reference_style: author_year
    bibtex_default_style: plain
    nb_output_stderr: remove-warn
    # Markdown that a cell displays (the claims tables and Errata boxes) is parsed as MyST, like the text cells
    nb_render_markdown_format: myst
    # headings get anchors, so that the claims pages can link to a chapter's sections
    myst_heading_anchors: 3
    html_show_copyright: false
    # the theme's template reads the starting colour mode from here; without it the page starts with an empty
    # mode, which the theme reports as a console error
    html_context:
      default_mode: auto
    suppress_warnings: ["mystnb.unknown_mime_type"]
    mathjax3_config:
      tex:
        macros:
          R: "\\mathbb{R}"
          SO: "\\mathrm{SO}"
          tr: "\\operatorname{tr}"
          diag: "\\operatorname{diag}"

html:
  use_issues_button: false
  use_repository_button: false
  home_page_in_navbar: true

# Where the book lives: defined once here; the launch buttons (and coursework's install hint) are built from it.
repository:
  url: https://github.com/gg3-jax/graphics-gems-iii-jax
  branch: main
  path_to_book: ""

# Every notebook page gets "launch" buttons that open it on Binder or Colab, from `repository` above.
launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: https://mybinder.org
  colab_url: https://colab.research.google.com
