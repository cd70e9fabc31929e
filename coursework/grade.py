"""``make grade``: grade a directory of students' notebooks with nbgrader's autograder.

Layout of ``SUBMISSIONS`` (see the *For instructors* page)::

    SUBMISSIONS/
      <student-id>/                       one directory per student (its name is the student's id) …
        iii_6_uniform_random_rotations.ipynb
        iii_8/anything.ipynb              … holding any number of notebooks, at any depth
        iii_8/timestamp.txt               optional: the submission time (nbgrader's format), kept in the gradebook
      <student-id>.ipynb                  or a single notebook named after the student

Which chapter a notebook answers is read from the metadata the student version carries
(``metadata.coursework.chapter``, which Jupyter keeps when the student saves), else from a chapter's notebook name
or id in the file's path, else, when exactly one chapter is being graded, that chapter.

How one submission is graded (:func:`grade_submission`):

1. The notebook is *prepared* (:func:`coursework.student.prepare_submission`): deleted setup and tests cells are
   put back, and the book's unchanged derivation cells are dropped, which leaves the setup cell, the graded cells
   and whatever code the student added.
2. nbgrader ``autograde`` runs it in a scratch copy of the course directory: it restores the locked cells from the
   gradebook (the tests with their hidden part, the setup cell), executes every cell with a time limit
   (``--timeout``, interrupting the kernel when it runs out) and scores each tests cell: full points if it
   raises nothing and writes nothing to stderr, else zero.
3. If the kernel dies (a crash, ``os._exit``, memory exhausted) or cannot be interrupted (a loop inside compiled
   code), nbgrader gives up on the whole notebook. Then each graded exercise is graded again on its own, in a
   fresh kernel, with only the setup cell and the exercise's cells: the exercise that crashes or hangs scores
   zero and the others are scored as they deserve.

The scores go into the course gradebook (``grading/gradebook.db``) and into ``grading/reports/``: ``grades.csv``
(one row per student and exercise, with a status and the first line of any error), ``totals.csv`` (one row per
student) and ``summary.md``.
"""

from __future__ import annotations

import concurrent.futures
import csv
import dataclasses
import io
import json
import multiprocessing
import pathlib
import re
import shutil
import tempfile
import time
from typing import Callable, Iterable

import nbformat

from coursework import course, notebook, student
from coursework.notebook import Chapter, nbgrader_meta

ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")

#: Order of statuses, best first; an exercise with several tests cells reports its worst.
STATUSES = ["passed", "failed", "error", "not attempted", "timed out", "crashed", "no submission", "unreadable"]


@dataclasses.dataclass
class Submission:
    student: str
    chapter: Chapter
    path: pathlib.Path
    how: str  #: how the chapter was recognised
    timestamp: pathlib.Path | None = None  #: nbgrader's timestamp.txt, if the student's directory has one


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
    isolated: bool = False  #: graded on its own after the whole notebook failed
    cell_scores: dict = dataclasses.field(default_factory=dict)  #: tests cell grade id -> points


@dataclasses.dataclass
class Report:
    results: list[ExerciseResult]
    problems: list[str]
    reports_dir: pathlib.Path | None
    seconds: float

    def by_student(self, student_id: str, chapter: str | None = None) -> dict[str, ExerciseResult]:
        return {
            r.exercise: r for r in self.results if r.student == student_id and (chapter is None or r.chapter == chapter)
        }

    def total(self, student_id: str, chapter: str | None = None) -> tuple[float, float]:
        rs = self.by_student(student_id, chapter).values()
        return sum(r.points for r in rs), sum(r.max_points for r in rs)


# --------------------------------------------------------------------------------------------------
# Finding the submissions
# --------------------------------------------------------------------------------------------------

_SAFE_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.@+-]*$")


