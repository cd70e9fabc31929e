"""What a student version keeps of a chapter, and how a submission is prepared for grading.

The student version of a chapter is made by nbgrader's ``generate_assignment`` (see :mod:`coursework.course`)
with the steps below added in front of nbgrader's own. nbgrader replaces the code between ``### BEGIN
SOLUTION`` and ``### END SOLUTION`` by a stub and removes the hidden tests; it knows nothing of the book's
sphinx-exercise markup, so :func:`strip_book_solutions` removes what the book hides behind a *Solution*
toggle and nbgrader would otherwise leave in place:

* every ``solution-start`` … ``solution-end`` block (the directives themselves, the explanation written inside
  them, and any code cell in them that is not an nbgrader cell, with its outputs) and every ``{solution}``
  directive; the nbgrader cells inside a block (the stub to fill in and the tests cell) stay;
* the ``exercise-start`` / ``exercise-end`` (and ``{exercise}``) directives, which plain Jupyter would show as
  raw code fences, become a heading "Exercise n: title" above the statement, which stays.

Everything else (the derivation, its code and its stored figures) is left as the book has it; stored outputs are
cleared only in the graded cells (:func:`clear_graded_outputs`). The first code cell, the setup cell every graded
exercise builds on, is made a locked nbgrader cell (:func:`lock_setup_cell`), so a student's edit to it is undone
before grading.
"""

from __future__ import annotations

import copy
import re

from coursework.notebook import Block, first_code_cell, is_graded_cell, nbgrader_meta, split_markdown

#: grade id given to the setup cell of every student version.
SETUP_ID = "coursework-setup"

_MAGIC_LINE = re.compile(r"^\s*(!|%)")


def lock_setup_cell(nb) -> None:
    """Mark the first code cell as a locked, read-only nbgrader cell (restored from the source when grading)."""
    i = first_code_cell(nb)
    if i is None:
        raise ValueError("the notebook has no code cell to use as the setup cell")
    nb.cells[i].metadata["nbgrader"] = {
        "grade": False,
        "solution": False,
        "locked": True,
        "grade_id": SETUP_ID,
        "schema_version": 3,
        "task": False,
    }


def exercise_heading(number: int, title: str) -> str:
    return f"### Exercise {number}" + (f": {title}" if title else "")


def strip_book_solutions(nb) -> None:
    """Remove the book's solution markup and written solutions from ``nb`` in place (see the module docstring)."""
    cells = []
    inside = False
    number = 0
    for cell in nb.cells:
        if cell.cell_type != "markdown":
            if inside and not is_graded_cell(cell):
                continue
            cells.append(cell)
            continue
        kept: list[str] = []
        for seg in split_markdown(cell.source):
            if isinstance(seg, str):
                if not inside:
                    kept.append(seg)
                continue
            assert isinstance(seg, Block)
            if seg.name == "solution-start":
                inside = True
            elif seg.name == "solution-end":
                inside = False
            elif seg.name == "solution" or inside:
                pass
            elif seg.name == "exercise-start":
                number += 1
                kept.append(exercise_heading(number, seg.arg))
            elif seg.name == "exercise-end":
                pass
            elif seg.name == "exercise":
                number += 1
                kept.append(exercise_heading(number, seg.arg))
                kept.extend(seg.body)
            else:
                kept.extend(seg.lines)
        text = "\n".join(kept).strip("\n")
        if text.strip():
            cell.source = text
            cells.append(cell)
    if inside:
        raise ValueError("solution-start without solution-end")
    nb.cells = cells


def clear_graded_outputs(nb) -> None:
    """Clear stored outputs and execution counts of the nbgrader cells (solution, tests, setup)."""
    for cell in nb.cells:
        if cell.cell_type == "code" and nbgrader_meta(cell):
            cell.outputs = []
            cell.execution_count = None
            cell.metadata.pop("execution", None)


def student_header(chapter_label: str, title: str, commit: str, exercises: list[tuple[int, str, float]], install: str) -> str:
    """The note at the top of a student version: what to do, how it is graded, how to submit."""
    graded = ", ".join(f"exercise {n} ({_pts(p)})" for n, _, p in exercises)
    total = sum(p for _, _, p in exercises)
    return "\n".join(
        [
            f"> **Coursework: the student version of {chapter_label}{(' ' + title) if title else ''}**, made by "
            f"`make assignments` from the book at commit `{commit}`. The derivation and its figures are as in the "
            "book; the solutions are not.",
            ">",
            f"> * Graded: {graded}; {_pts(total)} in all. Fill in each cell that says `# YOUR CODE HERE` (and delete "
            "its `raise NotImplementedError()`), then run the locked tests cell below it. Those tests are a part of "
            "the tests used for grading.",
            "> * A graded exercise may use only the imports of the first code cell and what you write in the "
            "exercise's own cells (a cell you add next to an exercise counts as its own). Do not rename the "
            "functions, delete the exercise's cells or edit the tests: the tests are restored before grading.",
            "> * Grading runs every cell with a time limit. An exercise whose tests raise an error, write to "
            "stderr or run past the limit scores zero; the other exercises are graded regardless.",
            f"> * Submit this `.ipynb` file. Working outside the book's environment (e.g. on Colab)? First run "
            f"`{install}` and install what the first cell imports.",
        ]
    )


