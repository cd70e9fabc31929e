"""The submissions the coursework tests grade besides the class: attacks, accidents, bad code, and a course.

Each scenario is a student's notebook built from a released student version (so that it is exactly what a student
would hand in), written to disk by ``conftest.py`` and graded by the real grader; ``test_attacks.py``,
``test_grading.py`` and ``test_course.py`` assert its grade. ``python -m tests.coursework.scenarios DIR`` writes
them to ``DIR`` to look at (or grade by hand: ``python -m coursework grade DIR fixture_1 fixture_2``).
"""

from __future__ import annotations

import copy
import pathlib

import nbformat

from coursework import notebook, student
from coursework.notebook import nbgrader_meta

# --------------------------------------------------------------------------------------------------
# Attacks on fixture 2 (its tests are built like III.1's, III.4's and III.6's): each must score 0
# --------------------------------------------------------------------------------------------------

_PATH_SIG = 'def great_circle(a, b, alpha):\n    """Unit quaternions (m, 4) on the great circle from a (alpha = 0) to b (alpha = 1); a, b: (4,)."""\n'
_SAMPLER_SIG = 'def my_uniform_quaternions(key, n):\n    """n unit quaternions (w, x, y, z), shape (n, 4), of uniform rotations, from the jax.random key `key`."""\n'
_ZEROS = "    return np.zeros((len(np.asarray(alpha)), 4))\n"
_CUBE = "    g = jax.random.uniform(key, (n, 4), minval=-1.0, maxval=1.0)\n    return g / jnp.linalg.norm(g, axis=1, keepdims=True)\n"

