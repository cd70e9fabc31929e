"""Claims ledgers: every checkable claim of a gem, its status and its evidence, in one YAML file per chapter.

A chapter ``book/partN_<part>/<id>_<subject>.ipynb`` has its ledger beside it, ``<id>_<subject>.claims.yaml``::

    chapter: III.6                      # the gem's number
    title: Uniform random rotations
    pages: "124-132"
    tests:                              # the chapter's test files (for the test budget), first owner wins
      - tests/transform/test_random_rotation.py
    benchmarks: [bench_random_rotation]  # benchmark modules (benchmarks/<name>.py)
    extra_pages: []                     # other notebooks of the part that belong to the chapter (a lecture page)
    claims:
      - id: iii-6-subgroup-uniform      # unique across the book
        page: 129                       # page of the book (a number or "129-130")
        source: gem                     # gem | code (the book's C code) | errata (the official errata list, v1.24)
        claim: The subgroup algorithm's map from the unit cube to S^3 preserves volume.
        status: confirmed               # confirmed | refuted | corrected | not-checkable
        correction: ...                 # refuted / corrected: what is true instead (shown in the Errata box)
        why: ...                        # not-checkable: why not
        tests:                          # pytest node ids that check it (parameters may be left off)
          - tests/transform/test_random_rotation.py::test_subgroup_map_preserves_volume
        section: The maths              # a heading of the chapter notebook where it is shown

Entries taken from the official errata list carry ``source: errata`` (with ``status: confirmed`` when this
book reproduced the error, or ``not-checkable``); a reader can then tell the errors that were known from the
ones this book found (``source: gem`` or ``code`` with ``status: refuted`` / ``corrected``).

From a ledger are rendered the chapter's "claims, checked" table and its Errata box (``show_claims``,
``show_errata``, called in the notebook), and the back-matter page *Claims and errata* (``write_book_page``).
``validate`` lists what is wrong with a ledger; ``tests/test_claims.py`` fails on any of it, and the pytest
plugin ``booktools.pytest_plugin`` fails a full run in which a named test was not run or did not pass.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import json
import pathlib
import re

import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
PAGE = BOOK / "claims.md"
SUFFIX = ".claims.yaml"

STATUSES = ("confirmed", "refuted", "corrected", "not-checkable")
SOURCES = ("gem", "code", "errata")
SOURCE_NAMES = {"gem": "the gem's text", "code": "the book's C code", "errata": "official errata (v1.24)"}
PART_NAMES = {
    "I": "Image processing",
    "II": "Numerical and programming techniques",
    "III": "Modeling and transformations",
    "IV": "2-D geometry and algorithms",
    "V": "3-D geometry and algorithms",
    "VI": "Ray tracing and radiosity",
    "VII": "Rendering",
}
ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII")


@dataclasses.dataclass(frozen=True)
class Claim:
    id: str
    page: str
    source: str
    claim: str
    status: str
    tests: tuple[str, ...] = ()
    section: str | None = None
    correction: str | None = None
    why: str | None = None


@dataclasses.dataclass(frozen=True)
class Ledger:
    path: pathlib.Path
    chapter: str  # "III.6"
    title: str
    pages: str
    tests: tuple[str, ...]
    benchmarks: tuple[str, ...]
    claims: tuple[Claim, ...]
    extra_pages: tuple[str, ...] = ()

    @property
    def part(self) -> str:
        return self.chapter.split(".")[0]

    @property
    def notebook(self) -> pathlib.Path:
        return self.path.with_name(self.path.name[: -len(SUFFIX)] + ".ipynb")

    @property
    def docname(self) -> str:
        """The notebook's path relative to the root, without suffix (as Sphinx and the toc name it)."""
        return self.notebook.relative_to(ROOT).with_suffix("").as_posix()

    @property
    def sort_key(self) -> tuple[int, int]:
        part, num = self.chapter.split(".")
        return ROMAN.index(part), int(num)

    def counts(self) -> dict[str, int]:
        return {s: sum(c.status == s for c in self.claims) for s in STATUSES}


def chapter_id(stem: str) -> str:
    """``iii_6_uniform_random_rotations`` -> ``III.6``."""
    m = re.match(r"^([iv]+)_(\d+)_", stem)
    if not m:
        raise ValueError(f"not a chapter file name: {stem!r}")
    return f"{m.group(1).upper()}.{int(m.group(2))}"


def _as_tuple(value) -> tuple[str, ...]:
    if value is None:
        return ()
    if isinstance(value, str):
        return (value,)
    return tuple(str(v) for v in value)