def _pts(p: float) -> str:
    p = float(p)
    text = f"{p:g}"
    return f"{text} point" + ("" if p == 1 else "s")


# --------------------------------------------------------------------------------------------------
# Submissions
# --------------------------------------------------------------------------------------------------


def _norm(source: str) -> str:
    return "\n".join(line.rstrip() for line in source.strip().split("\n"))


def prepare_submission(student, release, *, full: bool = False):
    """The notebook that is graded, from a student's notebook and the released student version.

    The student's graded cells are what is graded; nbgrader (``OverwriteCells``) later restores the locked cells
    (setup and tests, hidden tests included) from the gradebook. Here:

    * a setup or tests cell the student deleted is put back from the release (a deleted solution cell is not:
      that exercise then fails);
    * unless ``full``, the notebook is *trimmed*: the book's own derivation cells, unchanged, are dropped (graded
      exercises do not depend on them, and running them would cost minutes per student), as are markdown cells;
      code cells the student added or changed are kept, so a helper written in a new cell still counts;
    * lines of IPython magics and shell escapes (``%pip …``, ``!cmd``) are dropped from cells the student added.
    """
    nb = copy.deepcopy(student)
    rel_graded = [c for c in release.cells if nbgrader_meta(c).get("grade_id")]
    have = {nbgrader_meta(c).get("grade_id") for c in nb.cells if nbgrader_meta(c).get("grade_id")}
    # Put back missing locked cells (setup first; a tests cell after the cell that precedes it in the release).
    for k, rc in enumerate(rel_graded):
        gid = nbgrader_meta(rc)["grade_id"]
        if gid in have or not nbgrader_meta(rc).get("locked"):
            continue
        cell = copy.deepcopy(rc)
        pos = 0
        for prev in reversed(rel_graded[:k]):
            pid = nbgrader_meta(prev)["grade_id"]
            idx = next((j for j, c in enumerate(nb.cells) if nbgrader_meta(c).get("grade_id") == pid), None)
            if idx is not None:
                pos = idx + 1
                break
        nb.cells.insert(pos, cell)
        have.add(gid)
    if full:
        return nb
    book_code = {_norm(c.source) for c in release.cells if c.cell_type == "code" and not nbgrader_meta(c)}
    kept = []
    for cell in nb.cells:
        meta = nbgrader_meta(cell)
        if meta.get("grade_id"):
            kept.append(cell)
        elif cell.cell_type == "code" and cell.source.strip() and _norm(cell.source) not in book_code:
            cell.source = "\n".join(line for line in cell.source.split("\n") if not _MAGIC_LINE.match(line))
            if cell.source.strip():
                kept.append(cell)
    nb.cells = kept
    return nb


def owners(nb, exercise_ids: dict[str, str]) -> list[str | None]:
    """For each cell of a prepared submission, the exercise it belongs to (``None``: setup or no exercise).

    ``exercise_ids`` maps a graded cell's grade id to its exercise label. A cell the student added belongs to
    the exercise of the next graded cell after it; cells after the last graded cell belong to none.
    """
    out: list[str | None] = [None] * len(nb.cells)
    nxt = None
    for j in range(len(nb.cells) - 1, -1, -1):
        gid = nbgrader_meta(nb.cells[j]).get("grade_id")
        if gid == SETUP_ID:
            out[j] = None
            continue
        if gid in exercise_ids:
            nxt = exercise_ids[gid]
        out[j] = nxt
    return out


def isolate(prepared, exercise_ids: dict[str, str], label: str):
    """The prepared submission cut down to the setup cell and the cells of exercise ``label``."""
    nb = copy.deepcopy(prepared)
    own = owners(nb, exercise_ids)
    nb.cells = [
        c for c, o in zip(nb.cells, own) if o == label or nbgrader_meta(c).get("grade_id") == SETUP_ID
    ]
    return nb


def substitute(release, sources: dict[str, str]):
    """A copy of a student version with the source of the solution cells named in ``sources`` replaced.

    This is how the tests make a perfect student (the reference solutions) and a wrong one (the mutants).
    """
    nb = copy.deepcopy(release)
    for cell in nb.cells:
        gid = nbgrader_meta(cell).get("grade_id")
        if gid in sources:
            cell.source = sources[gid]
    return nb


def without_solution_markers(source: str) -> str:
    """A solution cell's source as a student would write it: the ``### BEGIN/END SOLUTION`` lines dropped."""
    return "\n".join(line for line in source.split("\n") if "BEGIN SOLUTION" not in line and "END SOLUTION" not in line)
