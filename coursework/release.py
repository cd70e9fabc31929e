"""``make assignments``: a student version of each chosen chapter in ``assignments/<id>/``."""

from __future__ import annotations

import json
import pathlib
import shutil
from typing import Callable, Iterable

from coursework import course, notebook
from coursework.notebook import ROOT, Chapter

DEFAULT_OUT = ROOT / "assignments"


class MarkupError(ValueError):
    """A chapter's exercise markup is broken; the message lists every problem found."""


class LeakError(RuntimeError):
    """A student version still contains solution material."""


def check(chapters: Iterable[Chapter]) -> dict[str, list[str]]:
    """Markup errors per chapter id (chapters without errors are left out)."""
    problems = {}
    for ch in chapters:
        parsed = notebook.read(ch.path)
        if parsed.errors:
            problems[ch.id] = parsed.errors
    return problems


def released_texts(directory: pathlib.Path) -> list[str]:
    """Every string in every file of a released directory (JSON notebooks decoded, other files as text)."""
    texts = []
    for path in sorted(p for p in directory.rglob("*") if p.is_file()):
        raw = path.read_bytes().decode("utf-8", errors="replace")
        texts.append(path.name)
        if path.suffix == ".ipynb":
            texts.extend(notebook.strings(json.loads(raw)))
        else:
            texts.append(raw)
    return texts


def release(
    chapters: Iterable[Chapter],
    *,
    out: pathlib.Path = DEFAULT_OUT,
    course_dir: pathlib.Path = course.DEFAULT_COURSE_DIR,
    tests_dir: pathlib.Path | None = None,
    log: Callable[[str], None] = print,
) -> list[pathlib.Path]:
    """Write the student version of each chapter to ``out/<id>/<notebook>.ipynb``; return the paths.

    Every chapter's markup is checked first; a chapter whose markup is broken is not released, and after the
    others are, :class:`MarkupError` lists its problems. After nbgrader has made a version, it is searched for every line of the chapter's solutions, hidden tests,
    written solutions and graded outputs (:func:`coursework.notebook.leaks`); a version that contains one is
    deleted and :class:`LeakError` raised. ``tests_dir``: a course's private tests
    (:func:`coursework.course.source_bytes`).
    """
    chapters = list(chapters)
    if not chapters:
        raise ValueError("no chapters to release (none under book/ yet?)")
    problems = check(chapters)
    out = pathlib.Path(out)
    written = []
    for ch in chapters:
        if ch.id in problems:
            log(f"{ch.id}: NOT released, its exercise markup is broken (see below)")
            continue
        released = course.generate(ch, course_dir, tests_dir)
        dest = out / ch.id
        if dest.exists():
            shutil.rmtree(dest)
        dest.mkdir(parents=True)
        shutil.copy2(released, dest / released.name)
        parsed = notebook.read(pathlib.Path(course_dir) / "source" / ch.id / ch.path.name)
        found = notebook.leaks(parsed, released_texts(dest))
        if found:
            shutil.rmtree(dest)
            raise LeakError(f"{ch.id}: the student version contains solution lines, e.g. {found[:3]}")
        pts = sum(parsed.points(e) for e in parsed.graded)
        log(
            f"{ch.id}: {dest / released.name}  ({len(parsed.exercises)} exercises, {len(parsed.graded)} graded, "
            f"{pts:g} points)"
        )
        written.append(dest / released.name)
    if problems:
        raise MarkupError("\n".join(f"{cid}:\n  " + "\n  ".join(errs) for cid, errs in problems.items()))
    return written
