"""What the coursework tests run on: every chapter of the book (found, not listed) plus the fixture notebooks."""

from __future__ import annotations

import pathlib
import runpy

from coursework import notebook, student

ROOT = pathlib.Path(__file__).resolve().parents[2]
HERE = pathlib.Path(__file__).resolve().parent
FIXTURES = HERE / "fixtures"
MUTANT_DIRS = [HERE / "mutants", FIXTURES / "mutants"]
FIXTURE = FIXTURES / "fixture_1_quaternion_drills.ipynb"
FIXTURE_2 = FIXTURES / "fixture_2_guarded_exercises.ipynb"


def chapters() -> list[notebook.Chapter]:
    """The book's chapters (``book/part*/<id>_<subject>.ipynb``) and the fixture notebooks, in that order."""
    fixtures = [notebook.chapter_from_path(p) for p in sorted(FIXTURES.glob("*.ipynb"))]
    return notebook.discover() + sorted(fixtures, key=lambda c: c.sort_key)


def mutant_files() -> list[pathlib.Path]:
    return sorted(p for d in MUTANT_DIRS for p in d.glob("*.py") if p.name != "__init__.py")


def mutants() -> dict[str, str]:
    """Every deliberately wrong solution, keyed by the grade id of the solution cell it replaces."""
    out: dict[str, str] = {}
    for path in mutant_files():
        for gid, src in runpy.run_path(str(path)).get("MUTANTS", {}).items():
            if gid in out:
                raise ValueError(f"{path.name}: a second mutant for {gid}")
            out[gid] = src
    return out


def reference(parsed: notebook.ChapterNotebook) -> dict[str, str]:
    """The chapter's own solutions, as a student would type them (without the BEGIN/END SOLUTION lines)."""
    return {
        parsed.grade_id(i): student.without_solution_markers(parsed.cell_source(i))
        for e in parsed.graded
        for i in e.solution_cells
    }


def mutants_of(parsed: notebook.ChapterNotebook) -> dict[str, str]:
    solution_ids = set(reference(parsed))
    return {gid: src for gid, src in mutants().items() if gid in solution_ids}
