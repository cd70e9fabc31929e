"""The nbgrader course directory, its configuration, and the two nbgrader steps the tools run.

The course directory (``grading/`` by default, git-ignored) is an ordinary nbgrader course::

    grading/
      nbgrader_config.py        written by the tools: the same configuration, for nbgrader's own commands
      gradebook.db              nbgrader's gradebook (cells, students, scores)
      source/<id>/<nb>.ipynb    the chapter notebook as the book has it
      release/<id>/<nb>.ipynb   its student version (copied to assignments/<id>/)
      course.yml                the course's settings, written by the instructor (due dates, late penalty, …)
      autograded/<student>/<id>/<nb>.ipynb   the executed submissions (nbgrader's folder)
      feedback/<student>/<id>.md             every student's feedback
      reports/                  grades.csv, totals.csv, lms.csv, summary.md, similarity.md, results.json, runs/
                                (see coursework.grade)

so that after ``make grade`` an instructor can also use nbgrader directly there (``nbgrader formgrader``,
``nbgrader export``). Grading itself does not use nbgrader's autograder (see :mod:`coursework.judge`).
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import shutil
import subprocess
import sys
import warnings

import yaml

from coursework.notebook import ROOT, Chapter

DEFAULT_COURSE_DIR = ROOT / "grading"
DEFAULT_TIMEOUT = 60

#: Environment of the kernels that grade: CPU-only JAX, no GUI, and warnings silenced (nbgrader scores a tests
#: cell that writes anything to stderr as failed; a DeprecationWarning is not a wrong answer).
KERNEL_ENV = {"JAX_PLATFORMS": "cpu", "MPLBACKEND": "Agg", "PYTHONWARNINGS": "ignore", "PYVISTA_OFF_SCREEN": "true"}


def prepare_nbgrader() -> None:
    """Make nbgrader usable from a script: its ``alembic`` next to this Python on PATH, SQLAlchemy quiet.

    nbgrader creates a new gradebook by running the ``alembic`` command, found on PATH; ``make`` calls
    ``.venv/bin/python`` without activating the environment, so the venv's ``bin`` is prepended here.
    """
    bindir = str(pathlib.Path(sys.executable).parent)
    if bindir not in os.environ.get("PATH", "").split(os.pathsep):
        os.environ["PATH"] = bindir + os.pathsep + os.environ.get("PATH", "")
    import sqlalchemy.exc

    warnings.filterwarnings("ignore", category=sqlalchemy.exc.SAWarning)


def commit() -> str:
    """The book's git commit (short hash, ``+dirty`` if the work tree differs), or ``unknown``."""
    try:
        head = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True
        ).stdout.strip()
        return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def repository() -> tuple[str, str]:
    """``(url, branch)`` of the book's repository, read from ``_config.yml`` (where it is defined once)."""
    cfg = yaml.safe_load((ROOT / "_config.yml").read_text())
    repo = cfg.get("repository", {}) or {}
    return repo.get("url", ""), repo.get("branch", "main")


def install_command() -> str:
    url, branch = repository()
    return f'%pip install "gems @ git+{url}@{branch}"' if url else "%pip install gems"


