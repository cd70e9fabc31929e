"""Reading chapter notebooks: which chapters exist, what their exercises are, and whether the markup is sound.

A chapter notebook marks its exercises twice, once for each audience:

* for the rendered book, with sphinx-exercise *gated* directives (``exercise-start`` / ``exercise-end`` around
  the statement, ``solution-start`` / ``solution-end`` around the solution, shown behind a dropdown);
* for nbgrader, with cell metadata: the cell the student fills in (``solution: true``) and the locked cell of
  tests that grades it (``grade: true``, ``points``), its hidden part between ``### BEGIN HIDDEN TESTS`` and
  ``### END HIDDEN TESTS``.

This module parses both kinds of markup into :class:`Exercise` records, checks that they agree (the graded
cells of an exercise sit inside its solution block, so the book hides them), and checks statically that a graded
exercise is *self-contained*: its cells use only names defined by the notebook's first code cell (the setup cell)
and by the exercise's own graded cells. That property is what lets the grader run a trimmed notebook.
"""

from __future__ import annotations

import ast
import builtins
import dataclasses
import hashlib
import pathlib
import re
import functools
import symtable
import threading
from typing import Iterable, Iterator

import nbformat

ROOT = pathlib.Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"

#: A chapter notebook is named ``<id>_<subject>.ipynb`` with ``<id>`` like ``iii_6``.
CHAPTER_STEM = re.compile(r"^(?P<id>[a-z]+_\d+)_[a-z0-9_]+$")

_ROMAN = {"i": 1, "ii": 2, "iii": 3, "iv": 4, "v": 5, "vi": 6, "vii": 7, "viii": 8, "ix": 9, "x": 10}

BEGIN_SOLUTION, END_SOLUTION = "BEGIN SOLUTION", "END SOLUTION"
BEGIN_HIDDEN, END_HIDDEN = "BEGIN HIDDEN TESTS", "END HIDDEN TESTS"

#: CPython 3.11's parser keeps a recursion counter that is not thread-safe ("AST constructor recursion depth
#: mismatch" when two threads parse at once); the grader grades in threads, so every parse here holds this lock.
AST_LOCK = threading.RLock()


def _ast_locked(f):
    @functools.wraps(f)
    def locked(*args, **kwargs):
        with AST_LOCK:
            return f(*args, **kwargs)

    return locked


# Names that exist in every IPython kernel without an import.
_KERNEL_NAMES = frozenset(dir(builtins)) | {"get_ipython", "display", "In", "Out", "exit", "quit", "__file__"}


# --------------------------------------------------------------------------------------------------
# Chapters
# --------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Chapter:
    """A chapter notebook: ``id`` like ``"iii_6"``, ``path`` to the ``.ipynb``."""

    id: str
    path: pathlib.Path

    @property
    def name(self) -> str:
        """The notebook's stem, e.g. ``iii_6_uniform_random_rotations`` (nbgrader's notebook id)."""
        return self.path.stem

    @property
    def label(self) -> str:
        """The gem number as printed in the book, e.g. ``III.6``."""
        part, _, number = self.id.partition("_")
        return f"{part.upper()}.{number}"

    @property
    def sort_key(self) -> tuple:
        part, _, number = self.id.partition("_")
        return (_ROMAN.get(part, 100), part, int(number))


def chapter_from_path(path: pathlib.Path | str) -> Chapter:
    """The :class:`Chapter` of a notebook file named ``<id>_<subject>.ipynb``."""
    path = pathlib.Path(path).resolve()
    m = CHAPTER_STEM.match(path.stem)
    if path.suffix != ".ipynb" or not m:
        raise ValueError(f"{path.name}: a chapter notebook is named <id>_<subject>.ipynb (e.g. iii_6_uniform_random_rotations.ipynb)")
    return Chapter(m["id"], path)


def discover(book: pathlib.Path = BOOK) -> list[Chapter]:
    """Every chapter notebook under ``book/`` (``book/part*/<id>_<subject>.ipynb``), in book order."""
    found = []
    for path in book.rglob("*.ipynb"):
        if ".ipynb_checkpoints" in path.parts or not CHAPTER_STEM.match(path.stem):
            continue
        found.append(chapter_from_path(path))
    ids = [c.id for c in found]
    dupes = sorted({i for i in ids if ids.count(i) > 1})
    if dupes:
        raise ValueError(f"more than one notebook per chapter id: {dupes}")
    return sorted(found, key=lambda c: c.sort_key)


