"""Grading: reference solutions get full marks, each mutant loses its own exercise's marks, bad code cannot stop
the grader, and the reports and gradebook say the same thing."""

from __future__ import annotations

import csv

import nbformat
import pytest

from coursework import grade, notebook, student
from coursework.notebook import nbgrader_meta

from . import _support

CHAPTERS = _support.chapters()
IDS = [c.id for c in CHAPTERS]


# --------------------------------------------------------------------------------------------------
# Every chapter: the perfect student and the wrong one
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("chapter", CHAPTERS, ids=IDS)
def test_reference_solutions_get_full_marks(class_report, snapshot, chapter):
    parsed = notebook.read(snapshot[chapter.id].path)
    got = class_report.by_student("reference", chapter.id)
    assert set(got) == {e.label for e in parsed.graded}
    for ex in parsed.graded:
        r = got[ex.label]
        assert (r.status, r.points) == ("passed", parsed.points(ex)), f"{ex.label}: {r.status} {r.detail}"
        assert r.notes == [], r.notes


@pytest.mark.parametrize("chapter", CHAPTERS, ids=IDS)
def test_each_mutant_loses_the_marks_of_its_own_exercise_only(class_report, class_plan, snapshot, chapter):
    parsed = notebook.read(snapshot[chapter.id].path)
    plan = class_plan[chapter.id]
    assert plan["mutants"], "no mutants (see test_every_graded_exercise_has_a_plausible_mutant)"
    runs = {"mutants": set(plan["mutants"])} if plan["batched"] else {f"mutant-{g}": {g} for g in plan["mutants"]}
    for sid, mutated in runs.items():
        got = class_report.by_student(sid, chapter.id)
        for ex in parsed.graded:
            r = got[ex.label]
            broken = bool({parsed.grade_id(i) for i in ex.solution_cells} & mutated)
            if broken:
                assert r.points < parsed.points(ex), f"{sid}: the mutant of {ex.label} keeps all its marks"
                assert r.status == "failed" and r.detail.startswith("AssertionError"), (
                    f"{sid}, {ex.label}: the mutant must fail an assertion of its tests, not {r.status}: {r.detail}"
                )
            else:
                assert (r.status, r.points) == ("passed", parsed.points(ex)), f"{sid} breaks {ex.label}: {r.detail}"


def test_the_fixtures_mutants_are_graded_in_one_notebook(class_plan, class_report):
    """The fixture's exercises are independent, so its three mutants share one notebook (one kernel)."""
    assert class_plan["fixture_1"]["batched"]
    got = class_report.by_student("mutants", "fixture_1")
    # distance and sampler fail their only tests cell; the half-turn passes the first of its two cells
    assert [got[e].points for e in ("ex-fixture-1-distance", "ex-fixture-1-uniform", "ex-fixture-1-between")] == [0, 0, 1]


def test_reports_and_gradebook_agree(class_report, workdir):
    from nbgrader.api import Gradebook

    rows = list(csv.DictReader(open(class_report.reports_dir / "grades.csv")))
    assert len(rows) == len(class_report.results)
    totals = {r["student"]: r for r in csv.DictReader(open(class_report.reports_dir / "totals.csv"))}
    for sid in ("reference", "mutants"):
        got, mx = class_report.total(sid)
        assert float(totals[sid]["total"]) == got and float(totals[sid]["max_points"]) == mx
    assert float(totals["reference"]["total"]) == float(totals["reference"]["max_points"])
    summary = (class_report.reports_dir / "summary.md").read_text()
    assert "## fixture_1" in summary and "| reference |" in summary
    with Gradebook(f"sqlite:///{workdir / 'grading' / 'gradebook.db'}") as gb:
        for ch in CHAPTERS:
            for r in class_report.by_student("reference", ch.id).values():
                assert r.cell_scores
                for gid, score in r.cell_scores.items():
                    g = gb.find_grade(gid, ch.name, ch.id, "reference")
                    assert g.auto_score == score == g.max_score
        assert gb.find_submission("fixture_1", "mutants").score == 1.0


# --------------------------------------------------------------------------------------------------
# Bad code: loops, hangs, crashes, tampering, junk
# --------------------------------------------------------------------------------------------------


