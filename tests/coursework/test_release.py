"""Student versions: the derivation and figures stay, every solution is gone (searched for line by line)."""

from __future__ import annotations

import copy
import json
import pathlib

import nbformat
import pytest

from coursework import myst, notebook, release, student
from coursework.notebook import nbgrader_meta

from . import _support

CHAPTERS = _support.chapters()
IDS = [c.id for c in CHAPTERS]


def _released_strings(directory: pathlib.Path) -> list[str]:
    """Every string of every file in a released directory, found independently of the tool's own check."""
    out = []
    for path in sorted(p for p in directory.rglob("*") if p.is_file()):
        text = path.read_text(errors="replace")
        out.append(text)  # the raw file, JSON escapes and all
        if path.suffix == ".ipynb":
            out.extend(notebook.strings(json.loads(text)))
    return out


def _lines(strings):
    return {" ".join(line.split()) for s in strings for line in s.split("\n")}


@pytest.mark.parametrize("chapter", CHAPTERS, ids=IDS)
def test_no_solution_line_reaches_the_student_version(released, snapshot, chapter):
    parsed = notebook.read(snapshot[chapter.id].path)
    directory = released[chapter.id].parent
    assert sorted(p.name for p in directory.iterdir()) == [chapter.path.name], "only the notebook is released"
    strings = _released_strings(directory)
    lines, blob = _lines(strings), " ".join(" ".join(s.split()) for s in strings)
    secret = notebook.secret_lines(parsed)
    solution_code = [
        " ".join(line.split())
        for e in parsed.graded
        for i in e.solution_cells
        for line in notebook._region_lines(parsed.cell_source(i), "BEGIN SOLUTION", "END SOLUTION")
    ]
    assert {s for s in solution_code if s in secret}, "the search covers the graded solutions"
    leaked = [s for s in secret if s in lines or (len(s) >= 25 and s in blob)]
    assert not leaked, f"solution material in the student version: {leaked[:5]}"


def test_the_leak_search_finds_a_planted_leak(released):
    """Negative control: the same search rejects a version into which one solution line was copied."""
    ch = notebook.chapter_from_path(_support.FIXTURE)
    parsed = notebook.read(ch.path)
    nb = nbformat.read(released[ch.id], as_version=4)
    secret_line = notebook.secret_lines(parsed)[0]
    planted = copy.deepcopy(nb)
    planted.cells[3].source += "\n    " + secret_line
    found = notebook.leaks(parsed, notebook.strings(json.loads(nbformat.writes(planted))))
    assert found == [secret_line]
    written = notebook.read(_support.FIXTURE)
    written_solution = " ".join(written.cell_source(written.graded[0].solution_cells[0]).split("\n")[3].split())
    assert written_solution in notebook.secret_lines(parsed)


@pytest.mark.parametrize("chapter", CHAPTERS, ids=IDS)
def test_student_version_keeps_the_chapter_and_its_figures(released, snapshot, chapter):
    parsed = notebook.read(snapshot[chapter.id].path)
    nb = nbformat.read(released[chapter.id], as_version=4)
    nbformat.validate(nb)
    text = "\n".join(c.source for c in nb.cells)
    for marker in ("BEGIN SOLUTION", "END SOLUTION", "BEGIN HIDDEN TESTS", "END HIDDEN TESTS"):
        assert marker not in text
    for directive in ("{solution-start}", "{solution-end}", "{solution}", "{exercise-start}", "{exercise-end}"):
        assert directive not in text, f"{directive} left in the student version"
    eqs = myst.equation_numbers([c.source for c in parsed.nb.cells if c.cell_type == "markdown"])
    for ex in parsed.exercises:  # every statement stays, under a heading, its MyST rendered
        assert student.exercise_heading(ex.number, ex.title) in text
        first = myst.render_roles(ex.statement.strip().split("\n")[0], eqs, myst.bibliography())
        assert first in text
    # the derivation's stored figures: as many as the chapter has outside its solutions and graded cells
    def figures(cells):
        return sum("image/png" in o.get("data", {}) for c in cells if c.cell_type == "code" for o in c.get("outputs", []))

    inside = _solution_block_cells(parsed)
    expected = figures([c for i, c in enumerate(parsed.nb.cells) if i not in inside and not nbgrader_meta(c)])
    assert figures(nb.cells) == expected
    assert meta_ok(nb, chapter)


def _solution_block_cells(parsed) -> set[int]:
    out = set()
    for ex in parsed.exercises:
        if ex.solution_block:
            out |= set(range(ex.solution_block[0], ex.solution_block[1] + 1))
    return out


def meta_ok(nb, chapter) -> bool:
    meta = nb.metadata["coursework"]
    return meta["chapter"] == chapter.id and meta["notebook"] == chapter.name and len(meta["source_sha256"]) == 64


