# Graphics Gems III in JAX — every command creates and reuses a local virtual environment (.venv).
# Needs only Python >= 3.11 and make. On a machine with an NVIDIA GPU, `make bench JAX_PLATFORMS=cuda` after
# `.venv/bin/pip install -e '.[dev,gpu]'` runs the same benchmarks on the GPU (the table names the device).

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
LOCK   := requirements/lock.txt

# Headless, deterministic defaults (a reader's own shell may override them).
export JAX_PLATFORMS ?= cpu
export PYVISTA_OFF_SCREEN ?= true
export PYTHONHASHSEED ?= 0

.PHONY: help env test test-unit test-notebooks test-notebooks-alt execute book claims check-book lab bench lock clean

# nbval in strict mode: every stored text output of every notebook must reproduce.
NBVAL := --nbval --nbval-current-env --nbval-sanitize-with nbval_sanitize.cfg --nbval-cell-timeout 600
# Another XLA CPU code path (no AVX, hence other SIMD widths and no FMA contraction): float32 results round
# differently there, so a stored output that prints rounding noise fails under it (CONTRIBUTING.md, "outputs").
ALT_XLA_FLAGS := --xla_cpu_max_isa=SSE4_2
# Both cores; pytest-xdist sends whole files (and all the coursework tests) to one worker (conftest.py).
XDIST ?= -n 2 --dist loadgroup

help:
	@echo "make test   - run every test (unit tests, benchmarks at tiny size, nbval over every notebook)"
	@echo "make book   - build the Jupyter Book into _build/html (warnings are errors)"
	@echo "make check-book - open every built page in headless Chromium and check it (make test does too)"
	@echo "make claims - rewrite book/claims.md from the chapters' claims ledgers"
	@echo "make test-notebooks-alt - every notebook again under another XLA CPU code path (CI does)"
	@echo "make execute NB=path.ipynb - re-execute notebooks in place"
	@echo "make lab    - open the notebooks in JupyterLab with the gems package importable"
	@echo "make bench  - run the benchmarks at full size and print the tables"
	@echo "make assignments [CHAPTERS=\"iii_6 iii_8\"] - student versions (solutions removed) in assignments/"
	@echo "make grade SUBMISSIONS=dir - grade students' notebooks; reports in grading/reports/"
	@echo "make lock   - refresh requirements/lock.txt from a fresh resolve of pyproject.toml"

$(STAMP): pyproject.toml $(LOCK)
	$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "Python 3.11+ is needed, found " + sys.version'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c $(LOCK) -e '.[dev]'
	touch $(STAMP)

env: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest tests book $(NBVAL) $(XDIST) -p no:cacheprovider

test-unit: $(STAMP)
	$(BIN)/python -m pytest tests $(XDIST) -p no:cacheprovider

test-notebooks: $(STAMP)
	$(BIN)/python -m pytest book $(NBVAL) $(XDIST) -p no:cacheprovider

# Every notebook again under the other XLA code path (CI runs it; see ALT_XLA_FLAGS above).
test-notebooks-alt: $(STAMP)
	XLA_FLAGS="$(ALT_XLA_FLAGS)" $(BIN)/python -m pytest book $(NBVAL) $(XDIST) -p no:cacheprovider

# Re-execute notebooks in place, top to bottom in one kernel: make execute NB="book/part3_modeling/iii_6_*.ipynb"
execute: $(STAMP)
	for nb in $(NB); do $(BIN)/jupyter nbconvert --to notebook --execute --inplace \
		--ExecutePreprocessor.timeout=900 --ExecutePreprocessor.kernel_name=python3 \
		--ExecutePreprocessor.store_widget_state=False "$$nb" || exit 1; done

book: $(STAMP)
	$(BIN)/python -m booktools.claims --check
	$(BIN)/jupyter-book build . --warningiserror --nitpick --keep-going
	@echo "The book is in _build/html/index.html"

# Rewrite book/claims.md from the chapters' claims ledgers (book/part*/*.claims.yaml).
claims: $(STAMP)
	$(BIN)/python -m booktools.claims

# The built book in headless Chromium: math, images, links, solutions, console, accessibility (needs make book).
check-book: $(STAMP)
	$(BIN)/python -m pytest tests/browser -p no:cacheprovider

lab: $(STAMP)
	$(BIN)/jupyter lab book

bench: $(STAMP)
	$(BIN)/python -m benchmarks

lock:
	rm -rf .lock-venv && $(PYTHON) -m venv .lock-venv
	.lock-venv/bin/python -m pip install --quiet --upgrade pip
	.lock-venv/bin/python -m pip install --quiet -e '.[dev]'
	.lock-venv/bin/python -m pip freeze --exclude-editable | grep -v '^gems' > $(LOCK)
	rm -rf .lock-venv

clean:
	rm -rf _build .pytest_cache

# Coursework (book/instructors.md): student versions of chapters, and grading of students' notebooks.
#   make assignments [CHAPTERS="iii_6 iii_8"] [TESTS=private/]  -> assignments/<id>/<notebook>.ipynb (all chapters by default)
#   make grade SUBMISSIONS=dir [CHAPTERS=…] [ROSTER=roster.csv] [CONFIG=course.yml] [TESTS=private/] [TIMEOUT=60] [JOBS=1]
#     -> grading/reports/{grades,totals,lms}.csv, summary.md, similarity.md; grading/feedback/<student>/<chapter>.md
.PHONY: assignments grade

assignments: $(STAMP)
	$(BIN)/python -m coursework release $(CHAPTERS) $(if $(TESTS),--tests "$(TESTS)")

grade: $(STAMP)
	$(BIN)/python -m coursework grade "$(SUBMISSIONS)" $(CHAPTERS) $(if $(TIMEOUT),--timeout $(TIMEOUT)) $(if $(JOBS),--jobs $(JOBS)) $(if $(ROSTER),--roster "$(ROSTER)") $(if $(CONFIG),--config "$(CONFIG)") $(if $(TESTS),--tests "$(TESTS)")