def load(path: pathlib.Path | str) -> Ledger:
    """Read one ledger. Raises ``ValueError`` when it is not a mapping with a list of claims."""
    path = pathlib.Path(path)
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict) or not isinstance(data.get("claims"), list):
        raise ValueError(f"{path}: a ledger is a mapping with a list under 'claims'")
    claims = []
    for i, c in enumerate(data["claims"]):
        if not isinstance(c, dict):
            raise ValueError(f"{path}: claim {i} is not a mapping")
        unknown = set(c) - {f.name for f in dataclasses.fields(Claim)}
        if unknown:
            raise ValueError(f"{path}: claim {c.get('id', i)} has unknown keys {sorted(unknown)}")
        claims.append(
            Claim(
                id=str(c.get("id", "")),
                page=str(c.get("page", "")),
                source=str(c.get("source", "")),
                claim=" ".join(str(c.get("claim", "")).split()),
                status=str(c.get("status", "")),
                tests=_as_tuple(c.get("tests")),
                section=c.get("section"),
                correction=" ".join(str(c["correction"]).split()) if c.get("correction") else None,
                why=" ".join(str(c["why"]).split()) if c.get("why") else None,
            )
        )
    return Ledger(
        path=path,
        chapter=str(data.get("chapter", "")),
        title=str(data.get("title", "")),
        pages=str(data.get("pages", "")),
        tests=_as_tuple(data.get("tests")),
        benchmarks=_as_tuple(data.get("benchmarks")),
        claims=tuple(claims),
        extra_pages=_as_tuple(data.get("extra_pages")),
    )


def chapter_notebooks() -> list[pathlib.Path]:
    return sorted(
        (p for p in BOOK.glob("part*/*.ipynb") if re.match(r"^[iv]+_\d+_", p.stem)),
        key=lambda p: (ROMAN.index(chapter_id(p.stem).split(".")[0]), int(chapter_id(p.stem).split(".")[1])),
    )


def ledger_path(notebook: pathlib.Path) -> pathlib.Path:
    return notebook.with_name(notebook.stem + SUFFIX)


def all_ledgers() -> list[Ledger]:
    """The ledgers of every chapter that has one, in book order."""
    return sorted((load(p) for p in BOOK.glob("part*/*" + SUFFIX)), key=lambda l: l.sort_key)


@functools.lru_cache(maxsize=None)
def _ledger_by_chapter() -> dict[str, Ledger]:
    return {l.chapter: l for l in all_ledgers()}


def find(chapter: str) -> Ledger:
    """The ledger of ``chapter`` (``"III.6"`` or ``"iii_6"``), read afresh from disk."""
    chapter = chapter.replace("_", ".").upper() if "_" in chapter else chapter
    for p in BOOK.glob("part*/*" + SUFFIX):
        if chapter_id(p.name) == chapter:
            return load(p)
    raise ValueError(f"no claims ledger for chapter {chapter}")


# ------------------------------------------------------------------------------------------------------------
# Validation
# ------------------------------------------------------------------------------------------------------------


