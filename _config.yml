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
  config:
    bibtex_reference_style: author_year
    bibtex_default_style: plain
    nb_output_stderr: remove-warn
    html_show_copyright: false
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
