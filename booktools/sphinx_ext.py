"""Sphinx additions of the book: exercises numbered by chapter ("Exercise III.6.2").

sphinx-exercise numbers exercises with Sphinx's figure-number machinery, which counts across the whole book
when the table of contents is not numbered ("Exercise 20" for III.6's first). After Sphinx has assigned the
numbers, this extension renumbers every chapter's exercises 1, 2, ... in document order, prefixed with the
chapter's id taken from its file name (``book/part3_modeling/iii_6_…`` -> ``III.6``). References to an exercise
(``{ref}``, ``{numref}``) use the same numbers, since they read the same table.
"""

from __future__ import annotations

import pathlib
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


def dedupe_scripts(app, pagename, templatename, context, doctree):
    """sphinx-thebe's inline configuration ends up on each page twice (Jupyter Book and the theme both add the
    extension); the second ``const THEBE_JS_URL`` is a JavaScript error. Keep one copy of every script."""
    scripts = context.get("script_files")
    if not scripts:
        return
    seen, kept = set(), []
    for s in scripts:
        key = (getattr(s, "filename", str(s)), tuple(sorted((k, str(v)) for k, v in getattr(s, "attributes", {}).items())))
        if key not in seen:
            seen.add(key)
            kept.append(s)
    scripts[:] = kept


# The theme's navigation toggles are <summary> elements with only an icon inside: give them a name that a screen
# reader can say (axe-core's rule summary-name).
_TOGGLE = '<summary><span class="toctree-toggle" role="presentation">'
_NAMED_TOGGLE = '<summary aria-label="Show or hide the pages of this section"><span class="toctree-toggle" role="presentation">'


def name_toggles(app, exc):
    if exc is not None or app.builder.format != "html":
        return
    for path in pathlib.Path(app.outdir).rglob("*.html"):
        text = path.read_text(encoding="utf-8")
        if _TOGGLE in text:
            path.write_text(text.replace(_TOGGLE, _NAMED_TOGGLE), encoding="utf-8")


def setup(app):
    # after Sphinx's TocTreeCollector has assigned figure numbers in the same event (priority 500)
    app.connect("env-get-updated", renumber_exercises, priority=900)
    app.connect("html-page-context", dedupe_scripts, priority=999)
    app.connect("build-finished", name_toggles)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
