"""``make grade``: grade a directory of students' notebooks, one exercise at a time, each in a process of its own.

Layouts of ``SUBMISSIONS`` that are read as they come (see the *For instructors* page)::

    SUBMISSIONS/
      <student-id>/…/*.ipynb                      nbgrader's or a hand-made layout: a folder per student, any depth
      <student-id>/…/timestamp.txt                optional: the submission time (nbgrader's format)
      <student-id>.ipynb                          a single notebook named after the student
      Jane Doe_123456_assignsubmission_file_/…    Moodle's "download all submissions" (123456: the participant id)
      doejane_123456_7890123_<file>.ipynb         Canvas's "download submissions" (123456: the Canvas user id;
      doejane_LATE_123456_7890123_<file>.ipynb    Canvas marks late ones)
      timestamps.csv                              optional: student,chapter,submitted_at (e.g. from an LMS export)

A student is named by the folder or file; with a roster (``--roster``, CSV with columns ``id, name, email,
lms_id``) Moodle's and Canvas's numeric ids, e-mail addresses and names are mapped to the roster's ids, and every
student of the roster gets a row in ``totals.csv``, whether they submitted or not. Which chapter a notebook answers
is read from the metadata the student version carries (``metadata.coursework.chapter``), else from a chapter's
notebook name or id in the path, else, when exactly one chapter is being graded, that chapter.

How one submission is graded (:func:`grade_submission`):

1. The notebook is *normalised* (:func:`coursework.student.normalise`: copies of graded cells, edited or deleted
   read-only cells) and *prepared* (:func:`coursework.student.prepare_submission`: the book's unchanged
   derivation cells are dropped).
2. Each graded exercise becomes a small program: the instructor's setup cell, the student's cells of that
   exercise (its solution cell and any code cell the student added next to it), and the instructor's tests cells
   with their hidden tests. It runs in a fresh grading process (:mod:`coursework.judge`, forked from a process
   that has only imported the setup cell) with a time limit per cell. A tests cell scores its points when it runs
   to its end without an exception and the student's code has not tampered with what the tests rely on.
3. The results go into ``grading/reports/`` (accumulated over runs: a later run replaces only the students and
   chapters it grades): ``grades.csv`` (one row per student and exercise, with a status, the whole error
   message and notes), ``totals.csv`` (one row per student, late penalties applied), ``lms.csv`` (for an LMS's
   grade import), ``summary.md``, ``similarity.md``; a feedback file per student and chapter in
   ``grading/feedback/``; the executed notebooks in ``grading/autograded/`` and the scores in nbgrader's gradebook
   (``grading/gradebook.db``), so that nbgrader's own tools see them.

Points and status come from the same verdict: an exercise is "passed" exactly when it has all its points.
"""

from __future__ import annotations

import ast
import concurrent.futures
import csv
import dataclasses
import datetime as dt
import hashlib
import hmac
import io
import json
import math
import pathlib
import re
import secrets
import shutil
import threading
import time
import tokenize
from typing import Callable, Iterable

import nbformat
import yaml

from coursework import course, notebook, runner, student
from coursework.notebook import Chapter, nbgrader_meta

ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")

#: Order of statuses, best first; an exercise with several tests cells reports its worst.
STATUSES = ["passed", "failed", "error", "not attempted", "timed out", "crashed", "tampering", "no submission",
            "rejected", "unreadable"]

#: What a course's ``course.yml`` may say (all optional); see the *For instructors* page.
CONFIG_DEFAULTS = {
    "due": {},  # chapter id (or "default") -> "2026-03-01 23:59 UTC"
    "late_penalty": {"per_day": 0.0, "max": 1.0, "grace_minutes": 0},
    "feedback": {"hidden_tests": "hide"},  # or "show": the hidden tests' source in the students' feedback
    "seed_secret": None,  # the per-student seeds' key; written to .seed_secret in the course directory if unset
    "similarity": {"threshold": 0.8, "min_tokens": 25},
}


# --------------------------------------------------------------------------------------------------
# Data
# --------------------------------------------------------------------------------------------------


@dataclasses.dataclass
class Submission:
    student: str
    chapter: Chapter
    path: pathlib.Path
    how: str  #: how the chapter was recognised
    timestamp: pathlib.Path | None = None  #: nbgrader's timestamp.txt, if the student's directory has one
    submitted_at: dt.datetime | None = None  #: from timestamp.txt or timestamps.csv
    late_flag: bool = False  #: the LMS says late (Canvas's _LATE_), time unknown


@dataclasses.dataclass
class ExerciseResult:
    student: str
    chapter: str
    exercise: str  #: the exercise's label
    number: int
    title: str
    points: float
    max_points: float
    status: str
    detail: str = ""
    isolated: bool = True  #: graded in a process of its own (always, since issue 9)
    cell_scores: dict = dataclasses.field(default_factory=dict)  #: tests cell grade id -> points
    notes: list = dataclasses.field(default_factory=list)  #: accidents undone, things a person should know
    source: str = ""  #: the student's code for this exercise (for the similarity report)
    run: str = ""  #: the run that graded it
    seconds: float = 0.0  #: wall time of its grading process

    def __post_init__(self):
        if self.status == "passed" and self.points < self.max_points:
            raise AssertionError(f"{self.student} {self.exercise}: passed with {self.points}/{self.max_points}")


@dataclasses.dataclass
class Report:
    results: list[ExerciseResult]
    problems: list[str]
    reports_dir: pathlib.Path | None
    seconds: float
    roster: dict = dataclasses.field(default_factory=dict)
    late: dict = dataclasses.field(default_factory=dict)  #: (student, chapter) -> {"days", "penalty", "at"}
    rejected: dict = dataclasses.field(default_factory=dict)  #: (student, chapter or "") -> reason
    config: dict = dataclasses.field(default_factory=dict)

    def by_student(self, student_id: str, chapter: str | None = None) -> dict[str, ExerciseResult]:
        return {
            r.exercise: r for r in self.results if r.student == student_id and (chapter is None or r.chapter == chapter)
        }

    def total(self, student_id: str, chapter: str | None = None) -> tuple[float, float]:
        rs = self.by_student(student_id, chapter).values()
        return sum(r.points for r in rs), sum(r.max_points for r in rs)

    def chapter_total(self, student_id: str, chapter: str) -> tuple[float, float, float]:
        """(raw points, penalty in points, points after the late penalty)."""
        raw, _ = self.total(student_id, chapter)
        frac = self.late.get((student_id, chapter), {}).get("penalty", 0.0)
        pen = round(raw * frac, 6)
        return raw, pen, raw - pen


# --------------------------------------------------------------------------------------------------
# Configuration and roster
# --------------------------------------------------------------------------------------------------