def resolve(names: Iterable[str], book: pathlib.Path = BOOK) -> list[Chapter]:
    """Chapters named on a command line: ``iii_6``, ``III.6``, ``iii_6_uniform_random_rotations`` or a path.

    No names means every chapter. Unknown names raise ``ValueError`` listing the chapters that exist.
    """
    names = [n for n in names if n.strip()]
    chapters = discover(book)
    if not names:
        return chapters
    by_key = {}
    for c in chapters:
        for key in (c.id, c.name, c.label.lower(), c.id.replace("_", "-")):
            by_key[key] = c
    out = []
    for name in names:
        p = pathlib.Path(name)
        if p.suffix == ".ipynb" and p.exists():
            out.append(chapter_from_path(p))
            continue
        c = by_key.get(name.strip().lower())
        if c is None:
            known = ", ".join(c.id for c in chapters) or "none yet"
            raise ValueError(f"no chapter {name!r}; chapters: {known}")
        out.append(c)
    return list(dict.fromkeys(out))


# --------------------------------------------------------------------------------------------------
# MyST fences
# --------------------------------------------------------------------------------------------------

_FENCE = re.compile(r"^(?P<indent> {0,3})(?P<fence>`{3,}|:{3,})(?P<info>.*)$")
_DIRECTIVE = re.compile(r"^\{(?P<name>[A-Za-z][\w:.-]*)\}\s*(?P<arg>.*)$")
_OPTION = re.compile(r"^\s*:(?P<key>[\w-]+):\s*(?P<value>.*)$")


@dataclasses.dataclass
class Block:
    """A fenced block of a markdown cell: a MyST directive (``name`` set) or a plain code fence."""

    name: str | None
    arg: str
    options: dict[str, str]
    body: list[str]
    lines: list[str]

    @property
    def text(self) -> str:
        return "\n".join(self.lines)


def split_markdown(text: str) -> list[str | Block]:
    """Split markdown into top-level lines (``str``) and fenced blocks (:class:`Block`).

    Fences follow CommonMark: a block opened by n backticks (or n colons, MyST's colon fence) is closed by a line
    of at least n of the same character; its content is not searched for further fences, so a directive quoted
    inside a code block is not mistaken for markup. An unclosed fence runs to the end of the cell.
    """
    lines = text.split("\n")
    out: list[str | Block] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m or (m["fence"][0] == "`" and "`" in m["info"]):
            out.append(lines[i])
            i += 1
            continue
        char, n = m["fence"][0], len(m["fence"])
        closing = re.compile(r"^ {0,3}" + re.escape(char) + "{" + str(n) + r",}\s*$")
        j = i + 1
        while j < len(lines) and not closing.match(lines[j]):
            j += 1
        body = lines[i + 1 : j]
        info = m["info"].strip()
        d = _DIRECTIVE.match(info)
        options: dict[str, str] = {}
        if d:
            k = 0
            if body and body[0].strip() == "---":  # YAML-style options block
                end = next((t for t in range(1, len(body)) if body[t].strip() == "---"), None)
                if end is not None:
                    for line in body[1:end]:
                        key, _, value = line.partition(":")
                        options[key.strip()] = value.strip()
                    k = end + 1
            while k < len(body) and _OPTION.match(body[k]):
                om = _OPTION.match(body[k])
                options[om["key"]] = om["value"].strip()
                k += 1
            body = body[k:]
        out.append(
            Block(
                name=d["name"] if d else None,
                arg=(d["arg"].strip() if d else info),
                options=options,
                body=body,
                lines=lines[i : j + 1],
            )
        )
        i = j + 1
    return out


# --------------------------------------------------------------------------------------------------
# Exercises
# --------------------------------------------------------------------------------------------------


def nbgrader_meta(cell) -> dict:
    """The cell's ``nbgrader`` metadata (empty dict if none)."""
    return dict(cell.get("metadata", {}).get("nbgrader", {}) or {})