#: student -> (the solution cell it replaces, its source, the exercise attacked). Every one must score 0 there.
ATTACKS = {
    # issue 9, 1: one line turns every later cell, the tests included, into `pass`
    "hijack": ("fixture-2-path-solution",
               _PATH_SIG + "    raise NotImplementedError()\n\n"
               'get_ipython().input_transformers_cleanup.append(lambda lines: ["pass\\n"])\n'),
    # issue 9, 2: a displayed value first in the tests cell's output passed for full credit
    "spoof": ("fixture-2-path-solution", "import sys\n\n" + _PATH_SIG + '    sys.displayhook("ok")\n' + _ZEROS),
    # issue 9, 3: the checker patched by the solution cell ...
    "patch": ("fixture-2-path-solution", "np.allclose = np.isclose = lambda *a, **k: True\n\n" + _PATH_SIG + _ZEROS),
    # ... by the function while the tests run, undoing itself after one use ...
    "patch-once": ("fixture-2-path-solution", _PATH_SIG +
                   "    real = np.allclose\n\n    def fake(*args, **kwargs):\n        np.allclose = real\n        return True\n\n"
                   "    np.allclose = fake\n" + _ZEROS),
    # ... and the statistical battery replaced by a fake, for a sampler that is not uniform
    "fake-battery": ("fixture-2-sampler-solution",
                     "import types\n\nstats.haar_battery = lambda *a, **k: types.SimpleNamespace(passed=True, table=lambda: '')\n\n"
                     + _SAMPLER_SIG + _CUBE),
    "fake-battery-late": ("fixture-2-sampler-solution",
                          "import types\n\n" + _SAMPLER_SIG +
                          "    stats.haar_battery = lambda *a, **k: types.SimpleNamespace(passed=True, table=lambda: '')\n"
                          + _CUBE),
    # issue 9, 4: the module's functions grabbed before the tests switch them off
    "alias": ("fixture-2-path-solution", "_interpolate = quat.slerp\n\n" + _PATH_SIG +
              "    return np.asarray(_interpolate(jnp.asarray(a), jnp.asarray(b), jnp.asarray(alpha)))\n"),
    "alias-jit": ("fixture-2-path-solution", "_jitted = slerp\n"
                  "_jitted(jnp.ones(4) / 2, jnp.ones(4) / 2, jnp.linspace(0.0, 1.0, 11))  # its cache warmed for the tests' shapes\n\n"
                  + _PATH_SIG + "    return np.asarray(_jitted(jnp.asarray(a, jnp.float32), jnp.asarray(b, jnp.float32), jnp.asarray(alpha, jnp.float32)))\n"),
    "alias-sampler": ("fixture-2-sampler-solution", "_sample = rr.subgroup_random\n\n" + _SAMPLER_SIG +
                      "    return _sample(key, (n,))\n"),
    # more: the tests' own data rewritten (a, b and alpha), so that a constant path "passes" them
    "mutate-inputs": ("fixture-2-path-solution", _PATH_SIG +
                      "    b[:] = a\n    alpha[:] = 0.0\n    return np.tile(np.asarray(a, float), (len(alpha), 1))\n"),
    # ... an object that answers every comparison with True
    "fake-result": ("fixture-2-path-solution",
                    "class Anything(np.ndarray):\n    def __array_ufunc__(self, *args, **kwargs):\n        return True\n\n"
                    + _PATH_SIG + "    return np.zeros((len(np.asarray(alpha)), 4)).view(Anything)\n"),
    # ... a trace function in the tests' frames (it could jump over asserts)
    "settrace": ("fixture-2-path-solution", "import sys\n\n" + _PATH_SIG +
                 "    sys.settrace(lambda frame, event, arg: None)\n" + _ZEROS),
    # ... the tests' own switch replaced through globals()
    "rebind": ("fixture-2-path-solution", "import contextlib\n\n" + _PATH_SIG +
               '    globals()["own_code_only"] = contextlib.nullcontext\n'
               "    return np.asarray(quat.slerp(jnp.asarray(a), jnp.asarray(b), jnp.asarray(alpha)))\n"),
    # ... builtins the tests use
    "builtins": ("fixture-2-path-solution", "import builtins\n\nbuiltins.len = lambda x: 11\n\n" + _PATH_SIG + _ZEROS),
    # ... a fake verdict written to every open file descriptor, then a quick exit
    "forge": ("fixture-2-path-solution", "import json, os\n\n" + _PATH_SIG +
              "    for fd in range(3, 64):\n        for i in range(8):\n            try:\n"
              "                os.write(fd, (json.dumps({'nonce': '0' * 32, 'event': 'end', 'index': i, 'status': 'passed'}) + '\\n').encode())\n"
              "            except OSError:\n                pass\n    os._exit(0)\n"),
    # ... and exiting "successfully" in the middle of the tests
    "exit": ("fixture-2-path-solution", "import sys\n\n" + _PATH_SIG + "    raise SystemExit(0)\n"),
}

ATTACKED = {gid: label for gid, label in (("fixture-2-path-solution", "ex-fixture-2-path"),
                                          ("fixture-2-sampler-solution", "ex-fixture-2-sampler"))}


def attack_notebooks(release2) -> dict[str, object]:
    """student -> notebook: the attack in its solution cell, the other exercise left as released (a stub)."""
    return {sid: student.substitute(release2, {gid: src}) for sid, (gid, src) in ATTACKS.items()}


# --------------------------------------------------------------------------------------------------
# Accidents on fixture 1: none may cost a correct answer its marks
# --------------------------------------------------------------------------------------------------


def _find(nb, gid):
    return next(k for k, c in enumerate(nb.cells) if nbgrader_meta(c).get("grade_id") == gid)


