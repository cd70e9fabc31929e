"""Session fixtures: every chapter released once, and graded once as a perfect and as a wrong student.

Grading is the slow part (a kernel per notebook), so it is done once per session in two runs of the real
grader (``coursework.grade.grade``, two notebooks at a time), and the tests read its report:

* ``class_report``: for every chapter, the student ``reference`` submits the chapter's own solutions and the
  student ``mutants`` the deliberately wrong ones (all of a chapter's mutants in one notebook when the static
  analysis shows its graded exercises cannot influence each other; else one notebook per mutant, students
  ``mutant-<grade id>``);
* ``robustness_report``: the fixtures, submitted by students who attack the tests (fixture 2), whose notebooks
  have accidents, or whose code loops, hangs in compiled code, kills its process, tampers with the tests, or is
  not a notebook at all (fixture 1) (:mod:`tests.coursework.scenarios`); graded with a short time limit, in a
  thread of its own that runs while the class is graded.
"""

from __future__ import annotations

import concurrent.futures
import pathlib
import shutil
import time

import nbformat
import pytest

from coursework import grade, notebook, release, student

from . import _support, scenarios

TIMEOUT_CLASS = 300  # s per cell: generous, the chapters' tests cells take seconds (minutes on a machine shared by many)
TIMEOUT_ROBUST = 45  # s per cell for the fixtures' loops and hangs (their tests take a few seconds; more on a busy machine)


@pytest.fixture(scope="session")
def workdir(tmp_path_factory) -> pathlib.Path:
    return tmp_path_factory.mktemp("coursework")


@pytest.fixture(scope="session")
def snapshot(workdir) -> dict[str, notebook.Chapter]:
    """Chapter id -> a private copy of the chapter, taken once: chapters being edited meanwhile cannot race the tests."""
    out = {}
    for ch in _support.chapters():
        dest = workdir / "snapshot" / ch.id / ch.path.name
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ch.path, dest)
        out[ch.id] = notebook.chapter_from_path(dest)
    return out


@pytest.fixture(scope="session")
def released(workdir, snapshot) -> dict[str, pathlib.Path]:
    """Chapter id -> its student version, made by ``release`` into a private course directory."""
    chapters = list(snapshot.values())
    paths = release.release(chapters, out=workdir / "assignments", course_dir=workdir / "grading", log=lambda *_: None)
    return {c.id: p for c, p in zip(chapters, paths)}


def _write(nb, path: pathlib.Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)


@pytest.fixture(scope="session")
def class_plan(released, snapshot) -> dict[str, dict]:
    """Per chapter: which students submit what (``{"students": {student: sources}, "batched": bool}``)."""
    plan = {}
    for ch in snapshot.values():
        parsed = notebook.read(ch.path)
        ref = _support.reference(parsed)
        mut = _support.mutants_of(parsed)
        batched = not notebook.independent(parsed, mut)
        students = {"reference": ref}
        if batched:
            students["mutants"] = {**ref, **mut}
        else:
            for gid, src in mut.items():
                students[f"mutant-{gid}"] = {**ref, gid: src}
        plan[ch.id] = {"students": students, "batched": batched, "mutants": mut}
    return plan


_CHARGED: list = []


@pytest.fixture
def class_report(request, class_report_session) -> grade.Report:
    """The class's report; the first test that asks for it charges the grading time to the chapters graded (the
    book's per-chapter budget, booktools/pytest_plugin.py): each chapter its exercises' grading processes, the
    rest (releases, starting processes) to the machinery."""
    report, seconds = class_report_session
    if not _CHARGED:
        _CHARGED.append(True)
        budget: dict[str, float] = {}
        for r in report.results:
            if not r.chapter.startswith("fixture"):
                label = notebook.Chapter(r.chapter, pathlib.Path(r.chapter)).label
                budget[label] = budget.get(label, 0.0) + r.seconds
        budget["(machinery)"] = max(0.0, seconds - sum(budget.values()))
        request.node.user_properties.append(("budget", budget))
    return report