def is_graded_cell(cell) -> bool:
    """A cell nbgrader tracks for grading: a solution cell or a tests (grade) cell."""
    meta = nbgrader_meta(cell)
    return bool(meta.get("solution") or meta.get("grade"))


@dataclasses.dataclass
class Exercise:
    """One exercise of a chapter, as the book and nbgrader see it."""

    number: int  #: 1, 2, … in notebook order
    label: str  #: the sphinx-exercise label, e.g. ``ex-iii-6-haar``
    title: str  #: the directive's argument (may be empty)
    statement: str  #: the markdown between exercise-start and exercise-end
    start_cell: int  #: index of the cell holding exercise-start
    solution_cells: list[int] = dataclasses.field(default_factory=list)  #: nbgrader solution cells
    tests_cells: list[int] = dataclasses.field(default_factory=list)  #: nbgrader grade (tests) cells
    solution_block: tuple[int, int] | None = None  #: cells of solution-start and solution-end
    has_written_solution: bool = False  #: a solution block or a ``{solution}`` directive exists

    @property
    def graded(self) -> bool:
        return bool(self.tests_cells)

    @property
    def name(self) -> str:
        """The directive's title, else the statement's leading bold phrase (``**Marsaglia's method.** …``)."""
        if self.title:
            return self.title
        m = re.match(r"\s*\*\*(.+?)\*\*", self.statement)
        return m[1].strip().rstrip(".:").strip() if m else ""

    @property
    def graded_cells(self) -> list[int]:
        return sorted(set(self.solution_cells) | set(self.tests_cells))


@dataclasses.dataclass
class ChapterNotebook:
    """A parsed chapter notebook: its exercises and any problems with its markup."""

    path: pathlib.Path
    nb: nbformat.NotebookNode
    setup_cell: int | None
    exercises: list[Exercise]
    errors: list[str]
    warnings: list[str]

    @property
    def graded(self) -> list[Exercise]:
        return [e for e in self.exercises if e.graded]

    def cell_source(self, index: int) -> str:
        return self.nb.cells[index].source

    def grade_id(self, index: int) -> str:
        return nbgrader_meta(self.nb.cells[index]).get("grade_id", "")

    def points(self, exercise: Exercise) -> float:
        return float(sum(float(nbgrader_meta(self.nb.cells[i]).get("points", 0)) for i in exercise.tests_cells))

    def sha256(self) -> str:
        return hashlib.sha256(nbformat.writes(self.nb).encode()).hexdigest()


@_ast_locked
def read(path: pathlib.Path | str) -> ChapterNotebook:
    """Read and parse a chapter notebook (see :func:`parse`)."""
    path = pathlib.Path(path)
    return parse(nbformat.read(path, as_version=4), path)


def first_code_cell(nb) -> int | None:
    """Index of the first non-empty code cell (the setup cell), or ``None``."""
    return next((i for i, c in enumerate(nb.cells) if c.cell_type == "code" and c.source.strip()), None)