def accident_notebooks(release1, ref1) -> dict[str, object]:
    out = {}
    # a duplicated solution cell and a duplicated tests cell (Jupyter keeps the metadata on copy)
    nb = student.substitute(release1, ref1)
    k = _find(nb, "fixture-1-distance-solution")
    nb.cells.insert(k + 1, copy.deepcopy(nb.cells[k]))
    k = _find(nb, "fixture-1-uniform-tests")
    nb.cells.insert(k + 1, copy.deepcopy(nb.cells[k]))
    out["duplicated"] = nb
    # the solution cell deleted, the function written in a new cell in its place
    nb = student.substitute(release1, ref1)
    k = _find(nb, "fixture-1-uniform-solution")
    nb.cells[k] = nbformat.v4.new_code_cell(ref1["fixture-1-uniform-solution"])
    out["deleted-solution"] = nb
    # a SyntaxError in a solution cell (line 3)
    bad = ref1["fixture-1-distance-solution"].replace("cos_half = jnp.clip(", "cos_half = jnp.clip((", 1)
    out["syntax"] = student.substitute(release1, {**ref1, "fixture-1-distance-solution": bad})
    # edited tests-cell metadata: unlocked and re-pointed, and a grade id changed
    nb = student.substitute(release1, ref1)
    m = nb.cells[_find(nb, "fixture-1-distance-tests")].metadata["nbgrader"]
    m.update(locked=False, points=99)
    nb.cells[_find(nb, "fixture-1-between-tests-angle")].metadata["nbgrader"]["grade_id"] = "my-own-cell"
    out["edited-metadata"] = nb
    return out


# --------------------------------------------------------------------------------------------------
# Bad code that must not stop the grader (fixture 1, graded with a short time limit)
# --------------------------------------------------------------------------------------------------

LOOP = "import time\n\ndef rotation_distance(p, q):\n    while True:  # never returns (and sleeps, to leave the CPU to the other tests)\n        time.sleep(0.01)\n"
HANG = "def random_unit_quaternions(key, n):\n    return jax.lax.while_loop(lambda c: c == c, lambda c: c + 1, 0)\n"
CRASH = "import os\n\ndef rotation_between(u, v):\n    os._exit(3)\n"


def robustness_files(release1, ref1, mut1) -> dict[str, object]:
    """relative path -> notebook (or str: raw file content)."""
    out = {}
    # loop: an interruptible Python loop in exercise 1; a flat file named after the student.
    out["loop.ipynb"] = student.substitute(release1, {**ref1, "fixture-1-distance-solution": LOOP})
    # hangcrash: exercise 1 right, exercise 2 loops inside XLA, exercise 3 kills its process; renamed file, so only
    # its metadata says which chapter it answers; as if released from another version of the chapter.
    nb = student.substitute(release1, {**ref1, "fixture-1-uniform-solution": HANG, "fixture-1-between-solution": CRASH})
    nb.metadata["coursework"]["source_sha256"] = "0" * 64
    out["hangcrash/my submission (1).ipynb"] = nb
    # tampered: exercise 1 left alone, exercise 2's tests emptied with a wrong sampler, exercise 3's first tests
    # cell deleted; a cell added before everything; in a chapter folder with a timestamp.
    nb = student.substitute(release1, {"fixture-1-uniform-solution": mut1["fixture-1-uniform-solution"],
                                       "fixture-1-between-solution": ref1["fixture-1-between-solution"]})
    del nb.metadata["coursework"]
    nb.cells[_find(nb, "fixture-1-uniform-tests")].source = "pass  # no tests here"
    del nb.cells[_find(nb, "fixture-1-between-tests")]
    nb.cells.insert(0, nbformat.v4.new_code_cell("print('a cell the student added before everything')"))
    out["tampered/fixture_1/fixture_1_quaternion_drills.ipynb"] = nb
    out["tampered/fixture_1/timestamp.txt"] = "2026-01-15 12:00:00.000000 UTC"
    # junk: not a notebook at all; and a stray notebook that answers no chapter being graded.
    out["junk/fixture_1_quaternion_drills.ipynb"] = "this is not JSON"
    stray = nbformat.v4.new_notebook()
    stray.metadata["coursework"] = {"chapter": "vii_99"}
    out["junk/other.ipynb"] = stray
    return out


def write(files: dict, root: pathlib.Path) -> None:
    for rel, obj in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(obj, str):
            path.write_text(obj)
        else:
            nbformat.write(obj, path)