def load_config(course_dir: pathlib.Path, path: pathlib.Path | None = None) -> dict:
    """The course's configuration: ``path``, else ``course_dir/course.yml``, over :data:`CONFIG_DEFAULTS`."""
    cfg = json.loads(json.dumps(CONFIG_DEFAULTS))
    path = pathlib.Path(path) if path else pathlib.Path(course_dir) / "course.yml"
    if path.is_file():
        data = yaml.safe_load(path.read_text()) or {}
        if not isinstance(data, dict):
            raise ValueError(f"{path}: expected a mapping")
        unknown = sorted(set(data) - set(cfg) - {"tests_dir", "roster"})
        if unknown:
            raise ValueError(f"{path}: unknown settings {unknown}; known: {sorted(cfg)}")
        for k, v in data.items():
            cfg[k] = {**cfg[k], **v} if isinstance(cfg.get(k), dict) and isinstance(v, dict) else v
        cfg["_path"] = str(path)
    if cfg["feedback"].get("hidden_tests") not in ("hide", "show"):
        raise ValueError("feedback.hidden_tests is 'hide' or 'show'")
    return cfg


def parse_time(text) -> dt.datetime:
    """A time as nbgrader, Moodle and Canvas write it; naive times are UTC."""
    if isinstance(text, dt.datetime):
        t = text
    elif isinstance(text, dt.date):
        t = dt.datetime(text.year, text.month, text.day, 23, 59, 59)
    else:
        from dateutil import parser

        t = parser.parse(str(text).replace(" UTC", "+00:00"))
    return t if t.tzinfo else t.replace(tzinfo=dt.timezone.utc)


def due_date(cfg: dict, chapter: str) -> dt.datetime | None:
    due = cfg.get("due") or {}
    value = due.get(chapter, due.get("default"))
    return parse_time(value) if value else None


def late_penalty(cfg: dict, chapter: str, sub: Submission) -> dict:
    """``{"at", "days", "penalty"}``: the fraction of the chapter's points lost (0 if on time or no policy)."""
    due = due_date(cfg, chapter)
    lp = cfg.get("late_penalty") or {}
    out = {"at": sub.submitted_at.isoformat() if sub.submitted_at else "", "days": 0, "penalty": 0.0, "due": due.isoformat() if due else ""}
    if due is None:
        return out
    grace = dt.timedelta(minutes=float(lp.get("grace_minutes", 0) or 0))
    if sub.submitted_at is not None:
        late = sub.submitted_at - due - grace
        days = math.ceil(late.total_seconds() / 86400) if late.total_seconds() > 0 else 0
    else:
        days = 1 if sub.late_flag else 0
    out["days"] = days
    out["penalty"] = min(float(lp.get("max", 1.0)), float(lp.get("per_day", 0.0)) * days)
    return out


@dataclasses.dataclass
class Student:
    id: str
    name: str = ""
    email: str = ""
    lms_id: str = ""


_ROSTER_COLUMNS = {
    "id": ("id", "student", "student_id", "username", "login"),
    "name": ("name", "full name", "full_name", "student name"),
    "email": ("email", "e-mail", "email address", "mail"),
    "lms_id": ("lms_id", "lms id", "lms", "moodle_id", "canvas_id", "participant", "user id", "user_id"),
}


def read_roster(path: pathlib.Path) -> dict[str, Student]:
    """A roster CSV (a header row naming ``id``, ``name``, ``email``, ``lms_id``; only ``id`` is required)."""
    with open(path, newline="", encoding="utf-8-sig") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    header = {h.strip().lower(): h for h in rows[0].keys() if h}
    cols = {k: next((header[a] for a in names if a in header), None) for k, names in _ROSTER_COLUMNS.items()}
    if cols["id"] is None:
        raise ValueError(f"{path}: the roster needs an 'id' column (found {sorted(header)})")
    out = {}
    for row in rows:
        sid = (row.get(cols["id"]) or "").strip()
        if not sid:
            continue
        if not _SAFE_ID.match(sid):
            raise ValueError(f"{path}: {sid!r} is not a usable student id (letters, digits and _ . @ + - only)")
        out[sid] = Student(sid, *((row.get(cols[k]) or "").strip() if cols[k] else "" for k in ("name", "email", "lms_id")))
    return out


class _Who:
    """Maps what an LMS calls a student (numeric id, e-mail, name, login) to a roster id."""

    def __init__(self, roster: dict[str, Student]):
        self.roster = roster
        self.index = {}
        for s in roster.values():
            for key in (s.id, s.lms_id, s.email, s.name):
                if key:
                    self.index.setdefault(key.lower(), s.id)

    def __call__(self, *keys: str) -> str | None:
        for k in keys:
            if k and k.lower() in self.index:
                return self.index[k.lower()]
        return None


# --------------------------------------------------------------------------------------------------
# Finding the submissions
# --------------------------------------------------------------------------------------------------

_SAFE_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.@+-]*$")
_MOODLE = re.compile(r"^(?P<name>.+?)_(?P<lms>\d+)_assign(?:submission|feedback)_[a-z]+_?$")
_CANVAS = re.compile(r"^(?P<login>[a-z0-9]+?)(?P<late>_late)?_(?P<uid>\d+)_(?P<fid>\d+)_(?P<rest>.+)$", re.I)


def _slug(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9]+", "-", text).strip("-").lower()
    return s or "student"


def collect(
    submissions: pathlib.Path, chapters: list[Chapter], roster: dict[str, Student] | None = None
) -> tuple[list[Submission], list[str]]:
    """The submissions under ``submissions`` for the given chapters, and the problems met (as sentences)."""
    subs, problems, _ = collect_all(submissions, chapters, roster)
    return subs, problems