def collect(submissions: pathlib.Path, chapters: list[Chapter]) -> tuple[list[Submission], list[str]]:
    """The submissions under ``submissions`` for the given chapters, and the problems met (as sentences)."""
    submissions = pathlib.Path(submissions)
    if not submissions.is_dir():
        raise FileNotFoundError(f"no submissions directory {submissions}")
    problems: list[str] = []
    found: dict[tuple[str, str], list[Submission]] = {}
    entries = sorted(p for p in submissions.iterdir() if not p.name.startswith("."))
    for entry in entries:
        if entry.is_dir():
            sid, files = entry.name, sorted(
                p for p in entry.rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts and not p.name.startswith(".")
            )
        elif entry.suffix == ".ipynb":
            sid, files = entry.stem, [entry]
        else:
            continue
        if not _SAFE_ID.match(sid):
            problems.append(f"{entry.name}: not a usable student id (letters, digits and _ . @ + - only); skipped")
            continue
        if not files:
            problems.append(f"{sid}: no notebook found")
        for f in files:
            ch, how = _which_chapter(f, chapters, submissions)
            if ch is None:
                rel = f.relative_to(entry) if entry.is_dir() else f.name
                problems.append(f"{sid}: {rel}: not a notebook of the chapters being graded; skipped")
                continue
            stamp = next((d / "timestamp.txt" for d in (f.parent, entry) if entry.is_dir() and (d / "timestamp.txt").is_file()), None)
            found.setdefault((sid, ch.id), []).append(Submission(sid, ch, f, how, stamp))
    subs = []
    for (sid, cid), items in sorted(found.items()):
        if len(items) > 1:
            names = ", ".join(str(s.path.relative_to(submissions)) for s in items)
            problems.append(f"{sid}: several notebooks for {cid} ({names}); graded none of them")
            continue
        subs.append(items[0])
    return subs, problems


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


def _scratch(course_dir: pathlib.Path, chapter: Chapter, tmp: pathlib.Path) -> pathlib.Path:
    """A private course directory: the chapter's source and a copy of the gradebook (no writes to the real one)."""
    root = tmp / "course"
    (root / "source").mkdir(parents=True)
    shutil.copytree(course_dir / "source" / chapter.id, root / "source" / chapter.id)
    shutil.copy2(course_dir / "gradebook.db", root / "gradebook.db")
    return root


def _place(root: pathlib.Path, sub: Submission, nb) -> None:
    dest = root / "submitted" / sub.student / sub.chapter.id
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    nbformat.write(nb, dest / f"{sub.chapter.name}.ipynb")
    if sub.timestamp is not None:
        shutil.copy2(sub.timestamp, dest / "timestamp.txt")


def _failure(result: dict, timeout: int) -> tuple[str, str]:
    text = ANSI.sub("", (result.get("log") or "") + "\n" + (result.get("error") or ""))
    if "DeadKernelError" in text or "Kernel died" in text:
        return "crashed", "the kernel died (the code exited, crashed or ran out of memory)"
    if "Timeout" in text or "CellTimeoutError" in text or "UnresponsiveKernel" in text:
        return "timed out", f"still running after the {timeout} s limit, and the kernel could not be interrupted"
    last = [line for line in text.strip().split("\n") if line.strip()]
    return "error", "grading failed: " + (last[-1][:200] if last else "unknown error")


def _cell_status(cell, timeout: int) -> tuple[str, str]:
    errors = [o for o in cell.get("outputs", []) if o.get("output_type") == "error"]
    if any(o.get("ename") in ("CellTimeoutError", "KeyboardInterrupt") for o in errors):
        return "timed out", f"no result within the {timeout} s limit"
    if errors:
        o = errors[0]
        ename, evalue = o.get("ename", "Error"), ANSI.sub("", str(o.get("evalue", ""))).strip()
        if ename == "NotImplementedError":
            return "not attempted", "the stub still raises NotImplementedError"
        if ename == "AssertionError":
            return "failed", "AssertionError: " + (evalue.split("\n")[0][:200] or _failing_line(o))
        return "error", f"{ename}: {evalue.split(chr(10))[0][:200]}"
    for o in cell.get("outputs", []):
        if o.get("output_type") == "stream" and o.get("name") == "stderr":
            return "failed", "wrote to stderr: " + ANSI.sub("", "".join(o.get("text", ""))).strip().split("\n")[0][:200]
    return "passed", ""


def _failing_line(error_output) -> str:
    tb = ANSI.sub("", "\n".join(error_output.get("traceback", [])))
    arrows = [line.split("---->", 1)[1].strip() for line in tb.split("\n") if "---->" in line]
    if arrows:
        return re.sub(r"^\d+\s*", "", arrows[-1])[:200]
    return "(no message)"


def _scores(root: pathlib.Path, sub: Submission) -> dict[str, float | None]:
    from nbgrader.api import Gradebook, MissingEntry

    out = {}
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        try:
            sn = gb.find_submission_notebook(sub.chapter.name, sub.chapter.id, sub.student)
        except MissingEntry:
            return out
        for g in sn.grades:
            out[g.name] = g.auto_score
    return out


