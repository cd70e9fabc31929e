"""pytest plugin of the book (loaded by the root ``conftest.py``): the per-chapter test budget and the check that
every test named as evidence in a claims ledger was run and passed.

Budget. Every test's duration (setup, call and teardown) is charged to a chapter: a notebook cell to the chapter
whose notebook (or ``extra_pages``) it is, a unit test to the chapter whose ledger lists its file under ``tests``,
a benchmark run to the chapter that lists the benchmark, and work that a test reports on behalf of chapters
(``item.user_properties.append(("budget", {"III.6": seconds, ...}))``, as the coursework grader does for its
batched kernels) to those chapters. The rest is the book's machinery.

A chapter's *time* is its share of the run's wall clock: the seconds its tests took, summed over the workers,
divided by the number of workers (``make test`` runs two, one per core, and each worker's tests run while the
other's do; a chapter whose tests took 60 worker-seconds adds about 30 s to the run). The budget is that
``make test`` fits the whole book, 66 chapters, in 40 minutes: a chapter takes at most ``BUDGET_S`` (90 s;
``GG3_CHAPTER_BUDGET_S`` changes it) and the chapters take ``MEAN_BUDGET_S`` (35 s) on average. The run ends
with a table of the ten slowest chapters (both columns), the mean, the machinery, and the wall clock. With
``GG3_ENFORCE_BUDGET=1`` (``.ci/run`` sets it) a full run over either budget fails.

Evidence. In a full run (``tests`` and ``book`` collected, no ``-k``/``-m`` selection), every node id that a
ledger names must have run and passed; a ledger that points at a test that was skipped, deselected, renamed or
failing fails the run.
"""

from __future__ import annotations

import collections
import os
import pathlib
import re
import time

import pytest

BUDGET_S = 90.0
MEAN_BUDGET_S = 35.0
MACHINERY = "(machinery)"


def _chapter_maps():
    from booktools import claims

    files, benches, pages = {}, {}, {}
    for l in claims.all_ledgers():
        pages[l.notebook.stem] = l.chapter
        for p in l.extra_pages:
            pages[p] = l.chapter
        for t in l.tests:
            files.setdefault(t, l.chapter)
        for b in l.benchmarks:
            benches.setdefault(b, l.chapter)
    return files, benches, pages


