"""Exercise markup: the parser, the checks it makes, and every chapter's exercises (no kernels, fast)."""

from __future__ import annotations

import ast
import copy

import nbformat
import pytest

from coursework import notebook
from coursework.notebook import Block, split_markdown

from . import _support

CHAPTERS = _support.chapters()
IDS = [c.id for c in CHAPTERS]


# --------------------------------------------------------------------------------------------------
# The MyST fence splitter
# --------------------------------------------------------------------------------------------------


def test_split_markdown_finds_directives_with_options():
    text = "intro\n```{exercise-start} A title\n:label: ex-a\n:class: hard\n```\nbody\n```{exercise-end}\n```"
    segs = split_markdown(text)
    blocks = [s for s in segs if isinstance(s, Block)]
    assert [b.name for b in blocks] == ["exercise-start", "exercise-end"]
    assert blocks[0].arg == "A title"
    assert blocks[0].options == {"label": "ex-a", "class": "hard"}
    assert [s for s in segs if isinstance(s, str)] == ["intro", "body"]


def test_split_markdown_colon_fences_and_yaml_options():
    text = ":::{solution-start} ex-a\n---\nclass: dropdown\n---\n:::"
    (b,) = split_markdown(text)
    assert (b.name, b.arg, b.options) == ("solution-start", "ex-a", {"class": "dropdown"})


def test_a_directive_quoted_in_a_longer_fence_is_not_markup():
    text = "````markdown\n```{solution-start} ex-a\n```\n````\nafter"
    segs = split_markdown(text)
    assert isinstance(segs[0], Block) and segs[0].name is None and segs[0].arg == "markdown"
    assert segs[1:] == ["after"]


def test_an_unclosed_fence_runs_to_the_end_of_the_cell():
    segs = split_markdown("```{note}\nnever closed\nstill inside")
    assert len(segs) == 1 and segs[0].body == ["never closed", "still inside"]


def test_inline_backticks_are_not_a_fence():
    assert split_markdown("```not a fence``` here") == ["```not a fence``` here"]


# --------------------------------------------------------------------------------------------------
# The parser's checks, on broken copies of the fixture
# --------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fixture_nb():
    return nbformat.read(_support.FIXTURE, as_version=4)


def _cell(nb, grade_id):
    return next(c for c in nb.cells if notebook.nbgrader_meta(c).get("grade_id") == grade_id)


def test_the_fixture_parses_as_written(fixture_nb):
    parsed = notebook.parse(fixture_nb, _support.FIXTURE)
    assert parsed.errors == [] and parsed.warnings == []
    assert [e.label for e in parsed.exercises] == [
        "ex-fixture-1-distance",
        "ex-fixture-1-uniform",
        "ex-fixture-1-between",
        "ex-fixture-1-metric",
        "ex-fixture-1-small",
    ]
    assert [parsed.points(e) for e in parsed.exercises] == [2, 3, 2, 0, 0]
    assert [len(e.tests_cells) for e in parsed.exercises] == [1, 1, 2, 0, 0]
    assert all(e.has_written_solution for e in parsed.exercises)
    assert parsed.exercises[0].title == "The distance between two rotations"
    assert parsed.exercises[0].statement.startswith("Write `rotation_distance(p, q)`")
    assert parsed.setup_cell == 1


def _break(nb, how):
    nb = copy.deepcopy(nb)
    md = [c for c in nb.cells if c.cell_type == "markdown"]
    if how == "unclosed solution":
        last_end = [c for c in md if "{solution-end}" in c.source][-1]
        last_end.source = last_end.source.replace("```{solution-end}\n```", "")
    elif how == "solution names no exercise":
        c = next(c for c in md if "{solution-start} ex-fixture-1-distance" in c.source)
        c.source = c.source.replace("ex-fixture-1-distance", "ex-fixture-1-nowhere")
    elif how == "graded cell shown by the book":
        # move the tests cell of exercise 1 out of its solution block (before solution-start)
        i = next(i for i, c in enumerate(nb.cells) if notebook.nbgrader_meta(c).get("grade_id") == "fixture-1-distance-tests")
        cell = nb.cells.pop(i)
        j = next(j for j, c in enumerate(nb.cells) if "{solution-start} ex-fixture-1-distance" in c.source)
        nb.cells.insert(j, cell)
    elif how == "no BEGIN SOLUTION":
        c = _cell(nb, "fixture-1-distance-solution")
        c.source = c.source.replace("### BEGIN SOLUTION\n", "")
    elif how == "tests cell unlocked":
        _cell(nb, "fixture-1-uniform-tests").metadata["nbgrader"]["locked"] = False
    elif how == "no points":
        _cell(nb, "fixture-1-uniform-tests").metadata["nbgrader"]["points"] = 0
    elif how == "duplicate grade id":
        _cell(nb, "fixture-1-uniform-tests").metadata["nbgrader"]["grade_id"] = "fixture-1-distance-tests"
    elif how == "bare expression":
        c = _cell(nb, "fixture-1-uniform-tests")
        c.source += "\nfloat(jnp.mean(u))"
    elif how == "not self-contained":
        c = _cell(nb, "fixture-1-distance-tests")
        c.source += "\nassert angles.shape == (20_000,)"  # `angles` is made by a derivation cell
    elif how == "unbalanced hidden tests":
        c = _cell(nb, "fixture-1-distance-tests")
        c.source = c.source.replace("### END HIDDEN TESTS", "")
    elif how == "solution not hidden":
        c = next(c for c in md if "{solution-start} ex-fixture-1-uniform" in c.source)
        c.source = c.source.replace(":class: dropdown\n", "")
    elif how == "setup is graded":
        nb.cells[1].metadata["nbgrader"] = copy.deepcopy(_cell(nb, "fixture-1-uniform-tests").metadata["nbgrader"])
        nb.cells[1].metadata["nbgrader"]["grade_id"] = "x-setup"
    return nb