@pytest.fixture(scope="session")
def class_report_session(workdir, released, class_plan, snapshot, robustness_future, course_future):
    """(report, seconds). (Starts the robustness and course runs first: they spend much of their time waiting.)"""
    start = time.monotonic()
    subs = workdir / "submissions-class"
    for ch in snapshot.values():
        rel = nbformat.read(released[ch.id], as_version=4)
        for sid, sources in class_plan[ch.id]["students"].items():
            _write(student.substitute(rel, sources), subs / sid / ch.id / released[ch.id].name)
    report = grade.grade(
        subs, list(snapshot.values()), course_dir=workdir / "grading", timeout=TIMEOUT_CLASS, jobs=2, log=_quiet,
        protect=(),  # other checkouts' edits are not a student's; the protection is tested on its own
    )
    return report, time.monotonic() - start


def _copy_course(workdir, name) -> pathlib.Path:
    """A copy of the class's course directory (sources, releases, gradebook), so that runs do not share files."""
    dest = workdir / name
    if not dest.exists():
        shutil.copytree(workdir / "grading", dest, ignore=shutil.ignore_patterns("reports", "autograded", "feedback"))
    return dest


def _quiet(*_):
    pass


@pytest.fixture(scope="session")
def robustness_report(robustness_future) -> grade.Report:
    return robustness_future.result()


@pytest.fixture(scope="session")
def robustness_future(workdir, released, snapshot):
    """Attacks (fixture 2), accidents and bad code (fixture 1), graded with a short time limit in a thread of its
    own, so that it overlaps the class run (it spends much of its time waiting for time limits)."""
    ch1, ch2 = snapshot["fixture_1"], snapshot["fixture_2"]
    parsed1 = notebook.read(ch1.path)
    ref1, mut1 = _support.reference(parsed1), _support.mutants_of(parsed1)
    r1 = nbformat.read(released["fixture_1"], as_version=4)
    r2 = nbformat.read(released["fixture_2"], as_version=4)
    files = {f"{sid}/{ch2.path.name}": nb for sid, nb in scenarios.attack_notebooks(r2).items()}
    files.update({f"{sid}/{ch1.path.name}": nb for sid, nb in scenarios.accident_notebooks(r1, ref1).items()})
    files.update(scenarios.robustness_files(r1, ref1, mut1))
    subs = workdir / "submissions-robust"
    scenarios.write(files, subs)
    course_dir = _copy_course(workdir, "grading-robust")
    pool = concurrent.futures.ThreadPoolExecutor(1)
    future = pool.submit(
        grade.grade, subs, [ch1, ch2], course_dir=course_dir, timeout=TIMEOUT_ROBUST, jobs=2, log=_quiet, protect=()
    )
    yield future
    pool.shutdown(wait=True, cancel_futures=True)


@pytest.fixture(scope="session")
def course_runs(course_future):
    """(course directory, [report of batch 1, report of batch 2, the exception batch 3 raised])."""
    return course_future.result()


@pytest.fixture(scope="session")
def course_future(workdir, released, snapshot):
    """A small course graded in three batches into one course directory, in a thread of its own."""
    ch1 = snapshot["fixture_1"]
    parsed1 = notebook.read(ch1.path)
    ref1, mut1 = _support.reference(parsed1), _support.mutants_of(parsed1)
    r1 = nbformat.read(released["fixture_1"], as_version=4)
    course_dir = _copy_course(workdir, "grading-course")
    (course_dir / "roster.csv").write_text(scenarios.ROSTER)
    (course_dir / "course.yml").write_text(scenarios.COURSE_YML)
    protected = workdir / "protected_library.py"
    protected.write_text("# a file the student's code must not change\n")
    batches = scenarios.course_batches(r1, ref1, mut1, protected)

    def run():
        reports = []
        for k, files in enumerate(batches):
            subs = workdir / f"course-batch-{k + 1}"
            scenarios.write(files, subs)
            try:
                reports.append(grade.grade(subs, [ch1], course_dir=course_dir, timeout=TIMEOUT_ROBUST, jobs=2,
                                           log=_quiet, protect=[protected]))
            except grade.LibraryChanged as exc:
                reports.append(exc)
        return course_dir, reports

    pool = concurrent.futures.ThreadPoolExecutor(1)
    future = pool.submit(run)
    yield future
    pool.shutdown(wait=True, cancel_futures=True)