@pytest.mark.parametrize("chapter", CHAPTERS, ids=IDS)
def test_graded_cells_become_stubs_tests_and_a_locked_setup(released, snapshot, chapter):
    parsed = notebook.read(snapshot[chapter.id].path)
    nb = nbformat.read(released[chapter.id], as_version=4)
    cells = {nbgrader_meta(c)["grade_id"]: c for c in nb.cells if nbgrader_meta(c).get("grade_id")}
    setup = nb.cells[notebook.first_code_cell(nb)]
    assert nbgrader_meta(setup)["grade_id"] == student.SETUP_ID and nbgrader_meta(setup)["locked"]
    assert setup.metadata["editable"] is False and setup.source == parsed.cell_source(parsed.setup_cell)
    for ex in parsed.graded:
        for i in ex.solution_cells:
            c = cells[parsed.grade_id(i)]
            assert "raise NotImplementedError()" in c.source
            head = parsed.cell_source(i).split("### BEGIN SOLUTION")[0].strip()
            assert c.source.startswith(head), "the signature and docstring stay"
            assert c.outputs == [] and c.execution_count is None
        for i in ex.tests_cells:
            c = cells[parsed.grade_id(i)]
            visible = parsed.cell_source(i).split("### BEGIN HIDDEN TESTS")[0].strip()
            assert c.source.strip().startswith(visible) and c.metadata["editable"] is False
            assert c.outputs == [] and c.execution_count is None
    ungraded_code = [
        i
        for i in _solution_block_cells(parsed)
        if parsed.nb.cells[i].cell_type == "code" and not nbgrader_meta(parsed.nb.cells[i])
    ]
    kept = {c.source for c in nb.cells}
    assert not any(parsed.cell_source(i) in kept for i in ungraded_code if parsed.cell_source(i).strip())


def test_the_header_tells_students_what_to_do(released):
    nb = nbformat.read(released["fixture_1"], as_version=4)
    header = nb.cells[1].source
    assert "exercise 1 (2 points), exercise 2 (3 points), exercise 3 (2 points); 7 points in all" in header
    assert "# YOUR CODE HERE" in header and "Submit this `.ipynb` file" in header
    url = "https://github.com/gg3-jax/graphics-gems-iii-jax"
    assert f'%pip install "gems @ git+{url}@main"' in header


def test_broken_markup_is_not_released(tmp_path):
    nb = nbformat.read(_support.FIXTURE, as_version=4)
    for c in nb.cells:
        if c.cell_type == "markdown" and "{solution-end}" in c.source:
            c.source = c.source.replace("```{solution-end}\n```", "")
            break
    path = tmp_path / "fixture_9_broken.ipynb"
    nbformat.write(nb, path)
    good = notebook.chapter_from_path(_support.FIXTURE)
    with pytest.raises(release.MarkupError, match="fixture_9"):
        release.release(
            [notebook.chapter_from_path(path), good], out=tmp_path / "out", course_dir=tmp_path / "c", log=lambda *_: None
        )
    assert not (tmp_path / "out" / "fixture_9").exists()
    assert (tmp_path / "out" / "fixture_1" / good.path.name).exists(), "the sound chapter is still released"


@pytest.mark.parametrize("chapter", CHAPTERS, ids=IDS)
def test_student_versions_show_no_raw_myst(released, snapshot, chapter):
    """Plain Jupyter shows MyST raw: citations, equation references, links and boxes are rendered."""
    nb = nbformat.read(released[chapter.id], as_version=4)
    text = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    for raw in ("{cite}`", "{cite:p}`", "{cite:t}`", "{eq}`", "{doc}`", "{ref}`", "{numref}`", ":::{", "```{"):
        assert raw not in text, f"raw MyST {raw!r} in the student version of {chapter.id}"
    parsed = notebook.read(snapshot[chapter.id].path)
    ungraded = [e for e in parsed.exercises if not e.graded]
    assert text.count(student.ANSWER_CELL) == len(ungraded), "an answer cell for every ungraded exercise"


def test_myst_becomes_plain_markdown(released):
    nb = nbformat.read(released["fixture_2"], as_version=4)
    text = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    assert "(Shoemake 1985)" in text, "a citation as (Author Year)"
    assert "Equation (1) is what the first exercise asks for" in text and "\\tag{1}" in text
    assert "of (1) for an array" in text, "the reference in the exercise statement too"
    assert "> **What this notebook is**" in text, "an admonition as a quote"
    assert "$$ (fixture-2-slerp)" not in text
    assert myst.render("{doc}`the conventions <conventions>` and {ref}`sec-x`", {}, {}) == "the conventions and sec-x"
    assert myst.render("{cite:t}`a,b`", {}, {"a": ("Lee", "2001"), "b": ("Kim and Ray", "1999")}) == "Lee (2001); Kim and Ray (1999)"
    assert myst.render(":::{warning}\nCareful.\n:::", {}, {}) == "> **Warning**\n>\n> Careful."


def test_the_header_states_the_time_limit(released):
    header = nbformat.read(released["fixture_1"], as_version=4).cells[1].source
    assert "a time limit of 60 s per cell (300 s for the first cell)" in header


def test_a_private_tests_folder_replaces_the_books_tests(tmp_path):
    """make assignments/grade TESTS=dir: a course's own tests cells (hidden part included) instead of the book's."""
    from coursework import course

    ch = notebook.chapter_from_path(_support.FIXTURE)
    private = tmp_path / "private"
    private.mkdir()
    mine = 'assert rotation_distance(quat.identity(), quat.identity()) < 1e-6, "zero"\n### BEGIN HIDDEN TESTS\nassert True, "my own"\n### END HIDDEN TESTS'
    (private / "fixture-1-distance-tests.py").write_text(mine + "\n")
    nb = nbformat.reads(course.source_bytes(ch, private).decode(), as_version=4)
    cells = {nbgrader_meta(c).get("grade_id"): c.source for c in nb.cells}
    assert cells["fixture-1-distance-tests"] == mine
    assert cells["fixture-1-uniform-tests"] == notebook.read(ch.path).cell_source(notebook.read(ch.path).graded[1].tests_cells[0])
    assert course.source_bytes(ch) == ch.path.read_bytes()
    with pytest.raises(FileNotFoundError):
        course.source_bytes(ch, tmp_path / "nowhere")
