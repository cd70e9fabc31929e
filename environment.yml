# Conda users: `conda env create -f environment.yml && conda activate gg3-jax`.
# The same packages as pyproject.toml (a test keeps the two lists in step); pip installs them
# from PyPI with the same version ranges, then the gems package itself in editable mode.
name: gg3-jax
channels:
  - conda-forge
dependencies:
  - python>=3.11
  - pip
  - pip:
      - jax[cpu]>=0.4.30,<0.11
      - numpy>=1.26,<3
      - scipy>=1.13,<2
      - matplotlib>=3.8,<4
      - pyvista>=0.44,<0.50
      - vtk>=9.3,<9.8
      - scikit-image>=0.23,<0.27
      - emcee>=3.1,<4
      - jupyter-book>=1.0.2,<2
      - sphinx-exercise>=1.0,<2
      - sphinxcontrib-bibtex>=2.6,<3
      - sphinx-mathjax-offline>=0.0.2,<0.1
      - ipykernel>=6.29,<8
      - jupyterlab>=4.1,<5
      - pytest>=8,<10
      - pytest-timeout>=2.3,<3
      - nbval>=0.11,<0.12
      - hypothesis>=6.100,<7
      - pytest-xdist>=3.6,<4
      - playwright>=1.45,<2
      - axe-playwright-python>=0.1.8,<0.2
      - pillow>=10,<14
      - opencv-python-headless>=4.9,<5
      - mpmath>=1.3,<2
      - nbgrader>=0.9,<0.10
      - python-dateutil>=2.8,<5
      - -e .
