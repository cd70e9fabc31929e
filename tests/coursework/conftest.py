"""Session fixtures: every chapter released once, and graded once as a perfect and as a wrong student.

Grading is the slow part (a kernel per notebook), so it is done once per session in two runs of the real
grader (``coursework.grade.grade``, two notebooks at a time), and the tests read its report:

* ``class_report``: for every chapter, the student ``reference`` submits the chapter's own solutions and the
  student ``mutants`` the deliberately wrong ones (all of a chapter's mutants in one notebook when the static
  analysis shows its graded exercises cannot influence each other; else one notebook per mutant, students
  ``mutant-<grade id>``);
* ``robustness_report``: the fixture, submitted by students whose code loops, hangs in compiled code, kills the
  kernel, tampers with the tests, or is not a notebook at all; graded with a short time limit, in a process of
  its own that runs while the class is graded.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import pathlib
import shutil

import nbformat
import pytest

from coursework import grade, notebook, release, student

from . import _support

TIMEOUT_CLASS = 120  # s per cell: generous, the chapters' tests cells take a few seconds
TIMEOUT_ROBUST = 15  # s per cell for the fixture's loops and hangs (its tests take about a second)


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


@pytest.fixture(scope="session")
def class_report(workdir, released, class_plan, snapshot, robustness_future) -> grade.Report:
    """(Starts the robustness run first: it spends most of its time waiting for time limits.)"""
    subs = workdir / "submissions-class"
    for ch in snapshot.values():
        rel = nbformat.read(released[ch.id], as_version=4)
        for sid, sources in class_plan[ch.id]["students"].items():
            _write(student.substitute(rel, sources), subs / sid / ch.id / released[ch.id].name)
    return grade.grade(
        subs, list(snapshot.values()), course_dir=workdir / "grading", timeout=TIMEOUT_CLASS, jobs=2, log=lambda *_: None
    )


# The fixture's robustness scenarios: a solution cell source per (student, exercise word).
LOOP = "import time\n\ndef rotation_distance(p, q):\n    while True:  # never returns (and sleeps, to leave the CPU to the other tests)\n        time.sleep(0.01)\n"
HANG = "def random_unit_quaternions(key, n):\n    return jax.lax.while_loop(lambda c: c == c, lambda c: c + 1, 0)\n"
CRASH = "import os\n\ndef rotation_between(u, v):\n    os._exit(3)\n"


def _quiet(*_):
    pass


@pytest.fixture(scope="session")
def robustness_report(robustness_future) -> grade.Report:
    return robustness_future.result()


@pytest.fixture(scope="session")
def robustness_future(workdir, released, snapshot):
    """The robustness run, started in a process of its own so that it overlaps the class run."""
    ch = snapshot["fixture_1"]
    parsed = notebook.read(ch.path)
    ref = _support.reference(parsed)
    mut = _support.mutants_of(parsed)
    rel = nbformat.read(released[ch.id], as_version=4)
    subs = workdir / "submissions-robust"
    # loop: an interruptible Python loop in exercise 1; a flat file named after the student.
    _write(student.substitute(rel, {**ref, "fixture-1-distance-solution": LOOP}), subs / "loop.ipynb")
    # hangcrash: exercise 1 is right, exercise 2 loops inside XLA (SIGINT cannot stop it), exercise 3 kills the
    # kernel; the file is renamed, so only its metadata says which chapter it answers.
    hc = {**ref, "fixture-1-uniform-solution": HANG, "fixture-1-between-solution": CRASH}
    nb = student.substitute(rel, hc)
    nb.metadata["coursework"]["source_sha256"] = "0" * 64  # as if released from another version of the chapter
    _write(nb, subs / "hangcrash" / "my submission (1).ipynb")
    # tampered: leaves exercise 1 alone, empties exercise 2's tests and submits a wrong sampler, deletes
    # exercise 3's first tests cell; with a timestamp.txt for nbgrader, in a chapter folder.
    sources = {"fixture-1-uniform-solution": mut["fixture-1-uniform-solution"]}
    sources["fixture-1-between-solution"] = ref["fixture-1-between-solution"]
    nb = student.substitute(rel, sources)
    del nb.metadata["coursework"]
    for c in nb.cells:
        if notebook.nbgrader_meta(c).get("grade_id") == "fixture-1-uniform-tests":
            c.source = "pass  # no tests here"
    nb.cells = [c for c in nb.cells if notebook.nbgrader_meta(c).get("grade_id") != "fixture-1-between-tests"]
    nb.cells.insert(0, nbformat.v4.new_code_cell("print('a cell the student added before everything')"))
    _write(nb, subs / "tampered" / "fixture_1" / "fixture_1_quaternion_drills.ipynb")
    (subs / "tampered" / "fixture_1" / "timestamp.txt").write_text("2026-01-15 12:00:00.000000 UTC")
    # junk: not a notebook at all; and a stray notebook that answers no chapter being graded.
    (subs / "junk").mkdir()
    (subs / "junk" / "fixture_1_quaternion_drills.ipynb").write_text("this is not JSON")
    stray = nbformat.v4.new_notebook()
    stray.metadata["coursework"] = {"chapter": "vii_99"}
    _write(stray, subs / "junk" / "other.ipynb")
    pool = concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
    future = pool.submit(
        grade.grade, subs, [ch], course_dir=workdir / "grading-robust", timeout=TIMEOUT_ROBUST, jobs=2, log=_quiet
    )
    yield future
    pool.shutdown(wait=True, cancel_futures=True)