@_ast_locked
def parse(nb, path: pathlib.Path | str = "<notebook>") -> ChapterNotebook:
    """Parse the exercise markup of a notebook and check it.

    Errors are problems that break the book or the coursework tools (unbalanced directives, graded cells outside
    the exercise's solution block, missing solution delimiters, a graded exercise that uses names it does not
    define, …); warnings are departures from the naming recipe.
    """
    path = pathlib.Path(path)
    errors: list[str] = []
    warnings: list[str] = []
    exercises: list[Exercise] = []
    by_label: dict[str, Exercise] = {}
    open_statement: Exercise | None = None
    statement: list[str] = []
    open_solution: Exercise | None = None
    solution_start: int | None = None

    def where(i: int) -> str:
        return f"cell {i}"

    def new_exercise(i: int, block: Block) -> Exercise:
        label = block.options.get("label", "")
        if not label:
            errors.append(f"{where(i)}: {{{block.name}}} without a :label: (solutions refer to it)")
        elif label in by_label:
            errors.append(f"{where(i)}: exercise label {label!r} used twice")
        ex = Exercise(number=len(exercises) + 1, label=label, title=block.arg, statement="", start_cell=i)
        exercises.append(ex)
        if label:
            by_label[label] = ex
        return ex

    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "markdown":
            for seg in split_markdown(cell.source):
                if isinstance(seg, str):
                    if open_statement is not None:
                        statement.append(seg)
                    continue
                name = seg.name
                if name == "exercise-start":
                    if open_statement is not None:
                        errors.append(f"{where(i)}: exercise-start inside the statement of {open_statement.label!r}")
                    if open_solution is not None:
                        errors.append(f"{where(i)}: exercise-start inside the solution of {open_solution.label!r}")
                    open_statement, statement = new_exercise(i, seg), []
                elif name == "exercise-end":
                    if open_statement is None:
                        errors.append(f"{where(i)}: exercise-end without exercise-start")
                    else:
                        open_statement.statement = "\n".join(statement).strip()
                        open_statement = None
                elif name == "exercise":
                    ex = new_exercise(i, seg)
                    ex.statement = "\n".join(seg.body).strip()
                elif name in ("solution-start", "solution"):
                    target = by_label.get(seg.arg)
                    if not seg.arg:
                        errors.append(f"{where(i)}: {{{name}}} must name the exercise it solves")
                    elif target is None:
                        errors.append(f"{where(i)}: {{{name}}} {seg.arg!r} names no exercise above it")
                    if open_statement is not None:
                        errors.append(f"{where(i)}: {{{name}}} inside the statement of {open_statement.label!r}")
                    if target is not None:
                        target.has_written_solution = True
                    if "dropdown" not in seg.options.get("class", "").split():
                        errors.append(f"{where(i)}: the solution of {seg.arg!r} needs ':class: dropdown' (hidden behind a toggle)")
                    if name == "solution-start":
                        if open_solution is not None:
                            errors.append(f"{where(i)}: solution-start inside the solution of {open_solution.label!r}")
                        open_solution, solution_start = target or Exercise(0, seg.arg, "", "", i), i
                elif name == "solution-end":
                    if open_solution is None:
                        errors.append(f"{where(i)}: solution-end without solution-start")
                    else:
                        if open_solution.number:
                            open_solution.solution_block = (solution_start, i)
                        open_solution = None
                elif open_statement is not None:
                    statement.append(seg.text)
            continue
        if not is_graded_cell(cell):
            continue
        meta = nbgrader_meta(cell)
        gid = meta.get("grade_id", "")
        owner = open_solution if (open_solution is not None and open_solution.number) else None
        if owner is None:
            errors.append(
                f"{where(i)}: graded cell {gid!r} is not inside an exercise's solution block "
                "(solution-start … solution-end), so the book would show it"
            )
            owner = exercises[-1] if exercises else None
        if owner is None:
            continue
        if cell.cell_type != "code":
            errors.append(f"{where(i)}: graded cell {gid!r} is a {cell.cell_type} cell; only code cells are autograded")
            continue
        if meta.get("solution"):
            owner.solution_cells.append(i)
        if meta.get("grade"):
            owner.tests_cells.append(i)

    if open_statement is not None:
        errors.append(f"exercise {open_statement.label!r}: exercise-start without exercise-end")
    if open_solution is not None:
        errors.append(f"exercise {open_solution.label!r}: solution-start without solution-end")

    setup = first_code_cell(nb)
    if setup is None:
        errors.append("no code cell: the first code cell is the setup cell every graded exercise builds on")
    elif is_graded_cell(nb.cells[setup]):
        errors.append("the first code cell is a graded cell; it must be the setup (imports) cell")

    stem_id = CHAPTER_STEM.match(path.stem)["id"] if CHAPTER_STEM.match(path.stem) else None
    _check_nbgrader_cells(nb, exercises, errors, warnings, stem_id)
    chapter = ChapterNotebook(path, nb, setup, exercises, errors, warnings)
    if setup is not None and not errors:
        for ex in chapter.graded:
            missing = free_names(chapter, ex)
            if missing:
                errors.append(
                    f"exercise {ex.label!r} is not self-contained: its graded cells use {sorted(missing)}, "
                    "defined neither in the setup cell nor in the exercise's own graded cells"
                )
    return chapter