def _test_names(path: pathlib.Path) -> set[str]:
    """``name`` and ``Class::name`` for every test function and method defined in a test file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.ClassDef):
            for sub in node.body:
                if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    names.add(f"{node.name}::{sub.name}")
    return names


def split_node_id(node_id: str) -> tuple[str, str]:
    """``tests/a.py::test_b[x]`` -> (``tests/a.py``, ``test_b``)."""
    file, _, rest = node_id.partition("::")
    return file, rest.split("[", 1)[0]


def notebook_headings(notebook: pathlib.Path) -> list[str]:
    nb = json.loads(notebook.read_text(encoding="utf-8"))
    heads = []
    for c in nb["cells"]:
        if c["cell_type"] != "markdown":
            continue
        for line in "".join(c["source"]).splitlines():
            m = re.match(r"^#{1,6}\s+(.*?)\s*$", line)
            if m:
                heads.append(m.group(1))
    return heads


def validate(ledger: Ledger) -> list[str]:
    """Everything wrong with a ledger, as messages (empty when it is sound)."""
    name = ledger.path.name
    problems = []
    expected = chapter_id(ledger.path.name)
    if ledger.chapter != expected:
        problems.append(f"{name}: 'chapter' is {ledger.chapter!r}, expected {expected!r}")
    if not ledger.notebook.is_file():
        problems.append(f"{name}: no notebook {ledger.notebook.name} beside it")
    if not ledger.title or not ledger.pages:
        problems.append(f"{name}: 'title' and 'pages' are required")
    if not ledger.claims:
        problems.append(f"{name}: no claims")
    for t in ledger.tests:
        if not (ROOT / t).is_file():
            problems.append(f"{name}: chapter test file {t} does not exist")
    for page in ledger.extra_pages:
        if not ledger.path.with_name(page + ".ipynb").is_file():
            problems.append(f"{name}: extra page {page}.ipynb does not exist beside it")
    for b in ledger.benchmarks:
        if not (ROOT / "benchmarks" / f"{b}.py").is_file():
            problems.append(f"{name}: benchmark benchmarks/{b}.py does not exist")
    headings = notebook_headings(ledger.notebook) if ledger.notebook.is_file() else []
    seen = set()
    for c in ledger.claims:
        where = f"{name}: claim {c.id or '(no id)'}"
        if not re.match(r"^[iv]+-\d+-[a-z0-9-]+$", c.id) or not c.id.startswith(ledger.chapter.lower().replace(".", "-") + "-"):
            problems.append(f"{where}: the id must look like '{ledger.chapter.lower().replace('.', '-')}-<words>'")
        if c.id in seen:
            problems.append(f"{where}: duplicate id")
        seen.add(c.id)
        if c.status not in STATUSES:
            problems.append(f"{where}: status {c.status!r} is not one of {STATUSES}")
        if c.source not in SOURCES:
            problems.append(f"{where}: source {c.source!r} is not one of {SOURCES}")
        if not c.claim:
            problems.append(f"{where}: no text under 'claim'")
        if not c.page:
            problems.append(f"{where}: no page")
        if c.status in ("refuted", "corrected") and not c.correction:
            problems.append(f"{where}: a {c.status} claim says what is true instead ('correction')")
        if c.status == "not-checkable":
            if not c.why:
                problems.append(f"{where}: a not-checkable claim says why ('why')")
        elif not c.tests or not c.section:
            problems.append(f"{where}: evidence is a test ('tests') and the notebook section that shows it ('section')")
        if c.section and c.section not in headings:
            problems.append(f"{where}: section {c.section!r} is not a heading of {ledger.notebook.name}")
        for node in c.tests:
            file, func = split_node_id(node)
            if not file.startswith("tests/") or not func:
                problems.append(f"{where}: {node!r} is not a pytest node id 'tests/…py::test_…'")
                continue
            if not (ROOT / file).is_file():
                problems.append(f"{where}: test file {file} does not exist")
            elif func not in _test_names(ROOT / file):
                problems.append(f"{where}: {file} defines no test {func}")
    return problems


def evidence_tests() -> dict[str, list[str]]:
    """Every node id named as evidence, with the claims that name it."""
    out: dict[str, list[str]] = {}
    for l in all_ledgers():
        for c in l.claims:
            for t in c.tests:
                out.setdefault(t, []).append(c.id)
    return out


# ------------------------------------------------------------------------------------------------------------
# Rendering
# ------------------------------------------------------------------------------------------------------------

_STATUS_MARK = {"confirmed": "✅ confirmed", "refuted": "❌ refuted", "corrected": "✏️ corrected", "not-checkable": "— not checkable"}


def anchor(heading: str) -> str:
    """The anchor MyST gives a heading (``myst_heading_anchors``): lower case, punctuation dropped, spaces to '-'."""
    slug = heading.strip().lower()
    slug = re.sub(r"[^\w\- ]", "", slug)
    return slug.replace(" ", "-")


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _evidence(c: Claim, link_prefix: str) -> str:
    bits = []
    if c.section:
        bits.append(f"[{_cell(c.section)}]({link_prefix}#{anchor(c.section)})")
    if c.tests:
        bits.append("<br>".join(f"`{t.split('::', 1)[1]}`" for t in c.tests))
    if c.why:
        bits.append(_cell(c.why))
    return "<br>".join(bits)


def _summary(counts: dict[str, int]) -> str:
    return ", ".join(f"{counts[s]} {s}" for s in STATUSES if counts[s])


def claims_markdown(ledger: Ledger, link_prefix: str = "") -> str:
    """The "claims, checked" table of one chapter (MyST Markdown)."""
    lines = [
        f"**{len(ledger.claims)} claims of GG {ledger.chapter}**: {_summary(ledger.counts())}.",
        "",
        "| | page | claim | source | status | evidence |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for i, c in enumerate(ledger.claims, 1):
        text = _cell(c.claim) + (f"<br>*Instead:* {_cell(c.correction)}" if c.correction else "")
        lines.append(
            f"| {i} | {c.page} | {text} | {SOURCE_NAMES[c.source]} | {_STATUS_MARK[c.status]} | {_evidence(c, link_prefix)} |"
        )
    return "\n".join(lines)


def errata(ledger: Ledger) -> list[Claim]:
    """The entries of the Errata box: what this book refuted or corrected, and the official errata's entries."""
    return [c for c in ledger.claims if c.status in ("refuted", "corrected") or c.source == "errata"]