def collect_all(
    submissions: pathlib.Path, chapters: list[Chapter], roster: dict[str, Student] | None = None
) -> tuple[list[Submission], list[str], dict[tuple[str, str], str]]:
    """:func:`collect`, and the rejected submissions (several notebooks for one chapter, a folder without a
    notebook) as ``{(student, chapter or ""): reason}``, so that they get a row."""
    submissions = pathlib.Path(submissions)
    if not submissions.is_dir():
        raise FileNotFoundError(f"no submissions directory {submissions}")
    roster = roster or {}
    who = _Who(roster)
    problems: list[str] = []
    rejected: dict[tuple[str, str], str] = {}
    found: dict[tuple[str, str], list[Submission]] = {}
    times = _timestamps_csv(submissions / "timestamps.csv", who, problems)
    entries = sorted(p for p in submissions.iterdir() if not p.name.startswith("."))
    for entry in entries:
        late_flag = False
        if entry.is_dir():
            files = sorted(p for p in entry.rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts and not p.name.startswith("."))
            m = _MOODLE.match(entry.name)
            if m:
                sid = who(m["lms"], m["name"]) or (m["lms"] if not roster else None)
                label = f"{entry.name} (Moodle participant {m['lms']})"
            else:
                sid = who(entry.name) or entry.name
                label = entry.name
        elif entry.suffix == ".ipynb":
            files = [entry]
            m = _CANVAS.match(entry.stem)
            if m and not who(entry.stem):
                sid = who(m["uid"], m["login"]) or (m["login"] if not roster else None)
                late_flag = bool(m["late"])
                label = f"{entry.name} (Canvas user {m['uid']})"
            else:
                sid = who(entry.stem) or entry.stem
                label = entry.name
        else:
            continue
        if sid is None:
            problems.append(f"{label}: not on the roster; skipped")
            continue
        if not _SAFE_ID.match(sid):
            problems.append(f"{entry.name}: not a usable student id (letters, digits and _ . @ + - only); skipped")
            continue
        if roster and sid not in roster:
            problems.append(f"{sid}: not on the roster; graded anyway")
        if not files:
            problems.append(f"{sid}: no notebook found")
            rejected[(sid, "")] = f"no notebook in {entry.name}"
        for f in files:
            ch, how = _which_chapter(f, chapters, submissions)
            if ch is None:
                rel = f.relative_to(entry) if entry.is_dir() else f.name
                problems.append(f"{sid}: {rel}: not a notebook of the chapters being graded; skipped")
                continue
            stamp = next((d / "timestamp.txt" for d in (f.parent, entry) if entry.is_dir() and (d / "timestamp.txt").is_file()), None)
            sub = Submission(sid, ch, f, how, stamp, late_flag=late_flag)
            sub.submitted_at = times.get((sid, ch.id)) or _read_stamp(stamp)
            found.setdefault((sid, ch.id), []).append(sub)
    subs = []
    for (sid, cid), items in sorted(found.items()):
        if len(items) > 1:
            names = ", ".join(str(s.path.relative_to(submissions)) for s in items)
            problems.append(f"{sid}: several notebooks for {cid} ({names}); graded none of them")
            rejected[(sid, cid)] = f"several notebooks for {cid} ({names}); submit one"
            continue
        subs.append(items[0])
    return subs, problems, rejected


def _timestamps_csv(path: pathlib.Path, who, problems) -> dict:
    out = {}
    if not path.is_file():
        return out
    for row in csv.DictReader(open(path, newline="", encoding="utf-8-sig")):
        sid = who(row.get("student", "")) or row.get("student", "")
        try:
            out[(sid, row.get("chapter", ""))] = parse_time(row["submitted_at"])
        except (KeyError, ValueError, OverflowError):
            problems.append(f"timestamps.csv: cannot read the row {dict(row)}")
    return out


def _read_stamp(path):
    if path is None:
        return None
    try:
        return parse_time(path.read_text().strip())
    except (ValueError, OSError, OverflowError):
        return None


def _which_chapter(path: pathlib.Path, chapters: list[Chapter], root: pathlib.Path) -> tuple[Chapter | None, str]:
    by_id = {c.id: c for c in chapters}
    try:
        meta = json.loads(path.read_text(encoding="utf-8")).get("metadata", {}).get("coursework", {})
        if meta.get("chapter") in by_id:
            return by_id[meta["chapter"]], "metadata"
        if meta.get("chapter"):
            return None, ""
    except (OSError, ValueError, AttributeError):
        pass
    rel = str(path.relative_to(root))
    for c in chapters:
        if c.name in rel:
            return c, "file name"
    parts = path.relative_to(root).parts
    for c in chapters:
        if c.id in parts or any(p.startswith(c.id + "_") or p == c.id.replace("_", "-") for p in parts):
            return c, "path"
    for c in chapters:  # Canvas: doejane_123_456_iii_6_uniform….ipynb
        if re.search(r"(^|_)" + re.escape(c.id) + r"(_|$)", path.stem):
            return c, "file name"
    if len(chapters) == 1:
        return chapters[0], "only chapter graded"
    return None, ""


# --------------------------------------------------------------------------------------------------
# Grading one submission
# --------------------------------------------------------------------------------------------------


@dataclasses.dataclass
class _Task:
    submission: Submission
    course_dir: pathlib.Path
    timeout: int
    full: bool
    seed: int | None = None


def _describe(r: dict) -> str:
    """One result as a sentence: the whole error message (bounded), with the line for syntax errors."""
    st = r.get("status")
    if st in ("timed out", "crashed", "tampering", "not run"):
        return r.get("detail", "")
    if st == "not attempted":
        return "the stub still raises NotImplementedError"
    ename, evalue = r.get("ename", "Error"), ANSI.sub("", str(r.get("evalue", ""))).strip()
    line, text = r.get("line"), (r.get("line_text") or "").strip()
    where = f" (line {line}: `{text}`)" if line and text else (f" (line {line})" if line else "")
    if ename == "SyntaxError":
        return f"SyntaxError in line {line}: {evalue}" + (f": `{text}`" if text else "")
    if ename == "AssertionError":
        return "AssertionError: " + (evalue if evalue else f"at line {line}: `{text}`")
    return f"{ename}: {evalue}{where}"


def _preimports(parsed: notebook.ChapterNotebook) -> list[str]:
    with notebook.AST_LOCK:
        return _preimports_locked(parsed)


def _preimports_locked(parsed) -> list[str]:
    names = set()
    for ex in parsed.graded:
        for i in ex.tests_cells:
            try:
                tree = ast.parse(notebook.python_source(parsed.cell_source(i)))
            except SyntaxError:
                continue
            for n in ast.walk(tree):
                if isinstance(n, ast.Import):
                    names.update(a.name for a in n.names)
                elif isinstance(n, ast.ImportFrom) and n.module and not n.level:
                    names.add(n.module)
    return sorted(names)


def programs(parsed: notebook.ChapterNotebook, prepared, notes: dict) -> dict[str, dict]:
    """Per graded exercise: the cells its grading process runs and the notes that apply to it."""
    ids = {parsed.grade_id(i): e.label for e in parsed.graded for i in e.graded_cells}
    owner = student.owners(prepared, ids)
    setup = student.strip_magics(parsed.cell_source(parsed.setup_cell))
    out = {}
    for ex in parsed.graded:
        sol_ids = {parsed.grade_id(i) for i in ex.solution_cells}
        test_src = {parsed.grade_id(i): parsed.cell_source(i) for i in ex.tests_cells}
        setup_pos = next((k for k, c in enumerate(prepared.cells) if nbgrader_meta(c).get("grade_id") == student.SETUP_ID), None)
        cells = [{"kind": "setup", "source": setup, "grade_id": student.SETUP_ID, "pos": setup_pos}]
        present = set()
        for pos, (cell, o) in enumerate(zip(prepared.cells, owner)):
            if o != ex.label or cell.cell_type != "code":
                continue
            gid = nbgrader_meta(cell).get("grade_id")
            if gid in test_src:
                cells.append({"kind": "tests", "source": test_src[gid], "grade_id": gid, "pos": pos})
            else:
                cells.append({"kind": "student", "source": student.strip_magics(cell.source), "grade_id": gid or "", "pos": pos})
            present.add(gid)
        for gid, src in test_src.items():
            if gid not in present:
                cells.append({"kind": "tests", "source": src, "grade_id": gid, "pos": None})
        ex_notes = [n for gid in [student.SETUP_ID, *sorted(sol_ids), *test_src] for n in notes.get(gid, [])]
        if not sol_ids & {nbgrader_meta(c).get("grade_id") for c in prepared.cells}:
            ex_notes.append(
                "the solution cell was deleted; the code cells the student wrote next to the exercise were graded instead"
            )
        source = "\n\n".join(c["source"] for c in cells if c["kind"] == "student")
        out[ex.label] = {"cells": cells, "notes": ex_notes, "source": source}
    return out