def config(course_dir: pathlib.Path, *, timeout: int = DEFAULT_TIMEOUT, setup_timeout: int | None = None):
    """The nbgrader configuration (a traitlets ``Config``) used by every step."""
    from nbgrader.preprocessors import (
        AssignLatePenalties,
        CheckCellMetadata,
        ClearHiddenTests,
        ClearMarkScheme,
        ClearSolutions,
        ComputeChecksums,
        IgnorePattern,
        InstantiateTests,
        LimitOutput,
        LockCells,
        SaveAutoGrades,
        SaveCells,
    )
    from nbconvert.preprocessors import ClearMetadataPreprocessor
    from traitlets.config import Config

    from coursework.preprocessors import ClearGradedOutputs, GradingExecute, PrepareStudentVersion

    c = Config()
    c.CourseDirectory.root = str(pathlib.Path(course_dir).resolve())
    # generate_assignment: nbgrader's pipeline, with the book's step first and outputs cleared in graded cells only
    c.GenerateAssignment.preprocessors = [
        PrepareStudentVersion,
        InstantiateTests,
        LockCells,
        ClearSolutions,
        ClearGradedOutputs,
        CheckCellMetadata,
        ComputeChecksums,
        SaveCells,
        ClearHiddenTests,
        ClearMarkScheme,
        ComputeChecksums,
        CheckCellMetadata,
    ]
    c.PrepareStudentVersion.commit = commit()
    c.PrepareStudentVersion.install = install_command()
    c.PrepareStudentVersion.timeout = int(timeout)
    # autograde: nbgrader's pipeline, with the setup cell allowed a longer time limit
    c.Autograde.autograde_preprocessors = [
        GradingExecute,
        IgnorePattern,
        ClearMetadataPreprocessor,
        LimitOutput,
        SaveAutoGrades,
        AssignLatePenalties,
        CheckCellMetadata,
    ]
    c.Execute.timeout = int(timeout)
    c.Execute.interrupt_on_timeout = True
    c.Execute.extra_arguments = ["--HistoryManager.hist_file=:memory:", "--IPKernelApp.log_level=ERROR"]
    c.GradingExecute.setup_timeout = int(setup_timeout or max(300, 4 * int(timeout)))
    # prepare_submission (coursework.student) already puts deleted tests cells back
    c.OverwriteCells.add_missing_cells = False
    return c


CONFIG_FILE = '''\
"""nbgrader configuration of this course directory, written by `python -m coursework` (do not edit: rewritten).

It lets nbgrader's own commands (`nbgrader formgrader`, `nbgrader export`) work here with the same pipeline as
`make assignments`. The course's own settings (due dates, late penalty, roster, feedback, private tests) are read
from `course.yml` next to this file, not from here: see book/instructors.md, "A real course".
"""
import sys

sys.path.insert(0, {root!r})
from coursework.course import config as _config

c = get_config()  # noqa: F821
c.merge(_config({course!r}, timeout={timeout}))
'''


def write_config_file(course_dir: pathlib.Path, timeout: int = DEFAULT_TIMEOUT) -> None:
    course_dir.mkdir(parents=True, exist_ok=True)
    (course_dir / "nbgrader_config.py").write_text(
        CONFIG_FILE.format(root=str(ROOT), course=str(course_dir.resolve()), timeout=int(timeout))
    )


@contextlib.contextmanager
def kernel_env():
    """Set :data:`KERNEL_ENV` for kernels started inside the block (they inherit this process's environment)."""
    old = {k: os.environ.get(k) for k in KERNEL_ENV}
    os.environ.update(KERNEL_ENV)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class NbgraderError(RuntimeError):
    """An nbgrader step failed; the message holds nbgrader's log."""


def _run(app) -> dict:
    from nbgrader.utils import capture_log

    return capture_log(app)


def coursedir(course_dir: pathlib.Path, cfg, **attrs):
    from nbgrader.coursedir import CourseDirectory

    cd = CourseDirectory(config=cfg)
    for k, v in attrs.items():
        setattr(cd, k, v)
    return cd


