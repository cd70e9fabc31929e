"""The instructors' page and the book's launch/download buttons: generated parts up to date, configuration valid."""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

import yaml

from coursework import course, notebook, table

from . import _support

ROOT = _support.ROOT
REPO = "https://github.com/gg3-jax/graphics-gems-iii-jax"


def test_the_exercises_table_is_up_to_date():
    assert table.current() == table.table(), (
        "book/instructors.md lists other exercises than the chapters have; run "
        "`.venv/bin/python -m coursework table --write`"
    )


def test_the_table_names_every_exercise_and_what_is_graded():
    text = table.table()
    for ch in notebook.discover():
        parsed = notebook.read(ch.path)
        for ex in parsed.exercises:
            assert f"{ex.number}. {table.display_name(ex.name)}".rstrip() in text
        for ex in parsed.graded:
            for i in ex.solution_cells:
                for sig in table.signatures(parsed.cell_source(i)):
                    assert f"`{sig}`" in text
    assert "(graded)" not in text, "the points column says which are graded"
    assert not re.search(r"\{[A-Za-z_][\w.()\[\], ]*\}", text.replace("{doc}", "")), "no raw f-string placeholders"


def test_checks_reads_assert_messages_visible_then_hidden():
    src = (
        'assert f(1) == 2, "doubles"\n'
        "np.testing.assert_allclose(f(2), 4)\n"
        "### BEGIN HIDDEN TESTS\n"
        'assert f(-1) == -2, f"odd at {k}"\n'
        "assert f(0) == 0\n"
        "### END HIDDEN TESTS\n"
    )
    visible, hidden = table.checks(src)
    assert visible == ["doubles", "`np.testing.assert_allclose(f(2), 4)`"]
    assert hidden == ["odd at …", "`f(0) == 0`"]
    assert table.signatures("def f(x, *, y=1):\n    pass\nz = 1") == ["f(x, *, y=1)"]


def test_the_page_is_linked_from_nowhere_it_cannot_reach():
    """Every {doc} link of the generated table points at a chapter in the table of contents."""
    toc = table._toc_files()
    for target in re.findall(r"\{doc\}`[^<`]*<([^>]+)>`", table.table()):
        assert f"book/{target}" in toc


def test_launch_and_download_buttons_are_configured_once():
    cfg = yaml.safe_load((ROOT / "_config.yml").read_text())
    assert cfg["repository"] == {"url": REPO, "branch": "main", "path_to_book": ""}
    assert cfg["launch_buttons"]["binderhub_url"] == "https://mybinder.org"
    assert cfg["launch_buttons"]["colab_url"] == "https://colab.research.google.com"
    assert (ROOT / "_config.yml").read_text().count(REPO) == 1, "the repository URL is defined once"
    assert course.repository() == (REPO, "main")


def test_jupyter_book_turns_the_configuration_into_the_theme_options():
    from jupyter_book.config import get_final_config, validate_yaml

    assert validate_yaml(yaml.safe_load((ROOT / "_config.yml").read_text()), raise_on_errors=True) is None
    sphinx, _ = get_final_config(
        user_yaml=ROOT / "_config.yml", sourcedir=ROOT, cli_config={"latex_individualpages": False}
    )
    theme = sphinx["html_theme_options"]
    assert theme["repository_url"] == REPO and theme["repository_branch"] == "main"
    assert theme["launch_buttons"]["binderhub_url"] and theme["launch_buttons"]["colab_url"]
    assert theme["use_download_button"] is True
    assert theme["search_bar_text"], "Jupyter Book's own theme defaults are kept (merged, not replaced)"
    assert sphinx["bibtex_reference_style"] == "author_year", "the rest of sphinx.config still applies"


def test_make_has_the_coursework_targets():
    text = (ROOT / "Makefile").read_text()
    assert re.search(r"^assignments: \$\(STAMP\)\n\t\$\(BIN\)/python -m coursework release \$\(CHAPTERS\) ", text, re.M)
    assert "--roster" in text and "--config" in text and '--tests "$(TESTS)"' in text
    assert re.search(r"^grade: \$\(STAMP\)\n\t\$\(BIN\)/python -m coursework grade \"\$\(SUBMISSIONS\)\"", text, re.M)


def test_the_command_line_checks_and_refuses_politely(tmp_path):
    run = [sys.executable, "-m", "coursework"]
    ok = subprocess.run(run + ["check", str(_support.FIXTURE)], cwd=ROOT, capture_output=True, text=True)
    assert ok.returncode == 0 and "fixture_1: ok (5 exercises, 3 graded)" in ok.stdout
    no = subprocess.run(run + ["grade", ""], cwd=ROOT, capture_output=True, text=True)
    assert no.returncode != 0 and "SUBMISSIONS=<dir>" in no.stderr
    bad = subprocess.run(run + ["release", "xiv_99"], cwd=ROOT, capture_output=True, text=True)
    assert bad.returncode != 0 and "no chapter 'xiv_99'" in bad.stderr
    assert pathlib.Path(ROOT / ".gitignore").read_text().count("/assignments/") == 1