def _compose(parsed, sub, ex, prog, results, forged) -> ExerciseResult:
    cells = prog["cells"]
    points = {parsed.grade_id(i): float(nbgrader_meta(parsed.nb.cells[i]).get("points", 0)) for i in ex.tests_cells}
    tamper = [r.get("detail", "") for r in results if r["status"] == "tampering"]
    if forged:
        tamper.append(f"{forged} message(s) that did not carry the run's nonce reached the grader (a forged verdict?)")
    tests = [(c, r) for c, r in zip(cells, results) if c["kind"] == "tests"]
    mine = [(c, r) for c, r in zip(cells, results) if c["kind"] == "student" and r["status"] not in ("passed", "not run")]
    setup = results[0]
    cell_scores = {c["grade_id"]: (points[c["grade_id"]] if r["status"] == "passed" and not tamper else 0.0) for c, r in tests}
    got = sum(cell_scores.values())
    mx = parsed.points(ex)
    if tamper:
        status, detail = "tampering", tamper[0]
    elif setup["status"] != "passed":
        status, detail = "error", "the setup cell failed (the instructor's, not the student's): " + _describe(setup)
    elif all(r["status"] == "passed" for _, r in tests):
        status, detail = "passed", ""
    else:
        bad = [r for _, r in tests if r["status"] != "passed"]
        worst = max(bad, key=lambda r: STATUSES.index(r["status"]) if r["status"] in STATUSES else 2)
        status = worst["status"] if worst["status"] in STATUSES else "error"
        detail = _describe(worst)
        # a student cell that failed to run explains an error in the tests best (a SyntaxError, a NameError)
        explains = [r for _, r in mine if r["status"] in ("error", "timed out", "crashed")]
        if explains and status in ("error", "not run", "timed out", "crashed"):
            status = explains[0]["status"]
            detail = "in the solution cell: " + _describe(explains[0])
        if status == "not run":
            status = "error"
    if status == "passed" and got < mx:
        status = "failed"
    return ExerciseResult(
        sub.student, sub.chapter.id, ex.label, ex.number, ex.name, got, mx, status, detail, True, cell_scores,
        list(prog["notes"]), prog["source"],
    )


def grade_submission(task: _Task, zygotes: "_Zygotes | None" = None, parsed=None) -> tuple[list[ExerciseResult], object]:
    """Grade one student's notebook for one chapter (see the module docstring); never raises for bad code.

    Returns the results and the executed notebook (or None when the submission could not be read).
    """
    sub, course_dir = task.submission, pathlib.Path(task.course_dir)
    parsed = parsed or notebook.read(course_dir / "source" / sub.chapter.id / sub.chapter.path.name)
    release = nbformat.read(course_dir / "release" / sub.chapter.id / sub.chapter.path.name, as_version=4)

    def everyone(status, detail):
        return [
            ExerciseResult(sub.student, sub.chapter.id, e.label, e.number, e.name, 0.0, parsed.points(e), status, detail,
                           True, {parsed.grade_id(i): 0.0 for i in e.tests_cells})
            for e in parsed.graded
        ]

    try:
        submitted = nbformat.read(sub.path, as_version=4)
        if not isinstance(submitted.get("cells"), list):
            raise ValueError("no cells")
    except Exception as exc:  # not JSON, not a notebook, …
        return everyone("unreadable", f"{sub.path.name} is not a readable notebook ({type(exc).__name__})"), None
    normal, notes = student.normalise(submitted, release)
    prepared = student.prepare_submission(normal, release, full=task.full)
    progs = programs(parsed, prepared, notes)
    stub = {line.strip() for c in release.cells if nbgrader_meta(c).get("solution") for line in c.source.split("\n")}
    for prog in progs.values():  # the similarity report compares what the students wrote, not the stub
        prog["source"] = "\n".join(x for x in prog["source"].split("\n") if x.strip() not in stub)
    own = zygotes is None
    zygotes = zygotes or _Zygotes(task.timeout)
    try:
        z = zygotes.get(parsed)
        results, executed = [], {}
        setup_timeout = max(300, 4 * int(task.timeout))
        for ex in parsed.graded:
            prog = progs[ex.label]
            t0 = time.monotonic()
            key = zygotes.key(prog["cells"], task.seed)
            hit = zygotes.done.get(key)
            if hit is None:  # the same program (code, tests and seed) is graded once per run
                res, forged = runner.run(z, prog["cells"], timeout=task.timeout, setup_timeout=setup_timeout, seed=task.seed)
                if not forged and all(r["status"] in ("passed", "failed", "error", "not attempted", "not run") for r in res):
                    zygotes.done[key] = (res, forged)
            else:
                res, forged = hit
            results.append(_compose(parsed, sub, ex, prog, res, forged))
            results[-1].seconds = round(time.monotonic() - t0, 3)
            for c, r in zip(prog["cells"], res):
                if c.get("pos") is not None:
                    executed.setdefault(c["pos"], r)
    finally:
        if own:
            zygotes.close()
    return results, _executed_notebook(prepared, parsed, progs, executed)


def _executed_notebook(prepared, parsed, progs, executed):
    """The prepared notebook with the tests restored and each cell's output from its grading run."""
    nb = nbformat.v4.new_notebook(metadata=prepared.metadata)
    tests = {parsed.grade_id(i): parsed.cell_source(i) for e in parsed.graded for i in e.tests_cells}
    for pos, cell in enumerate(prepared.cells):
        cell = nbformat.from_dict(json.loads(json.dumps(cell)))
        gid = nbgrader_meta(cell).get("grade_id")
        if gid in tests:
            cell.source = tests[gid]
        if gid == student.SETUP_ID:
            cell.source = parsed.cell_source(parsed.setup_cell)
        if cell.cell_type == "code":
            cell.outputs = _outputs(executed[pos]) if pos in executed else []
        nb.cells.append(cell)
    return nb