def test_an_infinite_loop_costs_only_its_exercise(robustness_report):
    got = robustness_report.by_student("loop")
    r = got["ex-fixture-1-distance"]
    assert (r.status, r.points) == ("timed out", 0) and "limit" in r.detail
    assert got["ex-fixture-1-uniform"].points == 3 and got["ex-fixture-1-between"].points == 2


def test_a_hang_in_compiled_code_and_a_crash_cost_only_their_exercises(robustness_report):
    got = robustness_report.by_student("hangcrash")
    # every exercise runs in a process of its own: a hang (which SIGINT cannot stop) and a crash cost only theirs
    assert (got["ex-fixture-1-distance"].status, got["ex-fixture-1-distance"].points) == ("passed", 2)
    assert (got["ex-fixture-1-uniform"].status, got["ex-fixture-1-uniform"].points) == ("timed out", 0)
    assert (got["ex-fixture-1-between"].status, got["ex-fixture-1-between"].points) == ("crashed", 0)


def test_tampered_tests_are_restored_and_deleted_ones_put_back(robustness_report):
    got = robustness_report.by_student("tampered")
    assert got["ex-fixture-1-distance"].status == "not attempted" and got["ex-fixture-1-distance"].points == 0
    # the tests cell was emptied; the original (hidden tests included) was used and the wrong sampler fails it
    u = got["ex-fixture-1-uniform"]
    assert u.status == "failed" and "fourth moment" in u.detail
    assert u.notes == ["the read-only tests cell fixture-1-uniform-tests was edited (source); the original was restored and used"]
    b = got["ex-fixture-1-between"]
    assert (b.status, b.points) == ("passed", 2)
    assert b.notes == ["the read-only tests cell fixture-1-between-tests was deleted; the original was put back and used"]


def test_the_submission_time_reaches_the_gradebook(robustness_report):
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{robustness_report.reports_dir.parent / 'gradebook.db'}") as gb:
        stamp = gb.find_submission("fixture_1", "tampered").timestamp
        assert (stamp.year, stamp.month, stamp.day, stamp.hour) == (2026, 1, 15, 12)
        assert gb.find_submission("fixture_1", "loop").timestamp is None


def test_unreadable_and_stray_notebooks_are_reported(robustness_report):
    got = robustness_report.by_student("junk", "fixture_1")
    assert {r.status for r in got.values()} == {"unreadable"} and sum(r.points for r in got.values()) == 0
    version, stray = sorted(robustness_report.problems)  # only these two: the other versions match the chapter
    assert version.startswith("hangcrash: fixture_1 was released from another version of the chapter (commit ")
    assert version.endswith("); graded with the current tests")
    assert stray == "junk: other.ipynb: not a notebook of the chapters being graded; skipped"
    summary = (robustness_report.reports_dir / "summary.md").read_text()
    for sid in ("loop", "hangcrash", "tampered", "junk"):
        assert f"| {sid} |" in summary


def test_the_grader_never_takes_long(robustness_report):
    # the loop and the hang each cost one time limit; everything else runs meanwhile
    assert robustness_report.seconds < 300


# --------------------------------------------------------------------------------------------------
# Accidents that must not cost a correct answer (issue 9)
# --------------------------------------------------------------------------------------------------


def _full_marks(report, sid):
    got = report.by_student(sid, "fixture_1")
    assert {e: (r.status, r.points) for e, r in got.items()} == {
        "ex-fixture-1-distance": ("passed", 2), "ex-fixture-1-uniform": ("passed", 3), "ex-fixture-1-between": ("passed", 2),
    }, {e: r.detail for e, r in got.items()}
    return got


def test_a_duplicated_graded_cell_costs_nothing(robustness_report):
    got = _full_marks(robustness_report, "duplicated")
    assert got["ex-fixture-1-distance"].notes == [
        "the solution cell fixture-1-distance-solution appears twice (a copied cell); both copies were run, in order"
    ]
    assert got["ex-fixture-1-uniform"].notes == ["a copy of the read-only tests cell fixture-1-uniform-tests was ignored"]