def _exercise_results(
    parsed: notebook.ChapterNotebook, sub: Submission, executed, scores: dict, timeout: int, which=None, isolated=False
) -> list[ExerciseResult]:
    cells = {nbgrader_meta(c).get("grade_id"): c for c in executed.cells if nbgrader_meta(c).get("grade_id")}
    out = []
    for ex in parsed.graded:
        if which is not None and ex.label != which:
            continue
        statuses, cell_scores = [], {}
        for i in ex.tests_cells:
            gid = parsed.grade_id(i)
            cell = cells.get(gid)
            statuses.append(_cell_status(cell, timeout) if cell is not None else ("error", f"tests cell {gid} missing"))
            cell_scores[gid] = float(scores.get(gid) or 0.0)
        got = sum(cell_scores.values())
        for i in ex.solution_cells:  # a solution cell that fails to run explains its tests' failure best
            cell = cells.get(parsed.grade_id(i))
            if cell is None:
                statuses.append(("error", "the solution cell was deleted"))
                continue
            status, detail = _cell_status(cell, timeout)
            if status in ("error", "failed", "timed out") and got < parsed.points(ex):
                statuses.append((status, "in the solution cell: " + detail))
        status, detail = max(statuses, key=lambda s: STATUSES.index(s[0])) if statuses else ("error", "")
        if status == "passed" and got < parsed.points(ex):
            status = "failed"
        out.append(
            ExerciseResult(
                sub.student, sub.chapter.id, ex.label, ex.number, ex.name, got, parsed.points(ex), status, detail,
                isolated, cell_scores,
            )
        )
    return out


def grade_submission(task: _Task) -> list[ExerciseResult]:
    """Grade one student's notebook for one chapter (see the module docstring); never raises for bad code."""
    sub, course_dir = task.submission, pathlib.Path(task.course_dir)
    parsed = notebook.read(course_dir / "source" / sub.chapter.id / sub.chapter.path.name)
    release = nbformat.read(course_dir / "release" / sub.chapter.id / sub.chapter.path.name, as_version=4)

    def zero(e, status, detail, isolated=False):
        return ExerciseResult(
            sub.student, sub.chapter.id, e.label, e.number, e.name, 0.0, parsed.points(e), status, detail, isolated,
            {parsed.grade_id(i): 0.0 for i in e.tests_cells},
        )

    def everyone(status, detail):
        return [zero(e, status, detail) for e in parsed.graded]

    try:
        submitted = nbformat.read(sub.path, as_version=4)
    except Exception as exc:  # not JSON, not a notebook, …
        return everyone("unreadable", f"{sub.path.name} is not a readable notebook ({type(exc).__name__})")
    prepared = student.prepare_submission(submitted, release, full=task.full)
    ids = {parsed.grade_id(i): e.label for e in parsed.graded for i in e.graded_cells}
    with tempfile.TemporaryDirectory(prefix="coursework-") as tmp:
        root = _scratch(course_dir, sub.chapter, pathlib.Path(tmp))
        _place(root, sub, prepared)
        progress = root / "progress.jsonl"
        result = course.autograde(root, sub.chapter.id, sub.student, timeout=task.timeout, progress=progress)
        executed_path = root / "autograded" / sub.student / sub.chapter.id / f"{sub.chapter.name}.ipynb"
        if result["success"] and executed_path.exists():
            keep = course_dir / "autograded" / sub.student / sub.chapter.id
            _replace_dir(executed_path.parent, keep)
            return _exercise_results(parsed, sub, nbformat.read(executed_path, 4), _scores(root, sub), task.timeout)
        whole = _failure(result, task.timeout)
        done = _progress(progress)
        results = []
        for ex in parsed.graded:
            if all(parsed.grade_id(i) in done for i in ex.graded_cells):
                # graded before the notebook failed: nbgrader's own rule (utils.determine_grade) on those cells
                cells = [done[parsed.grade_id(i)] for i in ex.graded_cells]
                scores = {parsed.grade_id(i): _determine(done[parsed.grade_id(i)]) for i in ex.tests_cells}
                results += _exercise_results(parsed, sub, nbformat.v4.new_notebook(cells=cells), scores, task.timeout, ex.label)
                continue
            _place(root, sub, student.isolate(prepared, ids, ex.label))
            r = course.autograde(root, sub.chapter.id, sub.student, timeout=task.timeout)
            if r["success"] and executed_path.exists():
                keep = course_dir / "isolated" / sub.student / sub.chapter.id
                keep.mkdir(parents=True, exist_ok=True)
                shutil.copy2(executed_path, keep / f"{ex.label}.ipynb")
                results += _exercise_results(
                    parsed, sub, nbformat.read(executed_path, 4), _scores(root, sub), task.timeout, ex.label, True
                )
            else:
                results.append(zero(ex, *_failure(r, task.timeout), isolated=True))
        for res in results:
            if res.status == "passed" or not res.detail:
                continue
            res.detail += f" (the whole notebook: {whole[0]})"
        return results


