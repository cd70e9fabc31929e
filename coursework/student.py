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


ANSWER_CELL = "**Your answer** (not graded): double-click this cell and write it here."


def strip_book_solutions(nb, ungraded: frozenset[str] | set[str] = frozenset()) -> None:
    """Remove the book's solution markup and written solutions from ``nb`` in place (see the module docstring).

    After the statement of each exercise whose label is in ``ungraded`` a markdown cell is added for the answer.
    """
    import nbformat

    cells = []
    inside = False
    number = 0
    label = None
    for cell in nb.cells:
        if cell.cell_type != "markdown":
            if inside and not is_graded_cell(cell):
                continue
            cells.append(cell)
            continue
        kept: list[str] = []
        answer = False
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
                label = seg.options.get("label")
                kept.append(exercise_heading(number, seg.arg))
            elif seg.name == "exercise-end":
                answer = answer or label in ungraded
            elif seg.name == "exercise":
                number += 1
                kept.append(exercise_heading(number, seg.arg))
                kept.extend(seg.body)
                answer = answer or seg.options.get("label") in ungraded
            else:
                kept.extend(seg.lines)
        text = "\n".join(kept).strip("\n")
        if text.strip():
            cell.source = text
            cells.append(cell)
        if answer:
            cells.append(nbformat.v4.new_markdown_cell(ANSWER_CELL))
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


def student_header(
    chapter_label: str, title: str, commit: str, exercises: list[tuple[int, str, float]], install: str,
    timeout: int = 60, setup_timeout: int = 300,
) -> str:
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
            f"> * Grading runs each exercise on its own, with a time limit of {timeout} s per cell ({setup_timeout} s for "
            "the first cell). A tests cell scores its points when it runs to its end without an error; an exercise "
            "whose tests fail or run past the limit scores zero there, and the other exercises are graded regardless. "
            "Code that changes the libraries or the tests (patching `np.allclose`, say) scores zero and is shown to "
            "your instructor.",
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


def normalise(submitted, release):
    """A submission with its accidents undone, and what was done (``{grade id: [notes]}``).

    Jupyter keeps a cell's metadata when the cell is copied, and students edit what they should not; so:

    * a second cell with a solution cell's grade id (a copy) loses the metadata and counts as code the student
      added next to the exercise: both copies run, in order, as they would in Jupyter;
    * a copy of a read-only cell (setup, tests) is ignored;
    * a read-only cell whose source or metadata was edited is noted ("the original was restored and used");
    * a cell whose grade id the release does not know loses its nbgrader metadata; if its source is that of a
      read-only cell (its metadata was edited), it is dropped, as the original is restored anyway;
    * a solution cell gets the release's metadata back (points, flags), whatever the student's Jupyter did to it.
    """
    nb = copy.deepcopy(submitted)
    rel = {nbgrader_meta(c)["grade_id"]: c for c in release.cells if nbgrader_meta(c).get("grade_id")}
    locked_src = {_norm(c.source): gid for gid, c in rel.items() if nbgrader_meta(c).get("locked") and c.source.strip()}
    notes: dict[str, list[str]] = {}

    def note(gid, text):
        if text not in notes.setdefault(gid, []):
            notes[gid].append(text)

    def what(gid):
        return "setup cell" if gid == SETUP_ID else f"tests cell {gid}"

    seen, cells = set(), []
    for cell in nb.cells:
        meta = nbgrader_meta(cell)
        gid = meta.get("grade_id")
        if gid and gid in rel:
            rmeta = nbgrader_meta(rel[gid])
            if gid in seen:
                if rmeta.get("locked"):
                    note(gid, f"a copy of the read-only {what(gid)} was ignored")
                    continue
                cell.metadata.pop("nbgrader", None)
                note(gid, f"the solution cell {gid} appears twice (a copied cell); both copies were run, in order")
                cells.append(cell)
                continue
            seen.add(gid)
            if rmeta.get("locked"):
                edited = [w for w, bad in (("source", _norm(cell.source) != _norm(rel[gid].source)), ("metadata", meta != rmeta)) if bad]
                if edited:
                    note(gid, f"the read-only {what(gid)} was edited ({' and '.join(edited)}); the original was restored and used")
            else:
                cell.metadata["nbgrader"] = copy.deepcopy(rmeta)
            cells.append(cell)
            continue
        if meta:
            cell.metadata.pop("nbgrader", None)
        if cell.cell_type == "code" and _norm(cell.source) in locked_src:
            gid0 = locked_src[_norm(cell.source)]
            if gid0 in seen or any(nbgrader_meta(c).get("grade_id") == gid0 for c in nb.cells):
                note(gid0, f"a copy of the read-only {what(gid0)} was ignored")
            else:
                note(gid0, f"the read-only {what(gid0)} was edited (metadata); the original was restored and used")
            continue
        cells.append(cell)
    nb.cells = cells
    for gid, rc in rel.items():
        if gid not in seen and nbgrader_meta(rc).get("locked") and gid != SETUP_ID:
            if not any(f"{what(gid)} was edited" in n for n in notes.get(gid, [])):
                note(gid, f"the read-only {what(gid)} was deleted; the original was put back and used")
    return nb, notes


def strip_magics(source: str) -> str:
    """Cell source without IPython magic and shell lines (``%matplotlib inline``, ``!pip …``)."""
    return "\n".join(line for line in source.split("\n") if not _MAGIC_LINE.match(line))
