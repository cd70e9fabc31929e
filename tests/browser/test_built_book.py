"""The built book (``make book``) in a real browser: every page reads offline with its math rendered, its images
loaded and described, its links whole, its solutions hidden and no serious accessibility violation.

Needs the built book in ``_build/html`` and a Chromium (Debian's ``chromium``; ``.ci/run`` installs it). Without
them the tests are skipped with the reason, except under CI (``CI=true``), where that is a failure.
"""

from __future__ import annotations

import os
import pathlib
import re

import pytest

from booktools import browser

ROOT = pathlib.Path(__file__).resolve().parents[2]
HTML = pathlib.Path(os.environ.get("GG3_BOOK_HTML", ROOT / "_build" / "html"))
SHOTS = ROOT / "_build" / "screenshots"
SCREENSHOT_PAGE = "book/part3_modeling/iii_6_uniform_random_rotations.html"


def _need(condition: bool, why: str):
    if not condition:
        if os.environ.get("CI") == "true":
            pytest.fail(why)
        pytest.skip(why)


@pytest.fixture(scope="module")
def chromium():
    path = browser.find_chromium()
    _need(path is not None, "no Chromium (apt-get install chromium)")
    return path


@pytest.fixture(scope="module")
def built():
    _need((HTML / "index.html").is_file(), "the book is not built (make book)")
    return HTML


def _pages(root: pathlib.Path) -> list[pathlib.Path]:
    skip = {"genindex.html", "search.html", "py-modindex.html"}
    pages = [p for p in root.rglob("*.html") if p.name not in skip and "_static" not in p.parts and "_sources" not in p.parts]
    # index.html only redirects to the preface (a meta refresh): the preface itself is checked
    return sorted(p for p in pages if 'http-equiv="Refresh"' not in p.read_text(encoding="utf-8")[:2000])


SHARDS = 4  # the pages are checked in four tests, which pytest-xdist runs on both cores (conftest.py)


def test_the_shards_cover_every_page(built):
    pages = _pages(built)
    assert len(pages) >= 10, f"only {len(pages)} pages built"
    assert sorted(p for k in range(SHARDS) for p in pages[k::SHARDS]) == pages


@pytest.mark.parametrize("shard", range(SHARDS))
def test_every_page_in_the_browser(built, chromium, shard):
    pages = _pages(built)
    mine = pages[shard::SHARDS]
    reports = browser.check_pages(built, mine, chromium=chromium, contrast=browser.contrast_pages(built, pages))
    bad = {r.page: r.problems for r in reports if r.problems}
    lines = [f"{page}:\n    " + "\n    ".join(p[:300] for p in probs[:12]) for page, probs in bad.items()]
    assert not bad, f"{len(bad)} of {len(mine)} pages have problems:\n" + "\n".join(lines)


def test_contrast_is_checked_on_every_kind_of_page(built):
    pages = _pages(built)
    chosen = browser.contrast_pages(built, pages)
    names = {p.name for p in chosen}
    assert {"preface.html", "conventions.html", "claims.html"} <= names
    parts = {p.parent.name for p in pages if p.parent.name.startswith("part")}
    for part in parts:
        assert any(p.parent.name == part and p.name != "index.html" and p.name[0] in "iv" for p in chosen), part
        assert any(p.parent.name == part and p.name == "index.html" for p in chosen), part


def test_screenshots_of_one_chapter(built, chromium):
    written = browser.screenshots(built, built / SCREENSHOT_PAGE, SHOTS, chromium=chromium)
    assert len(written) == 2 and all(p.stat().st_size > 10_000 for p in written)


# The checker must see the faults it is there to see: plant them in a copy of a real page.


def _planted(built: pathlib.Path, tmp_name: str, edit) -> pathlib.Path:
    src = built / "book" / "conventions.html"
    target = src.with_name(tmp_name)
    target.write_text(edit(src.read_text(encoding="utf-8")), encoding="utf-8")
    return target


@pytest.fixture
def planted(built):
    made = []

    def make(name, edit):
        made.append(_planted(built, name, edit))
        return made[-1]

    yield make
    for p in made:
        p.unlink(missing_ok=True)


def test_checker_sees_a_broken_image(built, chromium, planted):
    page = planted("_planted_image.html", lambda t: t.replace("<h1>", '<img src="no-such-figure.png" alt="a figure"><h1>', 1))
    (report,) = browser.check_pages(built, [page], axe=False, chromium=chromium)
    assert any("image does not load" in p and "no-such-figure.png" in p for p in report.problems), report.problems


def test_checker_sees_an_image_without_alt_text(built, chromium, planted):
    fig = next((built / "_images").glob("*.png"))
    rel = os.path.relpath(fig, built / "book")
    page = planted("_planted_alt.html", lambda t: t.replace("<h1>", f'<img src="{rel}" alt="{fig.name}"><h1>', 1))
    (report,) = browser.check_pages(built, [page], axe=False, chromium=chromium)
    assert any("alt text" in p for p in report.problems), report.problems


def test_checker_sees_raw_tex_when_mathjax_is_not_there(built, chromium, planted):
    # what a reader saw offline when MathJax came from a CDN: the script is not loaded, the TeX stays raw
    def edit(t):
        t2 = re.sub(r'src="[^"]*mathjax/tex-chtml\.js[^"]*"', 'src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-chtml.js"', t)
        assert t2 != t, "the page does not load the bundled MathJax"
        return t2

    page = planted("_planted_tex.html", edit)
    (report,) = browser.check_pages(built, [page], axe=False, chromium=chromium)
    assert any("unrendered markup" in p for p in report.problems), report.problems
    assert any("network request" in p for p in report.problems), report.problems


def test_checker_sees_a_visible_solution_and_a_broken_anchor(built, chromium, planted):
    chapter = built / SCREENSHOT_PAGE
    text = chapter.read_text(encoding="utf-8")
    assert "solution" in text
    target = chapter.with_name("_planted_solution.html")
    # a solution without its dropdown class is shown at once; a link to an anchor that does not exist
    target.write_text(
        text.replace("toggle", "no-toggle").replace("<h1>", '<a href="#no-such-anchor">x</a><h1>', 1), encoding="utf-8"
    )
    try:
        (report,) = browser.check_pages(built, [target], axe=False, chromium=chromium)
    finally:
        target.unlink()
    assert any("solution visible" in p for p in report.problems), report.problems
    assert any("broken anchor" in p and "no-such-anchor" in p for p in report.problems), report.problems


def test_checker_sees_low_contrast_and_an_unnamed_button(built, chromium, planted):
    page = planted(
        "_planted_axe.html",
        lambda t: t.replace(
            '<article class="bd-article">',
            '<article class="bd-article"><p style="color:#bbb;background:#fff">faint text</p><button></button>',
            1,
        ),
    )
    (full,) = browser.check_pages(built, [page], chromium=chromium, contrast=True)
    assert any("color-contrast" in p for p in full.problems), full.problems
    assert any("button-name" in p for p in full.problems), full.problems
    (lite,) = browser.check_pages(built, [page], chromium=chromium, contrast=False)
    assert any("button-name" in p for p in lite.problems) and not any("color-contrast" in p for p in lite.problems)