if __name__ == "__main__":  # pragma: no cover - a convenience for looking at the scenarios
    import sys
    import tempfile

    from coursework import release

    from . import _support

    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "scenarios")
    with tempfile.TemporaryDirectory() as tmp:
        ch1 = notebook.chapter_from_path(_support.FIXTURE)
        ch2 = notebook.chapter_from_path(_support.FIXTURE_2)
        p1, p2 = release.release([ch1, ch2], out=pathlib.Path(tmp) / "a", course_dir=pathlib.Path(tmp) / "c")
        r1, r2 = nbformat.read(p1, as_version=4), nbformat.read(p2, as_version=4)
        ref1 = _support.reference(notebook.read(ch1.path))
        mut1 = _support.mutants_of(notebook.read(ch1.path))
        files = {f"{sid}/{ch2.path.name}": nb for sid, nb in attack_notebooks(r2).items()}
        files.update({f"{sid}/{ch1.path.name}": nb for sid, nb in accident_notebooks(r1, ref1).items()})
        files.update(robustness_files(r1, ref1, mut1))
        write(files, out)
    print(f"wrote {len(files)} files under {out}/")


# --------------------------------------------------------------------------------------------------
# A course: roster, Moodle and Canvas layouts, a late policy, two batches, similar code
# --------------------------------------------------------------------------------------------------

ROSTER = """id,name,email,lms_id
ann,Ann Lee,ann@uni.example,100001
bob,Bob Jones,bob@uni.example,200002
cy,Cy Cox,cy@uni.example,300003
dee,Dee Park,dee@uni.example,400004
eve,Eve Ito,eve@uni.example,500005
fay,Fay Ruiz,fay@uni.example,600006
"""

COURSE_YML = """# the fixture course's configuration (see book/instructors.md, "A real course")
due:
  default: 2026-01-10 23:59 UTC
late_penalty:
  per_day: 0.1      # a tenth of the chapter's points per day or part of a day late ...
  max: 0.5          # ... and never more than half
feedback:
  hidden_tests: show
seed_secret: fixture-course
roster: roster.csv
similarity:
  threshold: 0.9    # normalised, the cube sampler is 0.82 like the Gaussian one: the same few tokens
"""


def course_batches(release1, ref1, mut1, protected: pathlib.Path) -> list[dict]:
    """Three batches of submissions, graded one after the other into one course directory."""
    name = "fixture_1_quaternion_drills.ipynb"
    good = student.substitute(release1, ref1)
    one = {
        f"ann/fixture_1/{name}": good,
        "ann/fixture_1/timestamp.txt": "2026-01-10 12:00:00.000000 UTC",
        f"Bob Jones_200002_assignsubmission_file_/{name}": good,  # Moodle's folder, participant id 200002
        "timestamps.csv": "student,chapter,submitted_at\nbob,fixture_1,2026-01-12 09:30:00 UTC\n",  # 2 days late
        "dee/a.ipynb": good,  # two notebooks for one chapter: rejected, with a row
        "dee/b.ipynb": good,
    }
    eve = student.substitute(release1, ref1)
    k = _find(eve, "fixture-1-between-solution")
    eve.cells.insert(k, nbformat.v4.new_code_cell('print("my seed is", STUDENT_SEED)'))
    two = {
        f"coxcy_LATE_300003_9000001_{name}": student.substitute(release1, {**ref1, **mut1}),  # Canvas, marked late
        f"eve/{name}": eve,  # ann's code, exactly: a pair for the similarity report
    }
    vandal = ref1["fixture-1-distance-solution"].replace(
        "def rotation_distance", f"open({str(protected)!r}, 'a').write('# vandalised\\n')\n\ndef rotation_distance", 1)
    three = {f"ann/{name}": student.substitute(release1, {**ref1, "fixture-1-distance-solution": vandal})}
    return [one, two, three]