class Budget:
    def __init__(self, config):
        self.config = config
        self.files, self.benches, self.pages = _chapter_maps()
        self.seconds = collections.defaultdict(float)
        self.passed: set[str] = set()
        self.limit = float(os.environ.get("GG3_CHAPTER_BUDGET_S", BUDGET_S))
        self.mean_limit = MEAN_BUDGET_S
        self.enforce = os.environ.get("GG3_ENFORCE_BUDGET", "") not in ("", "0")
        self.workers: set[str] = set()
        self.started = time.perf_counter()

    def chapter_of(self, nodeid: str) -> str:
        file, _, rest = nodeid.partition("::")
        path = pathlib.PurePosixPath(file)
        if path.suffix == ".ipynb":
            if path.stem in self.pages:
                return self.pages[path.stem]
            m = re.match(r"^([iv]+)_(\d+)_", path.stem)
            return f"{m.group(1).upper()}.{int(m.group(2))}" if m else MACHINERY
        if file in self.files:
            return self.files[file]
        param = re.search(r"\[(.*)\]$", rest)
        if param:
            key = param.group(1)
            if key in self.benches:
                return self.benches[key]
            m = re.match(r"^([iv]+)_(\d+)$", key)
            if m:
                return f"{m.group(1).upper()}.{int(m.group(2))}"
        return MACHINERY

    @pytest.hookimpl
    def pytest_runtest_logreport(self, report):
        node = getattr(report, "node", None)  # the xdist worker that ran it (absent without xdist)
        self.workers.add(getattr(getattr(node, "gateway", None), "id", "main"))
        duration = float(getattr(report, "duration", 0.0) or 0.0)
        for name, value in getattr(report, "user_properties", ()):
            if name == "budget" and isinstance(value, dict) and report.when == "setup":
                for chapter, s in value.items():
                    self.seconds[chapter] += float(s)
                    duration -= float(s)
        self.seconds[self.chapter_of(report.nodeid)] += max(duration, 0.0)
        if report.when == "call" and report.passed:
            self.passed.add(report.nodeid)

    def share(self, seconds: float) -> float:
        """Worker-seconds as a share of the wall clock."""
        return seconds / max(1, len(self.workers))

    def chapter_shares(self) -> dict[str, float]:
        return {c: self.share(s) for c, s in self.seconds.items() if c != MACHINERY}

    def over_budget(self) -> dict[str, float]:
        return {c: s for c, s in self.chapter_shares().items() if s > self.limit}

    def mean_share(self) -> float:
        shares = self.chapter_shares()
        return sum(shares.values()) / len(shares) if shares else 0.0

    def over_mean_budget(self) -> bool:
        return self.full_run() and self.mean_share() > self.mean_limit

    def full_run(self) -> bool:
        opt = self.config.option
        if getattr(opt, "keyword", "") or getattr(opt, "markexpr", "") or getattr(opt, "lf", False):
            return False
        root = pathlib.Path(str(self.config.rootpath))
        args = {pathlib.Path(a.split("::")[0]).resolve() for a in self.config.args}
        return (root / "tests").resolve() in args and (root / "book").resolve() in args

    def missing_evidence(self) -> dict[str, list[str]]:
        from booktools import claims

        missing = {}
        for node, ids in claims.evidence_tests().items():
            if not any(p == node or p.startswith(node + "[") for p in self.passed):
                missing[node] = ids
        return missing

    @pytest.hookimpl
    def pytest_terminal_summary(self, terminalreporter):
        if not self.seconds:
            return
        tr = terminalreporter
        w = max(1, len(self.workers))
        chapters = sorted(((s, c) for c, s in self.seconds.items() if c != MACHINERY), reverse=True)
        tr.section("time per chapter (notebook, unit tests, benchmark, grading)")
        tr.write_line(f"{'chapter':<14}{'seconds':>9}{'worker-s':>10}   (seconds: share of the wall clock, {w} worker(s))")
        for s, c in chapters[:10]:
            flag = "   over the budget!" if self.share(s) > self.limit else ""
            tr.write_line(f"{c:<14}{self.share(s):>9.1f}{s:>10.1f}{flag}")
        n = len(chapters)
        wall = time.perf_counter() - self.started
        if n:
            mean = sum(s for s, _ in chapters) / n
            tr.write_line(f"{'mean':<14}{self.share(mean):>9.1f}{mean:>10.1f}   over {n} chapters (budget {self.mean_limit:.0f} s)")
        m = self.seconds.get(MACHINERY, 0.0)
        tr.write_line(f"{MACHINERY:<14}{self.share(m):>9.1f}{m:>10.1f}")
        per = f"{wall / n:.1f} s a chapter with the machinery; " if n else ""
        tr.write_line(f"{'wall clock':<14}{wall:>9.1f}{'':>10}   ({per}at most {self.limit:.0f} s a chapter)")
        over = self.over_budget()
        verdict = "fails the run" if self.enforce else "not enforced: set GG3_ENFORCE_BUDGET=1"
        if over:
            tr.write_line(f"over the budget: {', '.join(sorted(over))} ({verdict})")
        if self.over_mean_budget():
            tr.write_line(f"the mean is over its budget of {self.mean_limit:.0f} s ({verdict})")
        if self.full_run():
            missing = self.missing_evidence()
            if missing:
                tr.section("claims ledgers name tests that did not run or did not pass")
                for node, ids in sorted(missing.items()):
                    tr.write_line(f"{node}   (evidence for {', '.join(ids)})")

    @pytest.hookimpl(trylast=True)
    def pytest_sessionfinish(self, session, exitstatus):
        bad = self.over_budget()
        if self.full_run() and self.missing_evidence():
            session.exitstatus = pytest.ExitCode.TESTS_FAILED
        if (bad or self.over_mean_budget()) and self.enforce:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_configure(config):
    if hasattr(config, "workerinput"):  # an xdist worker: the controller keeps the books
        return
    config.pluginmanager.register(Budget(config), "gg3-budget")