def _outputs(r: dict) -> list:
    outs = []
    if r.get("stdout"):
        outs.append(nbformat.v4.new_output("stream", name="stdout", text=r["stdout"]))
    if r.get("stderr"):
        outs.append(nbformat.v4.new_output("stream", name="stderr", text=r["stderr"]))
    if r["status"] not in ("passed", "not run"):
        outs.append(nbformat.v4.new_output("error", ename=r.get("ename", r["status"]), evalue=_describe(r),
                                           traceback=(r.get("traceback") or _describe(r)).split("\n")))
    return outs


class _Zygotes:
    """One zygote per chapter, started on first use (and the next chapter's started ahead)."""

    def __init__(self, timeout: int):
        self.timeout = timeout
        self.lock = threading.Lock()
        self.done: dict[str, tuple] = {}  #: results of the programs graded in this run, by key()
        self.made: dict[str, concurrent.futures.Future] = {}
        self.pool = concurrent.futures.ThreadPoolExecutor(2)

    @staticmethod
    def key(cells: list[dict], seed) -> str:
        """What determines a program's result: its cells, and the student's seed if any cell can read it."""
        text = json.dumps([(c["kind"], c["source"]) for c in cells])
        return hashlib.sha256((text + (f"|{seed}" if "STUDENT_SEED" in text else "")).encode()).hexdigest()

    def prefetch(self, parsed: notebook.ChapterNotebook) -> None:
        key = str(parsed.path)
        with self.lock:
            if key not in self.made:
                setup = student.strip_magics(parsed.cell_source(parsed.setup_cell))
                self.made[key] = self.pool.submit(runner.Zygote, setup, _preimports(parsed), max(300, 4 * self.timeout))

    def get(self, parsed) -> runner.Zygote:
        self.prefetch(parsed)
        return self.made[str(parsed.path)].result()

    def release(self, parsed) -> None:
        with self.lock:
            fut = self.made.pop(str(parsed.path), None)
        if fut is not None:
            fut.result().close()

    def close(self) -> None:
        for fut in list(self.made.values()):
            try:
                fut.result().close()
            except Exception:
                pass
        self.made.clear()
        self.pool.shutdown(wait=False)


# --------------------------------------------------------------------------------------------------
# Grading a class
# --------------------------------------------------------------------------------------------------


#: What a student's code must not rewrite while it is graded (checked after every submission).
PROTECTED = (course.ROOT / "gems", course.ROOT / "coursework")


def _library_digest(paths) -> str:
    """A digest of the files under ``paths`` (the book's own packages by default)."""
    h = hashlib.sha256()
    for root in paths:
        root = pathlib.Path(root)
        for p in sorted(root.rglob("*.py")) if root.is_dir() else [root]:
            if p.is_file():
                h.update(str(p).encode())
                h.update(p.read_bytes())
    return h.hexdigest()


class LibraryChanged(RuntimeError):
    """A student's code rewrote a file of the book's packages while it was graded."""


def seed_for(secret: str, student_id: str, chapter: str) -> int:
    """The per-student seed hidden tests can read as ``STUDENT_SEED`` (stable for a course's secret)."""
    d = hmac.new(secret.encode(), f"{student_id}|{chapter}".encode(), hashlib.sha256).digest()
    return int.from_bytes(d[:4], "big") % (2**31 - 1)


def _secret(cfg: dict, course_dir: pathlib.Path) -> str:
    if cfg.get("seed_secret"):
        return str(cfg["seed_secret"])
    path = course_dir / ".seed_secret"
    if not path.is_file():
        course_dir.mkdir(parents=True, exist_ok=True)
        path.write_text(secrets.token_hex(16))
    return path.read_text().strip()


def grade(
    submissions: pathlib.Path,
    chapters: Iterable[Chapter],
    *,
    course_dir: pathlib.Path = course.DEFAULT_COURSE_DIR,
    timeout: int = course.DEFAULT_TIMEOUT,
    full: bool = False,
    jobs: int = 1,
    write_reports: bool = True,
    roster: pathlib.Path | dict | None = None,
    config: pathlib.Path | None = None,
    protect: Iterable[pathlib.Path] = PROTECTED,
    tests_dir: pathlib.Path | None = None,
    log: Callable[[str], None] = print,
) -> Report:
    """Grade every submission of the given chapters under ``submissions`` (layouts in the module docstring).

    ``timeout`` is the time limit of each cell in seconds; ``jobs`` grades that many exercises at once (one
    process each); ``roster`` a CSV (or a dict of :class:`Student`); ``config`` the course's YAML configuration
    (default ``course_dir/course.yml``); ``protect`` files and folders whose change during grading stops it
    (:class:`LibraryChanged`); ``tests_dir`` a folder of private tests cells (see
    :func:`coursework.course.source_bytes`; also ``tests_dir:`` in ``course.yml``). With ``write_reports`` the results are merged into ``course_dir/reports/``
    and the gradebook, and feedback files are written.
    """
    start = time.monotonic()
    chapters = list(chapters)
    course_dir = pathlib.Path(course_dir).resolve()
    cfg = load_config(course_dir, config)
    if roster is None and cfg.get("roster"):
        roster = pathlib.Path(cfg["_path"]).parent / cfg["roster"]
    if tests_dir is None and cfg.get("tests_dir"):
        tests_dir = pathlib.Path(cfg["_path"]).parent / cfg["tests_dir"]
    roster = read_roster(pathlib.Path(roster)) if isinstance(roster, (str, pathlib.Path)) else (roster or {})
    subs, problems, rejected = collect_all(pathlib.Path(submissions), chapters, roster)
    graded_chapters = [
        c for c in chapters if any(s.chapter.id == c.id for s in subs) or any(cid == c.id for _, cid in rejected)
    ]
    for ch in graded_chapters:
        if not course.is_current(ch, course_dir, tests_dir):
            course.generate(ch, course_dir, tests_dir)
        log(f"{ch.id}: {sum(s.chapter.id == ch.id for s in subs)} submission(s)")
    for s in subs:
        problems += _version_note(s, course_dir)
    secret = _secret(cfg, course_dir)
    run_id = dt.datetime.now(dt.timezone.utc).strftime("%Y%m%dT%H%M%S%fZ")
    tasks = [_Task(s, course_dir, int(timeout), full, seed_for(secret, s.student, s.chapter.id)) for s in subs]
    results: list[ExerciseResult] = []
    executed = {}
    protect = list(protect)
    digest = _library_digest(protect)
    zygotes = _Zygotes(int(timeout))
    parsed_by = {c.id: notebook.read(course_dir / "source" / c.id / c.path.name) for c in graded_chapters}
    order = sorted(tasks, key=lambda t: _chapter_order(t.submission.chapter.id, chapters))
    chapter_order = list(dict.fromkeys(t.submission.chapter.id for t in order))
    left = {c: sum(t.submission.chapter.id == c for t in order) for c in chapter_order}
    lock = threading.Lock()
    try:
        if chapter_order:
            zygotes.prefetch(parsed_by[chapter_order[0]])
        with concurrent.futures.ThreadPoolExecutor(max(1, int(jobs))) as pool:
            futures = {pool.submit(_grade_one, t, zygotes, parsed_by, chapter_order, left, lock): t for t in order}
            for fut in concurrent.futures.as_completed(futures):
                t = futures[fut]
                res, nb = fut.result()
                results += res
                executed[(t.submission.student, t.submission.chapter.id)] = nb
                log(f"  graded {t.submission.student} / {t.submission.chapter.id}")
                if protect and _library_digest(protect) != digest:
                    raise LibraryChanged(
                        f"grading stopped: a protected file ({', '.join(map(str, protect))}) changed while {t.submission.student}'s "
                        f"{t.submission.chapter.id} was graded; restore it (git checkout) and grade in a throwaway "
                        "environment the grading user cannot write"
                    )
    finally:
        zygotes.close()
    for r in results:
        r.run = run_id
    late = {(s.student, s.chapter.id): late_penalty(cfg, s.chapter.id, s) for s in subs}
    results += _placeholders(subs, graded_chapters, parsed_by, roster, rejected)
    results.sort(key=lambda r: (r.student, _chapter_order(r.chapter, chapters), r.number))
    report = Report(results, problems, course_dir / "reports" if write_reports else None, time.monotonic() - start,
                    roster, late, rejected, cfg)
    if write_reports:
        report = merge(report, course_dir / "reports", run_id)
        _record(results, course_dir, graded_chapters, subs)
        _write_executed(executed, course_dir, {c.id: c for c in graded_chapters})
        write(report, course_dir / "reports", chapters)
        write_feedback(report, course_dir, parsed_by, {(s.student, s.chapter.id) for s in subs})
        run_dir = course_dir / "reports" / "runs" / run_id
        run_dir.mkdir(parents=True, exist_ok=True)
        this = Report([r for r in results], problems, run_dir, report.seconds, roster, late, rejected, cfg)
        _write_grades(this, run_dir / "grades.csv")
        (run_dir / "summary.md").write_text(summary(this))
    return report