def _progress(path: pathlib.Path) -> dict:
    """Graded cells recorded by GradingExecute before the notebook failed: grade id -> executed cell."""
    out = {}
    if path.exists():
        for line in path.read_text().splitlines():
            if line.strip():
                cell = nbformat.from_dict(json.loads(line))
                out[nbgrader_meta(cell).get("grade_id")] = cell
    return out


def _determine(cell) -> float:
    from nbgrader.utils import determine_grade

    return float(determine_grade(cell)[0] or 0.0)


def _replace_dir(src: pathlib.Path, dest: pathlib.Path) -> None:
    if dest.exists():
        shutil.rmtree(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copytree(src, dest)


def _run_task(task: _Task) -> list[ExerciseResult]:
    course.prepare_nbgrader()
    return grade_submission(task)


# --------------------------------------------------------------------------------------------------
# Grading a class
# --------------------------------------------------------------------------------------------------


def grade(
    submissions: pathlib.Path,
    chapters: Iterable[Chapter],
    *,
    course_dir: pathlib.Path = course.DEFAULT_COURSE_DIR,
    timeout: int = course.DEFAULT_TIMEOUT,
    full: bool = False,
    jobs: int = 1,
    write_reports: bool = True,
    log: Callable[[str], None] = print,
) -> Report:
    """Grade every submission of the given chapters under ``submissions`` (layout in the module docstring).

    ``timeout`` is the time limit of each cell in seconds; ``full`` runs the whole submitted notebook instead of
    the trimmed one; ``jobs`` grades that many submissions at once (separate processes and kernels). Returns the
    :class:`Report`; with ``write_reports`` also writes it to ``course_dir/reports/`` and records the scores in
    the course gradebook.
    """
    start = time.monotonic()
    chapters = list(chapters)
    course_dir = pathlib.Path(course_dir).resolve()
    subs, problems = collect(pathlib.Path(submissions), chapters)
    graded_chapters = [c for c in chapters if any(s.chapter.id == c.id for s in subs)]
    for ch in graded_chapters:
        if not course.is_current(ch, course_dir):
            course.generate(ch, course_dir)
        log(f"{ch.id}: {sum(s.chapter.id == ch.id for s in subs)} submission(s)")
    for s in subs:
        problems += _version_note(s, course_dir)
    tasks = [_Task(s, course_dir, int(timeout), full) for s in subs]
    results: list[ExerciseResult] = []
    if jobs <= 1 or len(tasks) <= 1:
        for t in tasks:
            results += grade_submission(t)
            log(f"  graded {t.submission.student} / {t.submission.chapter.id}")
    else:
        ctx = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            for t, res in zip(tasks, pool.map(_run_task, tasks)):
                results += res
                log(f"  graded {t.submission.student} / {t.submission.chapter.id}")
    results += _missing(subs, graded_chapters, course_dir)
    results.sort(key=lambda r: (r.student, _chapter_order(r.chapter, chapters), r.number))
    report = Report(results, problems, course_dir / "reports" if write_reports else None, time.monotonic() - start)
    if write_reports:
        _record(results, course_dir, graded_chapters, subs)
        write(report, course_dir / "reports", chapters)
    return report


def _chapter_order(cid: str, chapters: list[Chapter]) -> int:
    return next((k for k, c in enumerate(chapters) if c.id == cid), len(chapters))


def _missing(subs: list[Submission], chapters: list[Chapter], course_dir: pathlib.Path) -> list[ExerciseResult]:
    """A zero for every graded exercise of a chapter a student submitted nothing for (others did)."""
    students = sorted({s.student for s in subs})
    have = {(s.student, s.chapter.id) for s in subs}
    out = []
    for ch in chapters:
        parsed = notebook.read(course_dir / "source" / ch.id / ch.path.name)
        for sid in students:
            if (sid, ch.id) in have:
                continue
            out += [
                ExerciseResult(sid, ch.id, e.label, e.number, e.name, 0.0, parsed.points(e), "no submission", "")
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


def _timestamp(sub: Submission):
    """The submission time from nbgrader's ``timestamp.txt`` (None if absent or unreadable)."""
    if sub.timestamp is None:
        return None
    from nbgrader.utils import parse_utc

    try:
        return parse_utc(sub.timestamp.read_text().strip())
    except (ValueError, OSError, TypeError):
        return None


def _record(results: list[ExerciseResult], course_dir: pathlib.Path, chapters: list[Chapter], subs) -> None:
    """Write the scores into the course gradebook, so nbgrader's own tools (export, feedback) see them."""
    from nbgrader.api import Gradebook

    course.prepare_nbgrader()
    names = {c.id: c.name for c in chapters}
    submitted = {(s.student, s.chapter.id) for s in subs}
    stamps = {(s.student, s.chapter.id): _timestamp(s) for s in subs}
    with Gradebook(f"sqlite:///{course_dir / 'gradebook.db'}") as gb:
        for sid, cid in sorted(submitted):
            gb.update_or_create_student(sid)
            stamp = stamps.get((sid, cid))
            gb.update_or_create_submission(cid, sid, **({"timestamp": stamp} if stamp else {}))
        for r in results:
            if (r.student, r.chapter) not in submitted:
                continue
            for gid, score in r.cell_scores.items():
                g = gb.find_grade(gid, names[r.chapter], r.chapter, r.student)
                g.auto_score = score
                g.needs_manual_grade = False
        gb.db.commit()


# --------------------------------------------------------------------------------------------------
# Reports
# --------------------------------------------------------------------------------------------------

FIELDS = ["student", "chapter", "exercise", "number", "title", "points", "max_points", "status", "detail", "isolated"]


def write(report: Report, directory: pathlib.Path, chapters: list[Chapter]) -> None:
    """``grades.csv`` (per exercise), ``totals.csv`` (per student) and ``summary.md`` in ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / "grades.csv", "w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        for r in report.results:
            row = {k: v for k, v in dataclasses.asdict(r).items() if k in FIELDS}
            row["points"], row["max_points"] = f"{r.points:g}", f"{r.max_points:g}"
            w.writerow(row)
    columns = _columns(report)
    with open(directory / "totals.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["student"] + [f"{c}:{e}" for c, e, _ in columns] + [f"{c}:total" for c in _chapters(report)] + ["total", "max_points"])
        for sid in sorted({r.student for r in report.results}):
            row = [sid]
            for c, e, _ in columns:
                r = next((x for x in report.results if x.student == sid and x.chapter == c and x.exercise == e), None)
                row.append(f"{r.points:g}" if r else "")
            for c in _chapters(report):
                row.append(f"{report.total(sid, c)[0]:g}")
            total, mx = report.total(sid)
            row += [f"{total:g}", f"{mx:g}"]
            w.writerow(row)
    (directory / "summary.md").write_text(summary(report))


def _chapters(report: Report) -> list[str]:
    return list(dict.fromkeys(r.chapter for r in report.results))


def _columns(report: Report) -> list[tuple[str, str, float]]:
    cols = {}
    for r in sorted(report.results, key=lambda r: (_chapters(report).index(r.chapter), r.number)):
        cols.setdefault((r.chapter, r.exercise), r.max_points)
    return [(c, e, m) for (c, e), m in cols.items()]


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
        buf.write(f"\n## {cid}\n\n| student | " + " | ".join(head) + f" | total ({sum(m for _, m in cols):g}) |\n")
        buf.write("| --- " * (len(cols) + 2) + "|\n")
        for sid in students:
            mine = {r.exercise: r for r in rows if r.student == sid}
            if not mine:
                continue
            cells = [(f"{mine[e].points:g}" + ("" if mine[e].status == "passed" else f" ({mine[e].status})")) if e in mine else "" for e, _ in cols]
            buf.write(f"| {sid} | " + " | ".join(cells) + f" | {report.total(sid, cid)[0]:g} |\n")
        scores = [report.total(sid, cid)[0] for sid in students if any(r.student == sid for r in rows)]
        if scores:
            buf.write(f"\nMean {sum(scores) / len(scores):.2f}, lowest {min(scores):g}, highest {max(scores):g}.\n")
        for e, _ in cols:
            label = next(r for r in rows if r.exercise == e)
            passed = sum(r.status == "passed" for r in rows if r.exercise == e)
            buf.write(f"- exercise {label.number} `{e}` ({label.title}): {passed} of {sum(r.exercise == e for r in rows)} passed\n")
    lost = [r for r in report.results if r.status != "passed"]
    if lost:
        buf.write("\n## Points lost, and why\n\n")
        for r in lost:
            extra = " (graded on its own)" if r.isolated else ""
            buf.write(f"- {r.student}, {r.chapter} exercise {r.number} `{r.exercise}`: {r.status}{extra}. {r.detail}\n")
    if report.problems:
        buf.write("\n## Problems with the submissions\n\n")
        for p in report.problems:
            buf.write(f"- {p}\n")
    return buf.getvalue()