def source_bytes(chapter: Chapter, tests_dir: pathlib.Path | None = None) -> bytes:
    """The chapter notebook as the course grades it: with the tests cells of ``tests_dir`` when given.

    A course keeps its hidden tests private by writing, for a tests cell with grade id ``G``, a file
    ``tests_dir/G.py`` holding the whole cell (the visible tests, then ``### BEGIN HIDDEN TESTS`` … ``### END
    HIDDEN TESTS``); ``make assignments TESTS=dir`` and ``make grade TESTS=dir`` use it instead of the book's.
    """
    raw = chapter.path.read_bytes()
    if not tests_dir:
        return raw
    import nbformat

    from coursework.notebook import nbgrader_meta

    tests_dir = pathlib.Path(tests_dir)
    if not tests_dir.is_dir():
        raise FileNotFoundError(f"no private tests folder {tests_dir}")
    nb = nbformat.reads(raw.decode("utf-8"), as_version=4)
    changed = False
    for cell in nb.cells:
        meta = nbgrader_meta(cell)
        if meta.get("grade") and (tests_dir / f"{meta.get('grade_id')}.py").is_file():
            cell.source = (tests_dir / f"{meta['grade_id']}.py").read_text().rstrip("\n")
            changed = True
    return nbformat.writes(nb).encode("utf-8") if changed else raw


def generate(chapter: Chapter, course_dir: pathlib.Path = DEFAULT_COURSE_DIR, tests_dir=None) -> pathlib.Path:
    """Run nbgrader ``generate_assignment`` for a chapter; return the released notebook's path.

    The chapter notebook is copied to ``source/<id>/`` (replacing what was there), the gradebook learns its
    graded cells (with the hidden tests, which the release does not have), and the student version is written
    to ``release/<id>/<nb>.ipynb``.
    """
    from nbgrader.converters import GenerateAssignment

    prepare_nbgrader()
    course_dir = pathlib.Path(course_dir).resolve()
    write_config_file(course_dir)
    src = course_dir / "source" / chapter.id
    if src.exists():
        shutil.rmtree(src)
    src.mkdir(parents=True)
    (src / chapter.path.name).write_bytes(source_bytes(chapter, tests_dir))
    cfg = config(course_dir)
    app = GenerateAssignment(coursedir=coursedir(course_dir, cfg, assignment_id=chapter.id), config=cfg)
    app.force = True
    app.create_assignment = True
    result = _run(app)
    if not result["success"]:
        raise NbgraderError(f"nbgrader generate_assignment {chapter.id} failed:\n{result.get('log', '')}\n{result.get('error', '')}")
    out = course_dir / "release" / chapter.id / chapter.path.name
    if not out.exists():
        raise NbgraderError(f"nbgrader wrote no {out}:\n{result.get('log', '')}")
    return out


def is_current(chapter: Chapter, course_dir: pathlib.Path = DEFAULT_COURSE_DIR, tests_dir=None) -> bool:
    """True if the course directory holds this very chapter notebook (with the private tests), its release and a
    gradebook."""
    course_dir = pathlib.Path(course_dir)
    src = course_dir / "source" / chapter.id / chapter.path.name
    rel = course_dir / "release" / chapter.id / chapter.path.name
    return (
        src.is_file()
        and rel.is_file()
        and (course_dir / "gradebook.db").is_file()
        and src.read_bytes() == source_bytes(chapter, tests_dir)
        and rel.stat().st_mtime >= src.stat().st_mtime
    )


def autograde(
    course_dir: pathlib.Path, assignment: str, student_id: str, *, timeout: int = DEFAULT_TIMEOUT, progress=None
) -> dict:
    """Run nbgrader ``autograde`` for one student's submission in ``course_dir/submitted/<student>/<id>/``.

    Returns nbgrader's result dict (``success``, ``log``, ``error``); the scores are in the course's gradebook and
    the executed notebook in ``autograded/<student>/<id>/``. With ``progress`` (a path), each graded cell is also
    written there as it completes (see :class:`coursework.preprocessors.GradingExecute`).
    """
    from nbgrader.converters import Autograde

    prepare_nbgrader()
    cfg = config(course_dir, timeout=timeout)
    if progress is not None:
        pathlib.Path(progress).write_text("")
        cfg.GradingExecute.progress = str(progress)
    app = Autograde(coursedir=coursedir(course_dir, cfg, assignment_id=assignment, student_id=student_id), config=cfg)
    app.force = True
    app.create_student = True
    with kernel_env():
        return _run(app)