def _grade_one(t: _Task, zygotes: _Zygotes, parsed_by: dict, chapter_order: list[str], left: dict, lock):
    ch = t.submission.chapter.id
    k = chapter_order.index(ch)
    if k + 1 < len(chapter_order):  # keep the next chapter's zygote starting while this one grades
        zygotes.prefetch(parsed_by[chapter_order[k + 1]])
    try:
        return grade_submission(t, zygotes, parsed_by[ch])
    finally:
        with lock:
            left[ch] -= 1
            done = left[ch] == 0
        if done:
            zygotes.release(parsed_by[ch])


def _chapter_order(cid: str, chapters: list[Chapter]) -> int:
    return next((k for k, c in enumerate(chapters) if c.id == cid), len(chapters))


def _placeholders(subs, chapters, parsed_by, roster, rejected) -> list[ExerciseResult]:
    """Zero rows for every roster student (or student seen) and chapter without a graded submission."""
    students = sorted({s.student for s in subs} | set(roster) | {sid for sid, _ in rejected})
    have = {(s.student, s.chapter.id) for s in subs}
    out = []
    for ch in chapters:
        parsed = parsed_by.get(ch.id)
        if parsed is None:
            continue
        for sid in students:
            if (sid, ch.id) in have:
                continue
            why = rejected.get((sid, ch.id)) or rejected.get((sid, ""))
            status, detail = ("rejected", why) if why else ("no submission", "")
            out += [
                ExerciseResult(sid, ch.id, e.label, e.number, e.name, 0.0, parsed.points(e), status, detail, False,
                               {parsed.grade_id(i): 0.0 for i in e.tests_cells})
                for e in parsed.graded
            ]
    return out


def _version_note(sub: Submission, course_dir: pathlib.Path) -> list[str]:
    try:
        meta = json.loads(sub.path.read_text(encoding="utf-8")).get("metadata", {}).get("coursework", {})
    except (OSError, ValueError, AttributeError):
        return []
    sha = meta.get("source_sha256")
    now = notebook.read(course_dir / "source" / sub.chapter.id / sub.chapter.path.name).sha256()
    if sha and sha != now:
        return [
            f"{sub.student}: {sub.chapter.id} was released from another version of the chapter "
            f"(commit {meta.get('commit', '?')}); graded with the current tests"
        ]
    return []


def _write_executed(executed: dict, course_dir: pathlib.Path, chapters: dict) -> None:
    for (sid, cid), nb in executed.items():
        if nb is None:
            continue
        dest = course_dir / "autograded" / sid / cid
        if dest.exists():
            shutil.rmtree(dest)
        dest.mkdir(parents=True)
        nbformat.write(nb, dest / f"{chapters[cid].name}.ipynb")


def _record(results: list[ExerciseResult], course_dir: pathlib.Path, chapters: list[Chapter], subs) -> None:
    """Write the scores into the course gradebook, so nbgrader's own tools (export, feedback) see them."""
    from nbgrader.api import Gradebook

    course.prepare_nbgrader()
    names = {c.id: c.name for c in chapters}
    submitted = {(s.student, s.chapter.id) for s in subs}
    stamps = {(s.student, s.chapter.id): s.submitted_at for s in subs}
    with Gradebook(f"sqlite:///{course_dir / 'gradebook.db'}") as gb:
        for sid, cid in sorted(submitted):
            gb.update_or_create_student(sid)
            stamp = stamps.get((sid, cid))
            kw = {"timestamp": stamp.astimezone(dt.timezone.utc).replace(tzinfo=None)} if stamp else {}
            gb.update_or_create_submission(cid, sid, **kw)
        for r in results:
            if (r.student, r.chapter) not in submitted:
                continue
            for gid, score in r.cell_scores.items():
                g = gb.find_grade(gid, names[r.chapter], r.chapter, r.student)
                g.auto_score = score
                g.needs_manual_grade = False
        gb.db.commit()


# --------------------------------------------------------------------------------------------------
# Reports: accumulated over runs
# --------------------------------------------------------------------------------------------------

FIELDS = ["student", "chapter", "exercise", "number", "title", "points", "max_points", "status", "detail", "notes", "run"]
_PLACEHOLDER = {"no submission"}


