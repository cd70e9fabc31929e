"""Sphinx additions of the book: exercises numbered by chapter ("Exercise III.6.2").

sphinx-exercise numbers exercises with Sphinx's figure-number machinery, which counts across the whole book
when the table of contents is not numbered ("Exercise 20" for III.6's first). After Sphinx has assigned the
numbers, this extension renumbers every chapter's exercises 1, 2, ... in document order, prefixed with the
chapter's id taken from its file name (``book/part3_modeling/iii_6_…`` -> ``III.6``). References to an exercise
(``{ref}``, ``{numref}``) use the same numbers, since they read the same table.
"""

from __future__ import annotations

import posixpath
import re

CHAPTER = re.compile(r"^([iv]+)_(\d+)_")


def chapter_prefix(docname: str) -> tuple[str, int] | None:
    m = CHAPTER.match(posixpath.basename(docname))
    return (m.group(1).upper(), int(m.group(2))) if m else None


def renumber_exercises(app, env):
    for docname, types in env.toc_fignumbers.items():
        numbers = types.get("exercise")
        if not numbers:
            continue
        prefix = chapter_prefix(docname)
        ordered = sorted(numbers, key=lambda ident: numbers[ident])
        for i, ident in enumerate(ordered, 1):
            numbers[ident] = (*prefix, i) if prefix else (i,)
    return []


def setup(app):
    # after Sphinx's TocTreeCollector has assigned figure numbers in the same event (priority 500)
    app.connect("env-get-updated", renumber_exercises, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