def _check_nbgrader_cells(nb, exercises, errors, warnings, stem_id) -> None:
    seen: dict[str, int] = {}
    prefix = stem_id.replace("_", "-") if stem_id else None
    for i, cell in enumerate(nb.cells):
        meta = nbgrader_meta(cell)
        if not meta:
            continue
        gid = meta.get("grade_id")
        if not gid:
            errors.append(f"cell {i}: nbgrader metadata without a grade_id")
            continue
        if not re.fullmatch(r"[A-Za-z0-9_-]+", gid):
            errors.append(f"cell {i}: grade_id {gid!r} may contain only letters, digits, '-' and '_'")
        if gid in seen:
            errors.append(f"cell {i}: grade_id {gid!r} already used by cell {seen[gid]}")
        seen[gid] = i
        if meta.get("schema_version") != 3:
            errors.append(f"cell {i} ({gid}): nbgrader schema_version must be 3")
        src = cell.source
        if meta.get("solution"):
            if not meta.get("grade") and meta.get("locked"):
                errors.append(f"cell {i} ({gid}): a solution cell must not be locked")
            begin, end = src.count(BEGIN_SOLUTION), src.count(END_SOLUTION)
            if cell.cell_type == "code" and (begin != 1 or end != 1):
                errors.append(f"cell {i} ({gid}): a solution cell needs one '### {BEGIN_SOLUTION}' and one '### {END_SOLUTION}'")
            if prefix and not gid.startswith(prefix + "-"):
                warnings.append(f"cell {i}: grade_id {gid!r} should start with {prefix + '-'!r}")
        elif BEGIN_SOLUTION in src:
            errors.append(f"cell {i} ({gid}): '{BEGIN_SOLUTION}' in a cell that is not a solution cell")
        if meta.get("grade"):
            if not meta.get("locked") and not meta.get("solution"):
                errors.append(f"cell {i} ({gid}): a tests cell must be locked (nbgrader restores it before grading)")
            try:
                if float(meta.get("points", "nan")) <= 0:
                    errors.append(f"cell {i} ({gid}): a tests cell needs points > 0")
            except (TypeError, ValueError):
                errors.append(f"cell {i} ({gid}): a tests cell needs numeric points")
            if src.count(BEGIN_HIDDEN) != src.count(END_HIDDEN):
                errors.append(f"cell {i} ({gid}): unbalanced '{BEGIN_HIDDEN}' / '{END_HIDDEN}'")
            if cell.cell_type == "code" and _ends_with_expression(src):
                errors.append(
                    f"cell {i} ({gid}): a tests cell must not end with a bare expression: nbgrader reads a "
                    "numeric result as partial credit; end with an assert"
                )
        elif BEGIN_HIDDEN in src:
            errors.append(f"cell {i} ({gid}): hidden tests in a cell that is not a tests cell")
    for ex in exercises:
        if ex.tests_cells and not ex.solution_cells:
            errors.append(f"exercise {ex.label!r}: tests cells but no solution cell for the student to fill in")
        if ex.solution_cells and not ex.tests_cells:
            errors.append(f"exercise {ex.label!r}: a solution cell but no tests cell grades it")
        if ex.label and not ex.label.startswith("ex-"):
            warnings.append(f"exercise {ex.label!r}: labels are ex-<id>-<word>")
        if not ex.has_written_solution:
            warnings.append(f"exercise {ex.label!r} has no solution")


def _ends_with_expression(source: str) -> bool:
    """True if the cell's last statement is an expression whose value Jupyter would display.

    nbgrader reads a displayed number as partial credit (and anything else as full marks), so a tests cell must
    end with an ``assert``, an ``assert_*`` call (``np.testing.assert_allclose(...)``, which returns None), a
    ``print``, or an expression silenced by a trailing ``;``.
    """
    try:
        tree = ast.parse(python_source(source))
    except SyntaxError:
        return False
    if not tree.body or not isinstance(tree.body[-1], ast.Expr):
        return False
    value = tree.body[-1].value
    if isinstance(value, ast.Constant):
        return False
    if isinstance(value, ast.Call):
        f = value.func
        name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
        if name.startswith("assert") or name in {"print", "display", "show"}:
            return False
    code = [line.split("#", 1)[0].rstrip() for line in source.split("\n")]
    code = [line for line in code if line]
    return not (code and code[-1].endswith(";"))