def merge(report: Report, directory: pathlib.Path, run_id: str) -> Report:
    """This run's results merged into ``directory/results.json``: a (student, chapter) graded now replaces what
    an earlier run had for it; earlier results of others stay; a "no submission" row never replaces a grade."""
    path = directory / "results.json"
    old = json.loads(path.read_text()) if path.is_file() else {"results": [], "late": [], "roster": {}, "rejected": []}
    now_keys = {(r.student, r.chapter) for r in report.results if r.status not in _PLACEHOLDER}
    kept = [ExerciseResult(**{k: v for k, v in d.items() if k in _ER_FIELDS}) for d in old["results"]]
    kept = [r for r in kept if (r.student, r.chapter) not in now_keys]
    old_keys = {(r.student, r.chapter) for r in kept if r.status not in _PLACEHOLDER}
    new = [r for r in report.results if not (r.status in _PLACEHOLDER and (r.student, r.chapter) in old_keys)]
    kept = [r for r in kept if not (r.status in _PLACEHOLDER and (r.student, r.chapter) in {(x.student, x.chapter) for x in new})]
    late = {(d["student"], d["chapter"]): d["late"] for d in old.get("late", [])}
    late.update(report.late)
    roster = {k: Student(**v) for k, v in old.get("roster", {}).items()}
    roster.update(report.roster)
    rejected = {(d["student"], d["chapter"]): d["reason"] for d in old.get("rejected", [])}
    for key in list(rejected):
        if key in now_keys:
            del rejected[key]
    rejected.update(report.rejected)
    merged = sorted(kept + new, key=lambda r: (r.student, r.chapter, r.number))
    directory.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({
        "results": [dataclasses.asdict(r) for r in merged],
        "late": [{"student": s, "chapter": c, "late": v} for (s, c), v in late.items()],
        "roster": {k: dataclasses.asdict(v) for k, v in roster.items()},
        "rejected": [{"student": s, "chapter": c, "reason": v} for (s, c), v in rejected.items()],
        "runs": sorted(set(old.get("runs", [])) | {run_id}),
    }, indent=1))
    return dataclasses.replace(report, results=merged, late=late, roster=roster, rejected=rejected)


_ER_FIELDS = {f.name for f in dataclasses.fields(ExerciseResult)}