def test_a_deleted_solution_cell_rewritten_elsewhere_counts(robustness_report):
    got = _full_marks(robustness_report, "deleted-solution")
    assert got["ex-fixture-1-uniform"].notes == [
        "the solution cell was deleted; the code cells the student wrote next to the exercise were graded instead"
    ]


def test_a_syntax_error_is_reported_with_its_line(robustness_report):
    r = robustness_report.by_student("syntax", "fixture_1")["ex-fixture-1-distance"]
    assert (r.status, r.points) == ("error", 0)
    assert r.detail.startswith("in the solution cell: SyntaxError in line 3: '(' was never closed: `cos_half = jnp.clip((")
    assert robustness_report.by_student("syntax", "fixture_1")["ex-fixture-1-uniform"].points == 3


def test_edited_tests_metadata_is_said_and_undone(robustness_report):
    got = _full_marks(robustness_report, "edited-metadata")
    assert got["ex-fixture-1-distance"].notes == [
        "the read-only tests cell fixture-1-distance-tests was edited (metadata); the original was restored and used"
    ]
    assert got["ex-fixture-1-between"].notes == [
        "the read-only tests cell fixture-1-between-tests-angle was edited (metadata); the original was restored and used"
    ]
    assert got["ex-fixture-1-distance"].max_points == 2, "the points are the instructor's, not the edited metadata's"


def test_the_whole_assertion_message_is_kept(class_report, class_plan):
    """The mutant sampler of fixture 2 fails "not uniform:" followed by the battery's table of p-values."""
    sid = "mutants" if class_plan["fixture_2"]["batched"] else "mutant-fixture-2-sampler-solution"
    r = class_report.by_student(sid, "fixture_2")["ex-fixture-2-sampler"]
    assert r.status == "failed" and r.detail.startswith("AssertionError: not uniform:\n")
    assert len(r.detail.split("\n")) >= 3 and "angle" in r.detail, r.detail
    rows = list(csv.DictReader(open(class_report.reports_dir / "grades.csv")))
    row = next(x for x in rows if x["student"] == sid and x["exercise"] == "ex-fixture-2-sampler")
    assert row["detail"] == r.detail, "grades.csv keeps it whole"


def test_feedback_is_written_even_when_everything_fails(robustness_report):
    fb = robustness_report.reports_dir.parent / "feedback"
    hang = (fb / "hangcrash" / "fixture_1.md").read_text()
    assert "**2 of 7 points**" in hang and "timed out" in hang and "crashed" in hang
    junk = (fb / "junk" / "fixture_1.md").read_text()
    assert "not a readable notebook" in junk
    executed = robustness_report.reports_dir.parent / "autograded" / "hangcrash" / "fixture_1"
    assert list(executed.glob("*.ipynb")), "an executed notebook for nbgrader's own tools too"


def test_points_and_status_never_disagree(class_report, robustness_report):
    for rep in (class_report, robustness_report):
        for r in rep.results:
            assert (r.status == "passed") == (r.points == r.max_points), (r.student, r.exercise, r.status, r.points)
            assert sum(r.cell_scores.values()) == r.points or r.status in ("no submission", "rejected", "unreadable")


# --------------------------------------------------------------------------------------------------
# Pieces, without kernels
# --------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fixture_release(released):
    return nbformat.read(released["fixture_1"], as_version=4)


def test_prepare_trims_to_setup_graded_and_added_cells(fixture_release):
    nb = nbformat.v4.new_notebook(cells=list(fixture_release.cells), metadata=fixture_release.metadata)
    added = nbformat.v4.new_code_cell("def helper():\n    return 1\n%timeit helper()\n!pip install something")
    nb.cells.insert(10, added)
    derivation = next(c for c in nb.cells if c.cell_type == "code" and not nbgrader_meta(c))
    changed = nbformat.v4.new_code_cell(derivation.source + "\nprint('my experiment')")
    nb.cells.insert(12, changed)
    prepared = student.prepare_submission(nb, fixture_release)
    kinds = [nbgrader_meta(c).get("grade_id", "added") for c in prepared.cells]
    assert kinds[0] == student.SETUP_ID
    assert kinds.count("added") == 2
    assert "def helper():\n    return 1" in prepared.cells[kinds.index("added")].source
    assert "%timeit" not in prepared.cells[kinds.index("added")].source and "!pip" not in prepared.cells[kinds.index("added")].source
    assert all(c.cell_type == "code" for c in prepared.cells)
    graded = [g for g in kinds if g not in ("added", student.SETUP_ID)]
    assert graded == [nbgrader_meta(c)["grade_id"] for c in fixture_release.cells if nbgrader_meta(c).get("grade_id", student.SETUP_ID) != student.SETUP_ID]
    full = student.prepare_submission(nb, fixture_release, full=True)
    assert len(full.cells) == len(nb.cells)


