"""Running exercises in grading processes (:mod:`coursework.judge`): zygotes, sockets, nonces and time limits.

A :class:`Zygote` is a process that has run the imports of one chapter's setup cell and nothing else; each exercise
of each submission is graded in a child forked from it (or, when forking is unsafe, in a fresh process), so that
starting one costs milliseconds instead of the seconds JAX, SciPy and VTK take to import. :func:`run` sends a job,
enforces the time limit of every cell (the child is killed, with everything it started, when a cell runs past it)
and returns one result per cell; a message that does not carry the run's nonce is ignored and reported.
"""

from __future__ import annotations

import json
import os
import pathlib
import secrets
import select
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

from coursework import course

JUDGE = pathlib.Path(__file__).with_name("judge.py")


def _env() -> dict:
    env = dict(os.environ)
    env.update(course.KERNEL_ENV)
    env.pop("PYTHONPATH", None)
    env["PYTHONPATH"] = str(course.ROOT)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


class Zygote:
    """A process holding a chapter's imports, forking a grading child per job (or telling us to spawn one)."""

    def __init__(self, setup_source: str, preimport: list[str], setup_timeout: float):
        self.setup = {"source": setup_source, "preimport": preimport}
        self.lock = threading.Lock()
        self.tmp = tempfile.TemporaryDirectory(prefix="coursework-zygote-")
        self.proc = subprocess.Popen(
            [sys.executable, str(JUDGE), "serve"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, env=_env(), cwd=self.tmp.name, text=True, start_new_session=True,
        )
        self.proc.stdin.write(json.dumps(self.setup) + "\n")
        self.proc.stdin.flush()
        self.mode, self.why = "spawn", "the zygote did not answer"
        ready, _, _ = select.select([self.proc.stdout], [], [], setup_timeout)
        if ready:
            line = self.proc.stdout.readline()
            try:
                info = json.loads(line)
                self.mode, self.why = info.get("mode", "spawn"), info.get("why", "")
            except ValueError:
                pass
        if self.mode != "fork":
            self.close()

    def start(self, job: dict):
        """Start the job; return the Popen of a spawned process (None when forked)."""
        if self.mode == "fork":
            with self.lock:
                try:
                    self.proc.stdin.write(json.dumps(job) + "\n")
                    self.proc.stdin.flush()
                    return None
                except (BrokenPipeError, OSError):
                    self.mode = "spawn"
        p = subprocess.Popen(
            [sys.executable, str(JUDGE), "run"], stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, env=_env(), cwd=job["cwd"], text=True, start_new_session=True,
        )
        p.stdin.write(json.dumps(job))
        p.stdin.close()
        return p

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.proc.stdin.close()
            except OSError:
                pass
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                _kill(self.proc.pid)
        self.tmp.cleanup()


def _kill(pid) -> None:
    if not pid:
        return
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def run(zygote: Zygote, cells: list[dict], *, timeout: float, setup_timeout: float, seed=None) -> tuple[list[dict], int]:
    """Run one exercise's cells (``{"kind": "setup"|"student"|"tests", "source", "grade_id"}``) in a grading
    process; one result per cell (``status``: passed, failed, error, not attempted, tampering, timed out,
    crashed, not run), and how many messages came without the run's nonce (forged verdicts)."""
    nonce = secrets.token_hex(16)
    results: list[dict | None] = [None] * len(cells)
    forged = 0
    with tempfile.TemporaryDirectory(prefix="coursework-run-") as tmp:
        path = os.path.join(tmp, "judge.sock")
        srv = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        srv.bind(path)
        srv.listen(1)
        work = os.path.join(tmp, "cwd")
        os.mkdir(work)
        job = {"nonce": nonce, "socket": path, "cwd": work, "cells": cells, "preimport": zygote.setup["preimport"],
               "seed": seed}
        proc = zygote.start(job)
        pid = proc.pid if proc is not None else None
        srv.settimeout(setup_timeout)
        try:
            conn, _ = srv.accept()
        except socket.timeout:
            _kill(pid)
            return [{"status": "crashed", "detail": "the grading process did not start"} for _ in cells], 0
        finally:
            srv.close()
        buf, current, done = b"", None, False
        deadline = time.monotonic() + setup_timeout
        limit = setup_timeout
        while not done:
            left = deadline - time.monotonic()
            ready, _, _ = select.select([conn], [], [], max(0.0, left))
            if not ready:
                if current is not None:
                    results[current] = {"status": "timed out", "detail": f"no result within the {limit:g} s limit"}
                break
            chunk = conn.recv(65536)
            if not chunk:
                if current is not None and results[current] is None:
                    results[current] = {"status": "crashed",
                                        "detail": "the process died (the code exited, crashed or ran out of memory)"}
                break
            buf += chunk
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                try:
                    msg = json.loads(line)
                except ValueError:
                    forged += 1
                    continue
                if not isinstance(msg, dict) or msg.get("nonce") != nonce:
                    forged += 1
                    continue
                ev = msg.get("event")
                if ev == "pid":
                    pid = msg.get("pid") or pid
                elif ev == "begin":
                    current = int(msg["index"])
                    kind = cells[current]["kind"]
                    limit = setup_timeout if kind == "setup" else timeout
                    deadline = time.monotonic() + limit
                elif ev == "end":
                    i = int(msg["index"])
                    results[i] = {k: v for k, v in msg.items() if k not in ("nonce", "event", "index")}
                elif ev == "done":
                    done = True
        conn.close()
        _kill(pid)
        if proc is not None:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
    out = [r if r is not None else {"status": "not run", "detail": ""} for r in results]
    return out, forged
