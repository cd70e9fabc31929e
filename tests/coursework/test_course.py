"""A real course, end to end on a fixture course (issue 9): a roster, Moodle's and Canvas's layouts, a late policy
read from the course's configuration, runs that accumulate, feedback for every student, an LMS export, per-student
seeds, a similarity report, and library files a student's code must not change."""

from __future__ import annotations

import csv

import nbformat
import pytest

from coursework import grade

from . import scenarios


@pytest.fixture(scope="module")
def course(course_runs):
    course_dir, reports = course_runs
    for r in reports[:2]:
        assert isinstance(r, grade.Report), r
    return course_dir, reports


def _rows(path):
    return {r["student"]: r for r in csv.DictReader(open(path))}


def test_every_roster_student_has_a_row(course):
    course_dir, _ = course
    totals = _rows(course_dir / "reports" / "totals.csv")
    assert sorted(totals) == ["ann", "bob", "cy", "dee", "eve", "fay"], "nobody vanishes, nobody is invented"
    assert totals["fay"]["status"] == "no submission" and totals["fay"]["total"] == "0"
    assert totals["dee"]["status"].startswith("rejected: several notebooks for fixture_1 (dee/a.ipynb, dee/b.ipynb)")
    assert totals["bob"]["name"] == "Bob Jones" and totals["bob"]["lms_id"] == "200002"


def test_moodle_and_canvas_downloads_are_read_as_they_come(course):
    course_dir, (one, two, _) = course
    assert one.total("bob", "fixture_1") == (7, 7), "Moodle's 'Bob Jones_200002_assignsubmission_file_' is bob"
    assert two.total("cy", "fixture_1")[0] == 1, "Canvas's 'coxcy_LATE_300003_…' is cy (the mutants: 1 point)"
    assert not any("doejane" in p or "coxcy" in p for p in one.problems + two.problems)


def test_the_late_policy_comes_from_the_configuration(course):
    course_dir, _ = course
    t = _rows(course_dir / "reports" / "totals.csv")
    assert (t["ann"]["fixture_1:days_late"], t["ann"]["fixture_1:total"]) == ("0", "7")
    # bob: 2 days late (timestamps.csv), a tenth of the points a day
    assert (t["bob"]["fixture_1:raw"], t["bob"]["fixture_1:days_late"], t["bob"]["fixture_1:penalty"], t["bob"]["fixture_1:total"]) == ("7", "2", "1.4", "5.6")
    assert t["bob"]["fixture_1:submitted_at"].startswith("2026-01-12T09:30")
    # cy: Canvas says late, without a time: one day
    assert (t["cy"]["fixture_1:days_late"], t["cy"]["fixture_1:total"]) == ("1", "0.9")
    assert t["bob"]["total"] == "5.6"


def test_runs_accumulate(course):
    course_dir, (one, two, _) = course
    grades = list(csv.DictReader(open(course_dir / "reports" / "grades.csv")))
    graded = {(r["student"], r["run"]) for r in grades if r["status"] not in ("no submission", "rejected")}
    runs = {sid: run for sid, run in graded}
    assert {"ann", "bob", "cy", "eve"} <= set(runs) and runs["ann"] == runs["bob"] != runs["cy"] == runs["eve"]
    assert len(list((course_dir / "reports" / "runs").iterdir())) == 2
    assert one.total("ann") == (7, 7) and two.total("ann") == (7, 7), "batch 2 keeps batch 1's grades"


def test_an_lms_can_import_the_export(course):
    course_dir, _ = course
    lms = {r["lms_id"]: r for r in csv.DictReader(open(course_dir / "reports" / "lms.csv"))}
    assert lms["200002"]["student"] == "bob" and lms["200002"]["total"] == "5.6"
    assert lms["600006"]["total"] == "0" and lms["100001"]["email"] == "ann@uni.example"


def test_everyone_gets_feedback_with_the_hidden_tests_when_the_instructor_says_so(course):
    course_dir, (one, _, _) = course
    fb = course_dir / "feedback"
    ann = (fb / "ann" / "fixture_1.md").read_text()
    assert "**7 of 7 points**" in ann and "The tests (hidden ones included)" in ann and "BEGIN HIDDEN TESTS" in ann
    bob = (fb / "bob" / "fixture_1.md").read_text()
    assert "less 1.4 for 2 day(s) late" in bob
    assert "no notebook was received" in (fb / "fay" / "fixture_1.md").read_text()
    assert "several notebooks" in (fb / "dee" / "fixture_1.md").read_text()
    hidden = grade.feedback(one, "ann", "fixture_1", None, show_hidden=False)
    assert "BEGIN HIDDEN TESTS" not in hidden and "The tests" not in hidden


def test_hidden_tests_get_a_seed_of_each_students_own(course):
    course_dir, _ = course
    seeds = {sid: grade.seed_for("fixture-course", sid, "fixture_1") for sid in ("ann", "eve")}
    assert seeds["ann"] != seeds["eve"]
    nb = nbformat.read(next((course_dir / "autograded" / "eve" / "fixture_1").glob("*.ipynb")), as_version=4)
    printed = [o["text"] for c in nb.cells for o in c.get("outputs", []) if o.get("name") == "stdout"]
    assert f"my seed is {seeds['eve']}\n" in printed


def test_similar_code_is_listed_for_a_person(course):
    course_dir, _ = course
    text = (course_dir / "reports" / "similarity.md").read_text()
    assert "never a verdict" in text
    section = text.split("## fixture_1 `ex-fixture-1-uniform`")[1].split("\n## ")[0]
    assert "| 1.00 | ann, eve |" in section or "| 1.00 | ann, bob |" in section
    assert "cy" not in section, "the mutant sampler is not like the others"


def test_a_student_cannot_rewrite_the_library(course):
    course_dir, (_, _, three) = course
    assert isinstance(three, grade.LibraryChanged) and "changed while ann's fixture_1 was graded" in str(three)
    totals = _rows(course_dir / "reports" / "totals.csv")
    assert totals["ann"]["total"] == "7", "the interrupted run changed no report"


def test_the_roster_must_have_ids(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("name,email\nA,a@b\n")
    with pytest.raises(ValueError, match="needs an 'id' column"):
        grade.read_roster(p)
    p.write_text(scenarios.ROSTER)
    assert grade.read_roster(p)["cy"].lms_id == "300003"