def test_prepare_puts_back_deleted_locked_cells(fixture_release):
    nb = nbformat.v4.new_notebook(cells=[c for c in fixture_release.cells if nbgrader_meta(c).get("grade_id") not in (student.SETUP_ID, "fixture-1-uniform-tests")])
    prepared = student.prepare_submission(nb, fixture_release)
    ids = [nbgrader_meta(c).get("grade_id") for c in prepared.cells]
    assert ids[0] == student.SETUP_ID
    assert ids.index("fixture-1-uniform-tests") == ids.index("fixture-1-uniform-solution") + 1


def test_isolate_keeps_the_setup_and_one_exercise(fixture_release):
    parsed = notebook.read(_support.FIXTURE)
    ids = {parsed.grade_id(i): e.label for e in parsed.graded for i in e.graded_cells}
    prepared = student.prepare_submission(fixture_release, fixture_release)
    prepared.cells.insert(1, nbformat.v4.new_code_cell("x = 1  # added before exercise 1's solution"))
    one = student.isolate(prepared, ids, "ex-fixture-1-distance")
    assert [nbgrader_meta(c).get("grade_id", "added") for c in one.cells] == [
        student.SETUP_ID,
        "added",
        "fixture-1-distance-solution",
        "fixture-1-distance-tests",
    ]


def test_collect_reads_the_documented_layouts(tmp_path, fixture_release):
    ch = notebook.chapter_from_path(_support.FIXTURE)
    other = notebook.Chapter("iv_1", tmp_path / "iv_1_other.ipynb")
    (tmp_path / "s" / "ann").mkdir(parents=True)
    nbformat.write(fixture_release, tmp_path / "s" / "ann" / "fixture_1_quaternion_drills.ipynb")
    (tmp_path / "s" / "bob" / "fixture_1").mkdir(parents=True)
    nb = nbformat.read(_support.FIXTURE, as_version=4)  # no coursework metadata: found by the folder's name
    nbformat.write(nb, tmp_path / "s" / "bob" / "fixture_1" / "answers.ipynb")
    (tmp_path / "s" / "bob" / "fixture_1" / "timestamp.txt").write_text("2026-01-01 10:00:00 UTC")
    nbformat.write(fixture_release, tmp_path / "s" / "cy@uni.edu.ipynb")
    (tmp_path / "s" / "dee").mkdir()
    nbformat.write(fixture_release, tmp_path / "s" / "dee" / "a.ipynb")
    nbformat.write(fixture_release, tmp_path / "s" / "dee" / "b.ipynb")
    (tmp_path / "s" / "dee" / ".ipynb_checkpoints").mkdir()
    nbformat.write(fixture_release, tmp_path / "s" / "dee" / ".ipynb_checkpoints" / "a-checkpoint.ipynb")
    (tmp_path / "s" / "bad id!").mkdir()
    subs, problems = grade.collect(tmp_path / "s", [ch, other])
    found = {(s.student, s.chapter.id, s.how) for s in subs}
    assert found == {("ann", "fixture_1", "metadata"), ("bob", "fixture_1", "path"), ("cy@uni.edu", "fixture_1", "metadata")}
    bob = next(s for s in subs if s.student == "bob")
    assert bob.timestamp is not None and bob.timestamp.name == "timestamp.txt"
    assert any("dee: several notebooks for fixture_1" in p for p in problems)
    assert any("bad id!" in p for p in problems)