BROKEN = {
    "unclosed solution": "solution-start without solution-end",
    "solution names no exercise": "names no exercise above it",
    "graded cell shown by the book": "is not inside an exercise's solution block",
    "no BEGIN SOLUTION": "needs one '### BEGIN SOLUTION'",
    "tests cell unlocked": "a tests cell must be locked",
    "no points": "needs points > 0",
    "duplicate grade id": "already used by cell",
    "bare expression": "must not end with a bare expression",
    "not self-contained": "is not self-contained: its graded cells use ['angles']",
    "unbalanced hidden tests": "unbalanced 'BEGIN HIDDEN TESTS'",
    "setup is graded": "the first code cell is a graded cell",
    "solution not hidden": "the solution of 'ex-fixture-1-uniform' needs ':class: dropdown'",
}


@pytest.mark.parametrize("how", list(BROKEN))
def test_broken_markup_is_reported(fixture_nb, how):
    parsed = notebook.parse(_break(fixture_nb, how), _support.FIXTURE)
    assert any(BROKEN[how] in e for e in parsed.errors), parsed.errors


def test_names_follow_python_scoping():
    n = notebook.names(
        "%matplotlib inline\nimport numpy as np\nx = 1\ndef f(a):\n    y = a + x\n    return np.sum([z for z in y]) + w\n"
    )
    assert {"np", "x", "f"} <= n.defined
    assert {"x", "np", "w", "get_ipython"} <= n.used
    assert not {"a", "y", "z"} & n.used  # locals of f and of the comprehension


def test_independence_detects_a_shared_name(fixture_nb):
    nb = copy.deepcopy(fixture_nb)
    c = _cell(nb, "fixture-1-uniform-tests")
    c.source = "p = 1\n" + c.source  # exercise 2 rebinds `p`, which exercise 1's tests bind and read
    parsed = notebook.parse(nb, _support.FIXTURE)
    assert parsed.errors == []
    assert any("share names ['p']" in r for r in notebook.independent(parsed))
    assert notebook.independent(notebook.parse(fixture_nb, _support.FIXTURE)) == []


# --------------------------------------------------------------------------------------------------
# Every chapter (and the fixture): markup sound, exercises as the recipe asks, a mutant per graded exercise
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("chapter", CHAPTERS, ids=IDS)
def test_chapter_markup_is_sound(chapter):
    parsed = notebook.read(chapter.path)
    assert parsed.errors == [], "\n".join(parsed.errors)
    assert len(parsed.exercises) >= 3, "every chapter has at least 3 exercises"
    assert parsed.graded, "every chapter has at least one graded exercise"


@pytest.mark.parametrize("chapter", CHAPTERS, ids=IDS)
def test_every_graded_exercise_has_a_plausible_mutant(chapter):
    parsed = notebook.read(chapter.path)
    ref = _support.reference(parsed)
    mut = _support.mutants_of(parsed)
    missing = sorted(set(ref) - set(mut))
    assert not missing, f"no deliberately wrong solution in tests/coursework/mutants/ for {missing}"
    for gid, src in mut.items():
        assert notebook.python_source(src).strip() != notebook.python_source(ref[gid]).strip(), f"{gid}: the mutant is the solution"
        ast.parse(notebook.python_source(src))  # it is Python
        wanted = set(_defs(ref[gid]))
        assert wanted <= set(_defs(src)), f"{gid}: the mutant must define {sorted(wanted)} (a wrong answer, not a missing one)"


def _defs(source: str) -> list[str]:
    return [n.name for n in ast.parse(notebook.python_source(source)).body if isinstance(n, (ast.FunctionDef, ast.ClassDef))]


def test_every_mutant_belongs_to_a_graded_exercise():
    known = {gid for c in CHAPTERS for gid in _support.reference(notebook.read(c.path))}
    stray = sorted(set(_support.mutants()) - known)
    assert not stray, f"mutants for solution cells that do not exist (renamed?): {stray}"


def test_chapters_are_discovered_in_book_order():
    ids = [c.id for c in notebook.discover()]
    assert ids == sorted(ids, key=lambda i: (notebook._ROMAN[i.split("_")[0]], int(i.split("_")[1])))
    assert notebook.resolve([]) == notebook.discover()
    if ids:
        first = notebook.discover()[0]
        assert notebook.resolve([first.label, first.name, first.id]) == [first]
    with pytest.raises(ValueError, match="no chapter"):
        notebook.resolve(["xiv_99"])
