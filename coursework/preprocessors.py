"""nbgrader preprocessors for the book's notebooks, plugged into nbgrader's own pipelines by :mod:`coursework.course`.

``PrepareStudentVersion`` runs first in ``generate_assignment``: it checks the chapter's exercise markup, locks the
setup cell, removes the book's solution markup and written solutions (:mod:`coursework.student`), adds the note
for students and records where the version came from. nbgrader's ``ClearSolutions`` and ``ClearHiddenTests``
then remove the graded solutions and the hidden tests, as usual. ``ClearGradedOutputs`` replaces nbgrader's
``ClearOutput`` so that the derivation keeps its figures while the graded cells lose theirs. ``GradingExecute``
is nbgrader's ``Execute`` with a longer time limit for the setup cell, whose imports can be slow on a busy
machine.
"""

from __future__ import annotations

import json
import re

from nbgrader.preprocessors import ClearOutput, Execute, NbGraderPreprocessor
from traitlets import Integer, Unicode

from coursework import myst, notebook, student


class PrepareStudentVersion(NbGraderPreprocessor):
    """Check the markup, lock the setup cell, strip the book's solutions, add the students' note."""

    commit = Unicode("unknown", help="The book's git commit the version is made from").tag(config=True)
    install = Unicode("", help="The command that installs the companion package outside the book's environment").tag(
        config=True
    )
    timeout = Integer(60, help="The per-cell time limit of grading (s), stated in the students' note").tag(config=True)

    def preprocess(self, nb, resources):
        name = resources.get("nbgrader", {}).get("notebook", "chapter")
        parsed = notebook.parse(nb, f"{name}.ipynb")
        if parsed.errors:
            raise ValueError(f"{name}: the exercise markup is broken:\n  " + "\n  ".join(parsed.errors))
        graded = [(e.number, e.label, parsed.points(e)) for e in parsed.graded]
        ungraded = {e.label for e in parsed.exercises if not e.graded}
        source_sha = parsed.sha256()
        eqs = myst.equation_numbers([c.source for c in nb.cells if c.cell_type == "markdown"])
        student.lock_setup_cell(nb)
        student.strip_book_solutions(nb, ungraded)
        for cell in nb.cells:  # plain Jupyter shows MyST raw: render it
            if cell.cell_type == "markdown":
                cell.source = myst.render(cell.source, eqs)
        label, title = _title(nb, name)
        header = student.student_header(label, title, self.commit, graded, self.install, self.timeout,
                                        max(300, 4 * self.timeout))
        at = 1 if nb.cells and nb.cells[0].cell_type == "markdown" else 0
        nb.cells.insert(at, _markdown(header))
        m = notebook.CHAPTER_STEM.match(name)
        nb.metadata["coursework"] = {
            "chapter": m["id"] if m else name,
            "notebook": name,
            "source_sha256": source_sha,
            "commit": self.commit,
        }
        return nb, resources


class ClearGradedOutputs(ClearOutput):
    """nbgrader's ClearOutput, applied only to nbgrader cells: the derivation keeps its stored figures."""

    def preprocess_cell(self, cell, resources, cell_index):
        if cell.cell_type == "code" and notebook.nbgrader_meta(cell):
            return super().preprocess_cell(cell, resources, cell_index)
        return cell, resources


class GradingExecute(Execute):
    """nbgrader's Execute (per-cell time limit, interrupt on timeout) with its own limit for the setup cell.

    With ``progress`` set, each graded cell is appended to that file (one JSON object a line) as soon as it has
    run, so that when the kernel later dies or hangs and nbgrader abandons the notebook, the exercises that
    were already graded need not be run again.
    """

    setup_timeout = Integer(300, help="Time limit (s) for the setup cell").tag(config=True)
    progress = Unicode("", help="File to append each executed graded cell to (JSON lines)").tag(config=True)

    def _get_timeout(self, cell):
        if cell is not None and notebook.nbgrader_meta(cell).get("grade_id") == student.SETUP_ID:
            return self.setup_timeout
        return super()._get_timeout(cell)

    def preprocess_cell(self, cell, resources, index):
        cell, resources = super().preprocess_cell(cell, resources, index)
        if self.progress and notebook.nbgrader_meta(cell).get("grade_id"):
            with open(self.progress, "a") as f:
                f.write(json.dumps(cell) + "\n")
        return cell, resources


def _markdown(text):
    import nbformat

    return nbformat.v4.new_markdown_cell(text)


def _title(nb, name: str) -> tuple[str, str]:
    """(``III.6``, ``Uniform random rotations``) from the title cell ``# III.6 Uniform random rotations``."""
    m = notebook.CHAPTER_STEM.match(name)
    default = (m["id"].replace("_", ".").upper() if m else name, "")
    for cell in nb.cells:
        if cell.cell_type != "markdown":
            continue
        h = re.search(r"^#\s+(\S+)\s+(.*)$", cell.source, re.MULTILINE)
        if h:
            return h[1], h[2].strip()
        return default
    return default