# --------------------------------------------------------------------------------------------------
# Names: which exercise depends on what
# --------------------------------------------------------------------------------------------------


@_ast_locked
def python_source(source: str) -> str:
    """Cell source with IPython syntax (``%magic``, ``!cmd``) turned into plain Python."""
    from IPython.core.inputtransformer2 import TransformerManager

    return TransformerManager().transform_cell(source)


@dataclasses.dataclass(frozen=True)
class Names:
    """Module-level names a piece of code binds and reads (``star``: it does ``from … import *``)."""

    defined: frozenset[str]
    used: frozenset[str]
    star: bool = False


@_ast_locked
def names(source: str) -> Names:
    """The top-level names ``source`` defines and the global names it reads (at any depth)."""
    src = python_source(source)
    try:
        top = symtable.symtable(src, "<cell>", "exec")
    except SyntaxError:
        return Names(frozenset(), frozenset())
    defined, used = set(), set()
    star = any(
        isinstance(n, ast.ImportFrom) and any(a.name == "*" for a in n.names) for n in ast.walk(ast.parse(src))
    )
    for s in top.get_symbols():
        if s.is_assigned() or s.is_imported() or s.is_namespace():
            defined.add(s.get_name())
        if s.is_referenced():
            used.add(s.get_name())

    def walk(table):
        for child in table.get_children():
            for s in child.get_symbols():
                if s.is_global() and s.is_referenced():
                    used.add(s.get_name())
                if s.is_declared_global() and s.is_assigned():
                    defined.add(s.get_name())
            walk(child)

    walk(top)
    return Names(frozenset(defined), frozenset(used), star)


def combined(sources: Iterable[str]) -> Names:
    parts = [names(s) for s in sources]
    return Names(
        frozenset().union(*(p.defined for p in parts)),
        frozenset().union(*(p.used for p in parts)),
        any(p.star for p in parts),
    )


def setup_names(chapter: ChapterNotebook) -> Names:
    return names(chapter.cell_source(chapter.setup_cell)) if chapter.setup_cell is not None else Names(frozenset(), frozenset())


def exercise_names(chapter: ChapterNotebook, exercise: Exercise, replace: dict[str, str] | None = None) -> Names:
    """Names of an exercise's graded cells; ``replace`` maps a solution grade id to substitute source."""
    replace = replace or {}
    return combined(replace.get(chapter.grade_id(i), chapter.cell_source(i)) for i in exercise.graded_cells)


def free_names(chapter: ChapterNotebook, exercise: Exercise, replace: dict[str, str] | None = None) -> set[str]:
    """Names the exercise's graded cells read but neither the setup cell nor those cells define."""
    setup = setup_names(chapter)
    own = exercise_names(chapter, exercise, replace)
    if setup.star or own.star:
        return set()
    return set(own.used - own.defined - setup.defined - _KERNEL_NAMES)


def independent(chapter: ChapterNotebook, replace: dict[str, str] | None = None) -> list[str]:
    """Reasons why graded exercises could influence each other when run in one kernel (empty: they cannot).

    Exercise e can change what exercise f computes only through a name that e binds and f reads or binds, or
    through a setup name that e rebinds. If no such name exists (and every exercise is self-contained), running
    all of a chapter's graded exercises in one notebook grades each exactly as running it alone would.
    """
    setup = setup_names(chapter)
    per = [(e, exercise_names(chapter, e, replace)) for e in chapter.graded]
    reasons = []
    for e, ne in per:
        if ne.star:
            reasons.append(f"{e.label}: star import")
        if free_names(chapter, e, replace):
            reasons.append(f"{e.label}: not self-contained ({sorted(free_names(chapter, e, replace))})")
        rebinds = ne.defined & setup.defined
        if rebinds:
            reasons.append(f"{e.label}: rebinds setup names {sorted(rebinds)}")
        for f, nf in per:
            if f is not e and ne.defined & (nf.used | nf.defined):
                reasons.append(f"{e.label} and {f.label} share names {sorted(ne.defined & (nf.used | nf.defined))}")
    return reasons


# --------------------------------------------------------------------------------------------------
# Secrets: what must not reach a student
# --------------------------------------------------------------------------------------------------


