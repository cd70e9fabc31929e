"""The claims ledgers: every chapter has one, each is sound, and the back-matter page is generated from them."""

from __future__ import annotations

import json

import pytest

from booktools import claims

NOTEBOOKS = claims.chapter_notebooks()


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_every_chapter_has_a_sound_ledger(notebook):
    path = claims.ledger_path(notebook)
    assert path.is_file(), f"{notebook.name} has no claims ledger {path.name} beside it"
    problems = claims.validate(claims.load(path))
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_chapter_shows_its_claims_and_errata_from_the_ledger(notebook):
    nb = json.loads(notebook.read_text(encoding="utf-8"))
    code = "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code")
    cid = claims.chapter_id(notebook.stem)
    assert f'show_claims("{cid}")' in code, "the chapter renders its claims table with show_claims"
    assert f'show_errata("{cid}")' in code, "the chapter renders its Errata box with show_errata"


def test_claim_ids_are_unique_across_the_book():
    ids = [c.id for l in claims.all_ledgers() for c in l.claims]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    assert not dup, dup


def test_the_claims_page_is_current():
    assert claims.PAGE.is_file(), "book/claims.md is missing: run `python -m booktools.claims`"
    assert claims.PAGE.read_text(encoding="utf-8") == claims.book_page(), (
        "book/claims.md is stale: run `python -m booktools.claims` (make book does)"
    )


# The validator itself must catch what it is there to catch.


def _ledger(tmp_path, body: str):
    nb = tmp_path / "iii_9_example.ipynb"
    nb.write_text(json.dumps({"cells": [{"cell_type": "markdown", "source": ["## The maths\n"], "metadata": {}}]}))
    p = tmp_path / "iii_9_example.claims.yaml"
    p.write_text("chapter: III.9\ntitle: Example\npages: '1-2'\nclaims:\n" + body)
    return claims.load(p)


GOOD = """  - id: iii-9-sum
    page: 1
    source: gem
    claim: one plus one is two
    status: confirmed
    tests: [tests/test_claims.py::test_claim_ids_are_unique_across_the_book]
    section: The maths
"""


def test_validator_accepts_a_sound_entry(tmp_path):
    assert claims.validate(_ledger(tmp_path, GOOD)) == []


@pytest.mark.parametrize(
    "change, message",
    [
        (("test_claim_ids_are_unique_across_the_book", "test_that_does_not_exist"), "defines no test"),
        (("tests/test_claims.py", "tests/test_nowhere.py"), "does not exist"),
        (("    tests: [tests/test_claims.py::test_claim_ids_are_unique_across_the_book]\n", ""), "evidence"),
        (("section: The maths", "section: No such heading"), "is not a heading"),
        (("status: confirmed", "status: refuted"), "correction"),
        (("status: confirmed", "status: plausible"), "is not one of"),
        (("id: iii-9-sum", "id: iii-8-sum"), "the id must look like"),
    ],
)
def test_validator_rejects_bad_entries(tmp_path, change, message):
    problems = claims.validate(_ledger(tmp_path, GOOD.replace(*change)))
    assert any(message in p for p in problems), problems


def test_not_checkable_needs_a_reason(tmp_path):
    body = "  - {id: iii-9-x, page: 2, source: gem, claim: it is elegant, status: not-checkable}\n"
    assert any("why" in p for p in claims.validate(_ledger(tmp_path, body)))
    body = "  - {id: iii-9-x, page: 2, source: gem, claim: it is elegant, status: not-checkable, why: taste}\n"
    assert claims.validate(_ledger(tmp_path, body)) == []


def test_budget_charges_tests_to_chapters():
    from booktools.pytest_plugin import MACHINERY, Budget

    class Cfg:
        pass

    b = Budget(Cfg())
    assert b.chapter_of("book/part3_modeling/iii_6_uniform_random_rotations.ipynb::Cell 3") == "III.6"
    assert b.chapter_of("tests/coursework/test_grading.py::test_reference_solutions_get_full_marks[iii_4]") == "III.4"
    assert b.chapter_of("tests/test_book.py::test_there_are_notebooks") == MACHINERY


def test_budget_is_a_share_of_the_wall_clock_and_has_a_mean():
    from booktools.pytest_plugin import Budget

    class Report:
        def __init__(self, nodeid, duration, worker):
            self.nodeid, self.duration, self.when, self.passed = nodeid, duration, "call", True
            self.user_properties = ()
            self.node = type("W", (), {"gateway": type("G", (), {"id": worker})()})()

    class Cfg:
        option = type("O", (), {"keyword": "", "markexpr": "", "lf": False})()

    b = Budget(Cfg())
    b.full_run = lambda: True
    b.pytest_runtest_logreport(Report("book/part3_modeling/iii_6_uniform_random_rotations.ipynb::Cell 1", 100.0, "gw0"))
    b.pytest_runtest_logreport(Report("book/part3_modeling/iii_8_superquadrics.ipynb::Cell 1", 190.0, "gw1"))
    assert b.chapter_shares() == {"III.6": 50.0, "III.8": 95.0}  # two workers: half of the worker-seconds
    assert set(b.over_budget()) == {"III.8"}
    assert b.mean_share() == 72.5 and b.over_mean_budget()
    b.seconds["III.8"] = 20.0
    assert not b.over_budget() and not b.over_mean_budget()
