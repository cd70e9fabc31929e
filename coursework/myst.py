"""MyST markup rendered as the plain Markdown Jupyter shows: what a student version's text cells need.

The book's notebooks are written for Jupyter Book: ``{cite}`key``` roles, numbered equations ``$$ … $$ (label)``
referred to with ``{eq}`label```, ``{doc}``/``{ref}`` links, and ``:::{admonition}`` boxes. Plain Jupyter (and
Colab) shows those raw. :func:`render` turns them into what they mean: citations as "(Shoemake 1992)", equation
references as the equation's number "(3)" (with ``\\tag{3}`` in the display), links as their text, admonitions
and other boxes as block quotes with a bold title.
"""

from __future__ import annotations

import functools
import pathlib
import re

from coursework.notebook import ROOT, Block, split_markdown

BIB = ROOT / "references.bib"

_ROLE = re.compile(r"\{(?P<name>[a-z][\w:-]*)\}`(?P<body>[^`]*)`")
_DISPLAY_LABEL = re.compile(r"^\$\$\s*\((?P<label>[\w:.-]+)\)\s*$")


@functools.lru_cache(maxsize=4)
def bibliography(path: pathlib.Path = BIB) -> dict[str, tuple[str, str]]:
    """``key -> (authors as cited, year)`` from a BibTeX file (editors when there are no authors)."""
    out = {}
    if not pathlib.Path(path).is_file():
        return out
    text = pathlib.Path(path).read_text(encoding="utf-8")
    for m in re.finditer(r"@\w+\s*\{\s*([^,\s]+)\s*,(.*?)\n\}", text, re.S):
        key, body = m[1], m[2]
        fields = {f[0].lower(): f[1] for f in re.findall(r"(\w+)\s*=\s*[{\"](.*?)[}\"]\s*,?\s*$", body, re.M)}
        names = fields.get("author") or fields.get("editor") or key
        people = [p.strip() for p in re.split(r"\s+and\s+", names.replace("{", "").replace("}", "")) if p.strip()]
        last = [p.split(",")[0].strip() if "," in p else p.split()[-1] for p in people]
        if len(last) == 1:
            who = last[0]
        elif len(last) == 2:
            who = f"{last[0]} and {last[1]}"
        else:
            who = f"{last[0]} et al."
        out[key] = (who, re.sub(r"\D", "", fields.get("year", "")) or "n.d.")
    return out


def equation_numbers(cells: list[str]) -> dict[str, int]:
    """Labels of the numbered display equations of a notebook's markdown cells, numbered 1, 2, … in order."""
    numbers: dict[str, int] = {}
    for text in cells:
        for line in text.split("\n"):
            m = _DISPLAY_LABEL.match(line.strip())
            if m and m["label"] not in numbers:
                numbers[m["label"]] = len(numbers) + 1
    return numbers


def _cite(body: str, bib: dict, textual: bool) -> str:
    parts = []
    for key in (k.strip() for k in body.split(",") if k.strip()):
        who, year = bib.get(key, (key, ""))
        parts.append(f"{who} ({year})" if textual else f"{who} {year}".strip())
    return "; ".join(parts) if textual else "(" + "; ".join(parts) + ")"


@functools.lru_cache(maxsize=256)
def _doc_title(target: str) -> str:
    """The first heading of the book's page ``target`` (a notebook or Markdown file), else the name."""
    import json

    name = target.strip().split("/")[-1]
    for path in sorted((ROOT / "book").rglob(name + ".*")):
        try:
            if path.suffix == ".ipynb":
                cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
                text = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
            elif path.suffix == ".md":
                text = path.read_text(encoding="utf-8")
            else:
                continue
        except (OSError, ValueError, KeyError):
            continue
        m = re.search(r"^#\s+(.+)$", text, re.M)
        if m:
            return m[1].strip()
    return name.replace("_", " ")


def _link_text(body: str, doc: bool = False) -> str:
    m = re.match(r"^(?P<text>.*?)\s*<(?P<target>[^>]+)>$", body.strip())
    if m:
        return m["text"].strip() or m["target"]
    return _doc_title(body) if doc else body.strip().split("/")[-1]


def render_roles(text: str, eqs: dict[str, int], bib: dict) -> str:
    def sub(m):
        name, body = m["name"], m["body"]
        if name.startswith("cite"):
            return _cite(body, bib, textual=name in ("cite:t", "cite:ts"))
        if name == "eq":
            n = eqs.get(body.strip())
            return f"({n})" if n else f"({body.strip()})"
        if name == "math":
            return f"${body}$"
        if name in ("doc", "ref", "numref", "term", "download", "prf:ref", "abbr"):
            return _link_text(body, doc=name == "doc")
        return body

    return _ROLE.sub(sub, text)


_BOXES = {"note", "tip", "hint", "important", "warning", "caution", "attention", "danger", "error", "seealso", "admonition"}


def render(text: str, eqs: dict[str, int] | None = None, bib: dict | None = None) -> str:
    """A markdown cell's MyST rendered as plain Markdown (see the module docstring)."""
    eqs = eqs or {}
    bib = bibliography() if bib is None else bib
    out: list[str] = []
    for seg in split_markdown(text):
        if isinstance(seg, str):
            m = _DISPLAY_LABEL.match(seg.strip())
            if m:
                n = eqs.get(m["label"])
                # the number goes into the display itself: KaTeX and MathJax show \tag
                while out and not out[-1].strip():
                    out.pop()
                if out and out[-1].strip() != "$$" and n:
                    out.append(f"\\tag{{{n}}}")
                out.append("$$")
                continue
            out.append(render_roles(seg, eqs, bib))
            continue
        assert isinstance(seg, Block)
        if seg.name is None:  # a code block: as it is
            out.extend(seg.lines)
        elif seg.name in _BOXES:
            title = seg.arg if seg.name == "admonition" else (seg.name.capitalize() + (f": {seg.arg}" if seg.arg else ""))
            body = render("\n".join(seg.body), eqs, bib)
            out.append(f"> **{render_roles(title, eqs, bib)}**" if title else ">")
            out.append(">")
            out.extend("> " + line if line.strip() else ">" for line in body.split("\n"))
        elif seg.name == "math":
            out += ["$$", *seg.body, "$$"]
        elif seg.name in ("figure", "image"):
            caption = render("\n".join(seg.body), eqs, bib).strip()
            out.append(f"![{caption or seg.options.get('alt', '')}]({seg.arg})")
        elif seg.name in ("bibliography", "tableofcontents", "toctree"):
            continue
        else:
            body = render("\n".join(seg.body), eqs, bib)
            out.append(f"> **{seg.name}{(' ' + seg.arg) if seg.arg else ''}**")
            out.append(">")
            out.extend("> " + line if line.strip() else ">" for line in body.split("\n"))
    return "\n".join(out)