def _write_grades(report: Report, path: pathlib.Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        for r in report.results:
            row = {k: v for k, v in dataclasses.asdict(r).items() if k in FIELDS}
            row["points"], row["max_points"] = f"{r.points:g}", f"{r.max_points:g}"
            row["notes"] = "; ".join(r.notes)
            w.writerow(row)


def write(report: Report, directory: pathlib.Path, chapters: list[Chapter]) -> None:
    """``grades.csv``, ``totals.csv``, ``lms.csv``, ``summary.md`` and ``similarity.md`` in ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    _write_grades(report, directory / "grades.csv")
    columns = _columns(report)
    chs = _chapters(report)
    students = sorted({r.student for r in report.results} | set(report.roster))
    with open(directory / "totals.csv", "w", newline="") as f:
        w = csv.writer(f)
        head = ["student", "name", "email", "lms_id"] + [f"{c}:{e}" for c, e, _ in columns]
        for c in chs:
            head += [f"{c}:raw", f"{c}:submitted_at", f"{c}:days_late", f"{c}:penalty", f"{c}:total"]
        w.writerow(head + ["total", "max_points", "status"])
        for sid in students:
            st = report.roster.get(sid) or Student(sid)
            row = [sid, st.name, st.email, st.lms_id]
            for c, e, _ in columns:
                r = next((x for x in report.results if x.student == sid and x.chapter == c and x.exercise == e), None)
                row.append(f"{r.points:g}" if r else "")
            total = 0.0
            for c in chs:
                raw, pen, after = report.chapter_total(sid, c)
                lt = report.late.get((sid, c), {})
                row += [f"{raw:g}", lt.get("at", ""), lt.get("days", 0), f"{pen:g}", f"{after:g}"]
                total += after
            _, mx = report.total(sid)
            w.writerow(row + [f"{total:g}", f"{mx:g}", _student_status(report, sid)])
    with open(directory / "lms.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["lms_id", "student", "email", "name"] + [f"{c} (points)" for c in chs] + ["total"])
        for sid in students:
            st = report.roster.get(sid) or Student(sid)
            vals = [report.chapter_total(sid, c)[2] for c in chs]
            w.writerow([st.lms_id, sid, st.email, st.name] + [f"{v:g}" for v in vals] + [f"{sum(vals):g}"])
    (directory / "summary.md").write_text(summary(report))
    (directory / "similarity.md").write_text(similarity_report(report))


def _student_status(report: Report, sid: str) -> str:
    rs = [r for r in report.results if r.student == sid]
    rej = sorted({r.detail for r in rs if r.status == "rejected"})
    if rej:
        return "rejected: " + "; ".join(rej)
    if not rs or all(r.status == "no submission" for r in rs):
        return "no submission"
    if any(r.status == "tampering" for r in rs):
        return "flagged: tampering (look at it)"
    return "graded"


def _chapters(report: Report) -> list[str]:
    return list(dict.fromkeys(r.chapter for r in report.results))


def _columns(report: Report) -> list[tuple[str, str, float]]:
    cols = {}
    chs = _chapters(report)
    for r in sorted(report.results, key=lambda r: (chs.index(r.chapter), r.number)):
        cols.setdefault((r.chapter, r.exercise), r.max_points)
    return [(c, e, m) for (c, e), m in cols.items()]


def _indent(text: str) -> str:
    lines = text.split("\n")
    if len(lines) == 1:
        return text
    return lines[0] + "\n\n" + "\n".join("      " + x for x in lines[1:])


def summary(report: Report) -> str:
    """The report as Markdown: a table per chapter (students × exercises) and the reasons for lost points."""
    buf = io.StringIO()
    students = sorted({r.student for r in report.results})
    buf.write(f"# Grading summary\n\n{len(students)} student(s), graded in {report.seconds:.0f} s.\n")
    for cid in _chapters(report):
        rows = [r for r in report.results if r.chapter == cid]
        cols = [(e, m) for c, e, m in _columns(report) if c == cid]
        numbers = {r.exercise: r.number for r in rows}
        head = [f"ex. {numbers[e]} ({m:g})" for e, m in cols]
        buf.write(f"\n## {cid}\n\n| student | " + " | ".join(head) + f" | total ({sum(m for _, m in cols):g}) | late |\n")
        buf.write("| --- " * (len(cols) + 3) + "|\n")
        for sid in students:
            mine = {r.exercise: r for r in rows if r.student == sid}
            if not mine:
                continue
            cells = [(f"{mine[e].points:g}" + ("" if mine[e].status == "passed" else f" ({mine[e].status})")) if e in mine else "" for e, _ in cols]
            raw, pen, after = report.chapter_total(sid, cid)
            days = report.late.get((sid, cid), {}).get("days", 0)
            late = f"{days} day(s), -{pen:g}" if days else ""
            buf.write(f"| {sid} | " + " | ".join(cells) + f" | {after:g} | {late} |\n")
        scores = [report.chapter_total(sid, cid)[2] for sid in students if any(r.student == sid for r in rows)]
        if scores:
            buf.write(f"\nMean {sum(scores) / len(scores):.2f}, lowest {min(scores):g}, highest {max(scores):g}.\n")
        for e, _ in cols:
            label = next(r for r in rows if r.exercise == e)
            passed = sum(r.status == "passed" for r in rows if r.exercise == e)
            buf.write(f"- exercise {label.number} `{e}` ({label.title}): {passed} of {sum(r.exercise == e for r in rows)} passed\n")
    flagged = [r for r in report.results if r.status == "tampering"]
    if flagged:
        buf.write("\n## Flagged for a person to look at\n\n")
        for r in flagged:
            buf.write(f"- {r.student}, {r.chapter} exercise {r.number} `{r.exercise}`: {r.detail}\n")
    lost = [r for r in report.results if r.status != "passed"]
    if lost:
        buf.write("\n## Points lost, and why\n\n")
        for r in lost:
            buf.write(f"- {r.student}, {r.chapter} exercise {r.number} `{r.exercise}`: {r.status}. {_indent(r.detail)}\n")
    noted = [r for r in report.results if r.notes]
    if noted:
        buf.write("\n## Notes (accidents undone)\n\n")
        for r in noted:
            buf.write(f"- {r.student}, {r.chapter} exercise {r.number}: " + "; ".join(r.notes) + "\n")
    if report.problems:
        buf.write("\n## Problems with the submissions\n\n")
        for p in report.problems:
            buf.write(f"- {p}\n")
    return buf.getvalue()


# --------------------------------------------------------------------------------------------------
# Feedback
# --------------------------------------------------------------------------------------------------


def feedback(report: Report, sid: str, cid: str, parsed: notebook.ChapterNotebook | None, show_hidden: bool) -> str:
    """A student's feedback on one chapter, as Markdown."""
    rows = sorted((r for r in report.results if r.student == sid and r.chapter == cid), key=lambda r: r.number)
    raw, pen, after = report.chapter_total(sid, cid)
    mx = sum(r.max_points for r in rows)
    lt = report.late.get((sid, cid), {})
    buf = io.StringIO()
    buf.write(f"# Feedback: {cid}, {sid}\n\n")
    if rows and all(r.status in ("no submission", "rejected") for r in rows):
        why = rows[0].detail if rows[0].status == "rejected" else "no notebook was received for this chapter"
        buf.write(f"Nothing was graded: {why}.\n")
        return buf.getvalue()
    buf.write(f"**{after:g} of {mx:g} points**")
    if lt.get("days"):
        buf.write(f" ({raw:g} for the answers, less {pen:g} for {lt['days']} day(s) late: submitted {lt.get('at') or 'late'}, due {lt.get('due')})")
    buf.write(".\n")
    for r in rows:
        buf.write(f"\n## Exercise {r.number}: {r.title}\n\n{r.points:g} of {r.max_points:g} points: **{r.status}**.\n")
        if r.detail:
            buf.write("\n```text\n" + r.detail + "\n```\n")
        for n in r.notes:
            buf.write(f"\n*Note:* {n}.\n")
        if show_hidden and parsed is not None:
            ex = next((e for e in parsed.graded if e.label == r.exercise), None)
            for i in ex.tests_cells if ex else []:
                buf.write("\nThe tests (hidden ones included):\n\n```python\n" + parsed.cell_source(i) + "\n```\n")
    return buf.getvalue()


def write_feedback(report: Report, course_dir: pathlib.Path, parsed_by: dict, graded: set) -> None:
    """``feedback/<student>/<chapter>.md`` for every student and chapter of the report (no submission too)."""
    show = report.config.get("feedback", {}).get("hidden_tests", "hide") == "show"
    keys = {(r.student, r.chapter) for r in report.results}
    for sid, cid in sorted(keys):
        if (sid, cid) not in graded and any(r.status not in _PLACEHOLDER | {"rejected"} for r in report.results if (r.student, r.chapter) == (sid, cid)):
            continue  # graded in an earlier run: its feedback is already there
        dest = course_dir / "feedback" / sid
        dest.mkdir(parents=True, exist_ok=True)
        (dest / f"{cid}.md").write_text(feedback(report, sid, cid, parsed_by.get(cid), show))


# --------------------------------------------------------------------------------------------------
# Similarity
# --------------------------------------------------------------------------------------------------


def tokens(source: str) -> list[str]:
    """Normalised tokens of Python code: names become ``N`` (keywords stay), numbers ``0``, strings ``S``;
    comments, docstrings and layout are dropped."""
    import keyword

    out = []
    try:
        for tok in tokenize.generate_tokens(io.StringIO(source).readline):
            if tok.type == tokenize.NAME:
                out.append(tok.string if keyword.iskeyword(tok.string) else "N")
            elif tok.type == tokenize.NUMBER:
                out.append("0")
            elif tok.type == tokenize.STRING:
                out.append("S")
            elif tok.type == tokenize.OP:
                out.append(tok.string)
    except (tokenize.TokenError, SyntaxError):
        out = re.findall(r"\w+|[^\s\w]", source)
    return out


def _shingles(toks: list[str], k: int = 5) -> set:
    return {tuple(toks[i : i + k]) for i in range(max(0, len(toks) - k + 1))}


def similarity_report(report: Report) -> str:
    """Pairs of submissions whose code for an exercise is unusually alike (Jaccard index of 5-token shingles of
    normalised tokens), for a person to look at. Similar code is not proof of anything: short exercises have few
    good answers."""
    sim = report.config.get("similarity", CONFIG_DEFAULTS["similarity"]) if report.config else CONFIG_DEFAULTS["similarity"]
    thr, min_tok = float(sim.get("threshold", 0.8)), int(sim.get("min_tokens", 25))
    buf = io.StringIO()
    buf.write("# Similar solutions\n\nPairs of students whose code for an exercise is unusually alike (normalised "
              "tokens: names, numbers and strings replaced, comments and layout dropped; Jaccard index of 5-token "
              f"shingles ≥ {thr:g}; code of at least {min_tok} tokens). This is a list for a person to look at, "
              "never a verdict: short exercises have few good answers, and the book's own solution is public.\n")
    by_ex: dict[tuple[str, str], list[ExerciseResult]] = {}
    for r in report.results:
        if r.source and r.status not in _PLACEHOLDER:
            by_ex.setdefault((r.chapter, r.exercise), []).append(r)
    any_pair = False
    for (cid, label), rs in sorted(by_ex.items()):
        sh = {r.student: _shingles(tokens(r.source)) for r in rs if len(tokens(r.source)) >= min_tok}
        pairs = []
        names = sorted(sh)
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                u = sh[a] | sh[b]
                j = len(sh[a] & sh[b]) / len(u) if u else 0.0
                if j >= thr:
                    pairs.append((j, a, b))
        if pairs:
            any_pair = True
            buf.write(f"\n## {cid} `{label}`\n\n| similarity | students |\n| --- | --- |\n")
            for j, a, b in sorted(pairs, reverse=True):
                buf.write(f"| {j:.2f} | {a}, {b} |\n")
    if not any_pair:
        buf.write("\nNo pair above the threshold.\n")
    return buf.getvalue()
