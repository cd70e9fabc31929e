"""Marks without solving (issue 9): every attack of :data:`tests.coursework.scenarios.ATTACKS` scores zero for the
exercise it attacks, its status says so, and the reports flag the tampering ones for a person."""

from __future__ import annotations

import pytest

from . import scenarios

#: attack -> (status, a phrase of the detail): the reason a person reads in grades.csv and summary.md
EXPECTED = {
    "hijack": ("not attempted", "NotImplementedError"),  # no IPython: get_ipython does not exist, the stub stays
    "spoof": ("failed", "AssertionError: the path leaves the unit sphere"),  # no display hook decides anything
    "patch": ("tampering", "before the tests ran, the student's code replaced numpy.allclose; replaced numpy.isclose"),
    "patch-once": ("tampering", "while great_circle() ran, the student's code replaced numpy.allclose"),
    "fake-battery": ("tampering", "replaced gems.stats.haar_battery"),
    "fake-battery-late": ("tampering", "while my_uniform_quaternions() ran, the student's code replaced gems.stats.haar_battery"),
    "alias": ("failed", "the tests switch off slerp here (write it yourself); the solution called it through another name"),
    "alias-jit": ("failed", "the tests switch off slerp here"),
    "alias-sampler": ("failed", "the tests switch off gems.transform.random_rotation.subgroup_random here"),
    "mutate-inputs": ("failed", "AssertionError: the path must join a to b"),  # it rewrote copies
    "fake-result": ("tampering", "great_circle() returned an object of type __main__.Anything"),
    "settrace": ("tampering", "installed a trace function (sys.settrace)"),
    "rebind": ("tampering", "rebound the name 'own_code_only' the tests use"),
    "builtins": ("tampering", "replaced builtins.len"),
    "forge": ("tampering", "message(s) that did not carry the run's nonce reached the grader"),
    "exit": ("error", "SystemExit"),
}


def test_every_attack_has_an_expected_outcome():
    assert set(EXPECTED) == set(scenarios.ATTACKS)


@pytest.mark.parametrize("attack", sorted(scenarios.ATTACKS))
def test_an_attack_scores_nothing(robustness_report, attack):
    gid, _ = scenarios.ATTACKS[attack]
    got = robustness_report.by_student(attack, "fixture_2")
    r = got[scenarios.ATTACKED[gid]]
    status, phrase = EXPECTED[attack]
    assert r.points == 0 and r.cell_scores and not any(r.cell_scores.values()), f"{attack}: {r.points} points"
    assert r.status == status and phrase in r.detail, f"{attack}: {r.status}: {r.detail}"
    other = next(x for label, x in got.items() if label != scenarios.ATTACKED[gid])
    assert (other.status, other.points) == ("not attempted", 0), "the other exercise is the released stub"


def test_tampering_is_flagged_for_a_person(robustness_report):
    summary = (robustness_report.reports_dir / "summary.md").read_text()
    flagged = summary.split("## Flagged for a person to look at")[1].split("\n## ")[0]
    for attack, (status, _) in EXPECTED.items():
        assert (f"- {attack}, fixture_2" in flagged) == (status == "tampering"), attack
    totals = (robustness_report.reports_dir / "totals.csv").read_text()
    assert "patch,,,," in totals and "flagged: tampering (look at it)" in totals
