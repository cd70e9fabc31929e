"""Sphinx additions of the book: exercises and figures numbered by chapter ("Exercise III.6.2", "Fig. III.6.1"),
and repairs of the theme's HTML (a script written twice, navigation toggles without an accessible name,
reference-list entries with a role that their list may not contain).

sphinx-exercise numbers exercises with Sphinx's figure-number machinery, which counts across the whole book
when the table of contents is not numbered ("Exercise 20" for III.6's first). After Sphinx has assigned the
numbers, this extension renumbers every chapter's exercises (and figures) 1, 2, ... in document order, prefixed with the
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
        prefix = chapter_prefix(docname)
        for kind in ("exercise", "figure"):
            numbers = types.get(kind)
            if not numbers:
                continue
            ordered = sorted(numbers, key=lambda ident: numbers[ident])
            for i, ident in enumerate(ordered, 1):
                numbers[ident] = (*prefix, i) if prefix else (i,)
    return []


# The theme's navigation toggles are <summary> elements with only an icon inside: give them a name that a screen
# reader can say (axe-core's rule summary-name).
_TOGGLE = '<summary><span class="toctree-toggle" role="presentation">'
_NAMED_TOGGLE = '<summary aria-label="Show or hide the pages of this section"><span class="toctree-toggle" role="presentation">'




def _drop_repeated_inline_scripts(text: str) -> str:
    """sphinx-thebe's inline configuration is written into the head twice (Jupyter Book and the theme both load
    the extension); the second ``const THEBE_JS_URL`` is a JavaScript error. Keep the first of identical lines."""
    seen, out = set(), []
    for line in text.split("\n"):
        key = line.strip()
        if key.startswith("<script>") and key.endswith("</script>"):
            if key in seen:
                continue
            seen.add(key)
        out.append(line)
    return "\n".join(out)


# docutils marks the entries of a reference list role="doc-biblioentry" inside a role="list": a list's children
# must be list items (axe-core: aria-required-children, critical), and DPUB-ARIA deprecates doc-biblioentry.
_BIBENTRY = 'role="doc-biblioentry"'
_LISTITEM = 'role="listitem"'


def polish_html(app, exc):
    if exc is not None or app.builder.format != "html":
        return
    for path in pathlib.Path(app.outdir).rglob("*.html"):
        text = path.read_text(encoding="utf-8")
        new = _drop_repeated_inline_scripts(text.replace(_TOGGLE, _NAMED_TOGGLE).replace(_BIBENTRY, _LISTITEM))
        if new != text:
            path.write_text(new, encoding="utf-8")


def setup(app):
    # after Sphinx's TocTreeCollector has assigned figure numbers in the same event (priority 500)
    app.connect("env-get-updated", renumber_exercises, priority=900)
    app.connect("build-finished", polish_html)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