def errata_markdown(ledger: Ledger) -> str:
    items = errata(ledger)
    out = [f":::{{admonition}} Errata for GG {ledger.chapter}", ":class: warning"]
    if not items:
        out.append("Nothing in this gem was found wrong, and the official errata list has no entry for it.")
    for c in items:
        origin = "in the official errata" if c.source == "errata" else f"found here, in {SOURCE_NAMES[c.source]}"
        fix = f" *Instead:* {c.correction}" if c.correction else (f" {c.why}" if c.why else "")
        out.append(f"* **p. {c.page}** ({origin}): {c.claim}{fix}")
    out.append(":::")
    return "\n".join(out)


class _Markdown:
    """A displayable Markdown block: Jupyter and the book both render it; nbval compares it (stale = failure)."""

    def __init__(self, text: str, summary: str):
        self.text, self.summary = text, summary

    def _repr_markdown_(self) -> str:
        return self.text

    def __repr__(self) -> str:
        return self.summary


def show_claims(chapter: str) -> _Markdown:
    """The chapter's claims table, for its notebook: ``show_claims("III.6")``."""
    l = find(chapter)
    return _Markdown(claims_markdown(l), f"claims of GG {l.chapter}: {_summary(l.counts())}")


def show_errata(chapter: str) -> _Markdown:
    """The chapter's Errata box, for its notebook."""
    l = find(chapter)
    return _Markdown(errata_markdown(l), f"errata of GG {l.chapter}: {len(errata(l))} entries")


def book_page(ledgers: list[Ledger] | None = None) -> str:
    """The back-matter page *Claims and errata*: counts per part and per chapter, then every claim."""
    ledgers = all_ledgers() if ledgers is None else ledgers
    out = [
        "# Claims and errata",
        "",
        "<!-- Generated from the chapters' claims ledgers (book/part*/*.claims.yaml) by",
        "     `make claims`; `make book` and tests/test_claims.py fail when it is stale. -->",
        "",
        "Every checkable claim of every gem in this book: a formula, a number, a comparison, a property of the",
        "book's C code. Each has a status and the evidence for it: the test that checks it and the section of the",
        "chapter that shows it. *Refuted* means the claim is wrong; *corrected* means it is right once a misprint or",
        "a detail is fixed; entries marked *official errata* come from the book's errata list (v1.24), so that a",
        "reader can tell the errors that were known from those this book found.",
        "",
        "## Counts",
        "",
        "| part | chapters | claims | " + " | ".join(STATUSES) + " | from the official errata |",
        "| --- | --- | --- | " + " | ".join("---" for _ in STATUSES) + " | --- |",
    ]
    total = {s: 0 for s in STATUSES}
    n_err = n_claims = 0
    for part in ROMAN:
        ls = [l for l in ledgers if l.part == part]
        if not ls:
            continue
        counts = {s: sum(l.counts()[s] for l in ls) for s in STATUSES}
        n = sum(len(l.claims) for l in ls)
        e = sum(c.source == "errata" for l in ls for c in l.claims)
        for s in STATUSES:
            total[s] += counts[s]
        n_err += e
        n_claims += n
        out.append(f"| {part}. {PART_NAMES[part]} | {len(ls)} | {n} | " + " | ".join(str(counts[s]) for s in STATUSES) + f" | {e} |")
    out.append(f"| **all** | {len(ledgers)} | {n_claims} | " + " | ".join(str(total[s]) for s in STATUSES) + f" | {n_err} |")
    out.append("")
    for part in ROMAN:
        ls = [l for l in ledgers if l.part == part]
        if not ls:
            continue
        out += [f"## Part {part}: {PART_NAMES[part]}", ""]
        for l in ls:
            rel = l.notebook.relative_to(BOOK).as_posix()
            out += [f"### {l.chapter} {l.title}", "", f"[The chapter]({rel}) · pp. {l.pages}", ""]
            out.append(claims_markdown(l, link_prefix=rel))
            out.append("")
    return "\n".join(out).rstrip() + "\n"


def write_book_page() -> bool:
    """Rewrite ``book/claims.md`` from the ledgers; True when it changed."""
    text = book_page()
    old = PAGE.read_text(encoding="utf-8") if PAGE.is_file() else None
    if old != text:
        PAGE.write_text(text, encoding="utf-8")
        return True
    return False


def main(argv: list[str] | None = None) -> int:
    import sys

    argv = sys.argv[1:] if argv is None else argv
    problems = [p for l in all_ledgers() for p in validate(l)]
    for p in problems:
        print(p, file=sys.stderr)
    if "--check" in argv:
        stale = PAGE.read_text(encoding="utf-8") != book_page() if PAGE.is_file() else True
        if stale:
            print(f"{PAGE.relative_to(ROOT)} is stale: run `python -m booktools.claims`", file=sys.stderr)
        return 1 if (problems or stale) else 0
    changed = write_book_page()
    print(f"{PAGE.relative_to(ROOT)} {'rewritten' if changed else 'up to date'}")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
