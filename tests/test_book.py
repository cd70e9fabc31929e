"""The book's structure: every notebook committed executed and clean; the table of contents complete."""

from __future__ import annotations

import json
import pathlib
import re

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "book").rglob("*.ipynb"))
NOTEBOOKS = [p for p in NOTEBOOKS if ".ipynb_checkpoints" not in p.parts]


def _toc_files() -> list[str]:
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    files = [toc["root"]]

    def walk(node):
        if isinstance(node, dict):
            if "file" in node:
                files.append(node["file"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(toc.get("parts", []))
    return files


def _resolve(entry: str) -> pathlib.Path | None:
    for suffix in ("", ".md", ".ipynb"):
        p = ROOT / (entry + suffix)
        if p.is_file():
            return p
    return None


def test_there_are_notebooks():
    assert NOTEBOOKS, "no notebooks found under book/"


def test_every_toc_entry_exists():
    missing = [f for f in _toc_files() if _resolve(f) is None]
    assert not missing, f"_toc.yml lists files that do not exist: {missing}"


def test_every_page_is_in_the_toc():
    listed = {_resolve(f) for f in _toc_files()}
    pages = [p for p in (ROOT / "book").rglob("*") if p.suffix in {".md", ".ipynb"} and ".ipynb_checkpoints" not in p.parts]
    orphans = [str(p.relative_to(ROOT)) for p in pages if p not in listed]
    assert not orphans, f"pages missing from _toc.yml: {orphans}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_stored_executed_in_order_without_errors(path):
    nb = json.loads(path.read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code" and "".join(c["source"]).strip()]
    assert code, "a chapter without code"
    counts = [c.get("execution_count") for c in code]
    assert all(isinstance(n, int) for n in counts), f"unexecuted code cells in {path.name}"
    assert counts == list(range(1, len(code) + 1)), f"{path.name} was not run top to bottom in one kernel: {counts}"
    for c in code:
        for out in c.get("outputs", []):
            assert out.get("output_type") != "error", f"{path.name} stores an error: {out.get('ename')}"
            if out.get("output_type") == "stream" and out.get("name") == "stderr":
                pytest.fail(f"{path.name} stores stderr output: {''.join(out.get('text', ''))[:200]}")
    assert nb["metadata"].get("kernelspec", {}).get("name") == "python3"
    # Stored widget state makes the built page load require.js from a CDN (myst-nb's ipywidgets support): the
    # book must read offline, and its widgets are for people running the notebook (`make execute` stores none).
    assert "widgets" not in nb["metadata"], f"{path.name} stores ipywidgets state (the page would need the network)"


CHAPTERS = [p for p in NOTEBOOKS if re.match(r"^[iv]+_\d+_", p.stem)]


@pytest.mark.parametrize("path", CHAPTERS, ids=[p.stem for p in CHAPTERS])
def test_chapter_follows_the_recipe(path):
    nb = json.loads(path.read_text())
    md = ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown"]
    gem_id = path.stem.split("_")[0].upper() + "." + path.stem.split("_")[1]
    assert md[0].lstrip().startswith(f"# {gem_id} "), f"first cell must be the title '# {gem_id} …'"
    assert "{cite}" in md[0], "the title cell cites the gem"
    assert "gems." in md[0], "the title cell names the module"
    assert "After this chapter" in md[0]
    text = "\n".join(md)
    assert "{exercise-start}" in text and "{solution-start}" in text, "exercises with hidden solutions"
    assert text.count("{exercise-start}") == text.count("{exercise-end}")
    assert text.count("{solution-start}") == text.count("{solution-end}")
    assert ":class: dropdown" in text
    graded = [c for c in nb["cells"] if c.get("metadata", {}).get("nbgrader", {}).get("grade")]
    assert graded, "at least one graded exercise (nbgrader tests cell)"
    assert re.search(r"errat", text, re.IGNORECASE), "an Errata note"
    has_figure = any(
        "image/png" in out.get("data", {})
        for c in nb["cells"]
        if c["cell_type"] == "code"
        for out in c.get("outputs", [])
    )
    assert has_figure, "at least one figure"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_no_control_characters_in_cells(path):
    """A single backslash before t, n, r or b in the JSON (LaTeX's \\text, \\nabla, \\rho, \\beta) becomes a
    control character: the rendered formula breaks silently."""
    nb = json.loads(path.read_text())
    for i, c in enumerate(nb["cells"]):
        bad = sorted({hex(ord(ch)) for ch in "".join(c["source"]) if ord(ch) < 32 and ch != "\n"})
        assert not bad, f"{path.name}, cell {i}: control characters {bad} (an unescaped backslash?)"
