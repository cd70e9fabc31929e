"""environment.yml (conda) lists the same packages as pyproject.toml, and the lock file pins them all."""

from __future__ import annotations

import pathlib
import re
import tomllib

import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _name(req: str) -> str:
    name = re.split(r"[\s\[<>=!~;]", req.strip(), maxsplit=1)[0]
    return re.sub(r"[-_.]+", "-", name).lower()


def _pyproject() -> set[str]:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(meta["dependencies"])
    for group, items in meta["optional-dependencies"].items():
        reqs += [r for r in items if not r.startswith("gems[")]
    return {_name(r) for r in reqs}


def _environment() -> set[str]:
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    names = set()
    for dep in env["dependencies"]:
        if isinstance(dep, dict):
            names |= {_name(r) for r in dep.get("pip", []) if not r.startswith("-e")}
        elif _name(dep) not in {"python", "pip"}:
            names.add(_name(dep))
    return names


def test_environment_yml_matches_pyproject():
    assert _environment() == _pyproject()


def test_lock_pins_every_direct_dependency():
    pinned = {_name(line) for line in (ROOT / "requirements/lock.txt").read_text().splitlines() if "==" in line}
    assert _pyproject() <= pinned, sorted(_pyproject() - pinned)