def _region_lines(source: str, begin: str, end: str) -> Iterator[str]:
    inside = False
    for line in source.split("\n"):
        if begin in line:
            inside = True
        elif end in line:
            inside = False
        elif inside:
            yield line


def _split_regions(source: str) -> tuple[list[str], list[str]]:
    """(lines inside solution / hidden-test regions, the other lines) of a graded cell."""
    inside, hidden, shown = False, [], []
    for line in source.split("\n"):
        if BEGIN_SOLUTION in line or BEGIN_HIDDEN in line:
            inside = True
        elif END_SOLUTION in line or END_HIDDEN in line:
            inside = False
        else:
            (hidden if inside else shown).append(line)
    return hidden, shown


def secret_lines(chapter: ChapterNotebook) -> list[str]:
    """Every line of solution material in the chapter, to be searched for in a student version.

    That is: the lines between ``BEGIN SOLUTION`` and ``END SOLUTION`` of solution cells, between ``BEGIN HIDDEN
    TESTS`` and ``END HIDDEN TESTS`` of tests cells, the stored outputs of graded cells, and every line of the
    cells and text inside a solution block (``solution-start`` … ``solution-end`` or a ``{solution}`` directive)
    that is not a graded cell. Lines that also occur in the chapter outside that material (a shared import, a
    ``return``) are left out, since they are not secret.
    """
    secret: list[str] = []
    public: list[str] = []
    inside = False
    for i, cell in enumerate(chapter.nb.cells):
        outputs = _output_lines(cell)
        if cell.cell_type == "markdown":
            for seg in split_markdown(cell.source):
                if isinstance(seg, Block) and seg.name in ("solution-start", "solution-end"):
                    inside = seg.name == "solution-start"
                    continue
                text = seg.lines if isinstance(seg, Block) else [seg]
                if isinstance(seg, Block) and seg.name == "solution":
                    secret.extend(seg.body)
                else:
                    (secret if inside else public).extend(text)
            continue
        meta = nbgrader_meta(cell)
        if meta.get("solution") or meta.get("grade"):
            hidden, shown = _split_regions(cell.source)
            secret.extend(hidden)
            public.extend(shown)
            secret.extend(outputs)
        elif inside:
            secret.extend(cell.source.split("\n"))
            secret.extend(outputs)
        else:
            public.extend(cell.source.split("\n"))
            public.extend(outputs)
    public_set = {_norm(x) for x in public}
    out, seen = [], set()
    for line in secret:
        n = _norm(line)
        if _trivial(n) or n in public_set or n in seen:
            continue
        seen.add(n)
        out.append(n)
    return out


def _output_lines(cell) -> list[str]:
    lines = []
    for out in cell.get("outputs", []) or []:
        if out.get("output_type") == "stream":
            lines.extend("".join(out.get("text", "")).split("\n"))
        for mime, value in (out.get("data", {}) or {}).items():
            if mime.startswith("text/"):
                lines.extend(("".join(value) if isinstance(value, list) else str(value)).split("\n"))
    return lines


def _norm(line: str) -> str:
    return " ".join(line.split())


_TRIVIAL = re.compile(r"^[\W_]*$|^(pass|return|else:|try:|finally:|break|continue|\.\.\.|raise|return None)$")


def _trivial(line: str) -> bool:
    return len(line) < 4 or bool(_TRIVIAL.match(line))


def strings(obj) -> Iterator[str]:
    """Every string inside a JSON-like object (keys included): what a search of a released file must cover."""
    if isinstance(obj, str):
        yield obj
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield str(k)
            yield from strings(v)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from strings(v)


def leaks(chapter: ChapterNotebook, released_texts: Iterable[str]) -> list[str]:
    """Secret lines of ``chapter`` found in ``released_texts`` (whole-line match; substring for long lines)."""
    lines = set()
    blob_parts = []
    for text in released_texts:
        blob_parts.append(text)
        lines.update(_norm(x) for x in text.split("\n"))
    blob = _norm("\n".join(blob_parts))
    found = []
    for s in secret_lines(chapter):
        if s in lines or (len(s) >= 25 and s in blob):
            found.append(s)
    return found
