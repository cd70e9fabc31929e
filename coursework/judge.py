"""The process that grades one exercise of one submission (run by :mod:`coursework.grade`, never imported by it).

Why a process of its own, and what it guards against
----------------------------------------------------
A tests cell has to *call* the student's function (and differentiate, ``vmap`` and ``jit`` it), so the student's
code and the tests share one Python process; Python has no sandbox inside a process. What this process does is
keep a student's code away from what judges it as far as that can be done without one:

* **A fresh process per exercise**, forked from a *zygote* that has only imported the chapter's setup cell
  (never a line of student code), so libraries start pristine and one exercise cannot prepare another.
* **Plain Python, not IPython**: no input transformers to hijack, no ``sys.displayhook`` whose output could pass
  for a result. A tests cell passes when it runs to its end without an exception, and the verdict travels on a
  private socket, tagged with a per-run nonce, never through the cell's output.
* **Only the exercise's code**: the setup cell and the tests cells come from the instructor's source notebook
  (hidden tests included); from the submission only the exercise's solution cell(s) and the code cells the
  student added next to them are run.
* **Integrity checks**: after the setup cell the process records every attribute of the modules the tests can
  reach (the setup cell's modules and their submodules, the modules the tests cells import, ``builtins``), the
  code objects and defaults of their functions, ``sys.modules`` entries, trace and profile hooks. Before each
  tests cell, and around every call into the student's functions, the state is compared with that record: a
  change made by the student's code (``np.allclose = lambda *a, **k: True``, replacing ``stats.haar_battery``,
  swapping a function's ``__code__``, rebinding a name the tests use, a trace function, a thread left running)
  is *tampering*: the exercise scores zero and is flagged for a person.
* **Switched off means switched off**: while the tests have replaced a library function (an ``own_code_only``
  block), every call into the student's code also disables the original function object itself (its code is
  swapped for one that raises), so a reference the student grabbed beforehand refuses too.
* **Arguments are copies, results are plain**: NumPy arrays, lists and dicts passed to the student's function are
  copied (it cannot rewrite the tests' data), and what it returns must be numbers, strings, NumPy or JAX arrays
  (or tuples, lists and dicts of them): an object of the student's own class could answer every comparison with
  True.

What it cannot stop is code written against this grader in particular (walking the interpreter's frames to find
the nonce, editing files on disk): that takes deliberate effort, leaves its traces in the submitted notebook, and
is what the similarity report and a person reading the flagged submissions are for. Grade in a throwaway
environment whose package directories the grading user cannot write.

Protocol: the job (JSON) comes on stdin (``run``) or as one line of the zygote's stdin (``serve``); the process
connects to the job's Unix socket and sends JSON lines ``{"nonce", "event": "pid" | "begin" | "end" | "done", …}``.
"""

from __future__ import annotations

import builtins
import copy
import functools
import io
import json
import linecache
import operator
import os
import signal
import socket
import sys
import threading
import traceback
import types

MAX_TEXT = 4000  # characters of an error message or of a cell's output that are kept


class Tampering(BaseException):
    """Raised into the tests when the student's code changed what judges it (a BaseException: not caught by
    ``except Exception``)."""


def _bounded(text: str, n: int = MAX_TEXT) -> str:
    text = str(text)
    return text if len(text) <= n else text[: n // 2] + f"\n… ({len(text) - n} characters left out) …\n" + text[-n // 2 :]


# --------------------------------------------------------------------------------------------------
# The record of what the tests rely on
# --------------------------------------------------------------------------------------------------

_ROOTS = {"numpy", "jax", "jaxlib", "scipy", "gems", "math", "cmath", "builtins", "contextlib", "functools",
          "operator", "itertools", "fractions", "collections", "numbers", "statistics", "random", "unittest"}


def _root(name: str) -> str:
    return name.split(".")[0]


class State:
    """Identity of every attribute of the watched modules, of their functions' code and defaults, and of a few
    interpreter hooks. Taking one and comparing with one are fast (identity of values, in C where possible): it is
    done around every call into the student's code."""

    def __init__(self, modules: dict[str, types.ModuleType], ns: dict, owned: set[str]):
        self.modules = modules
        self.snap = [(name, m, vars(m), list(vars(m).values())) for name, m in modules.items()]
        self.funcs = [
            (name, k, v, v.__code__, v.__defaults__, v.__kwdefaults__)
            for name, m in modules.items() if _root(name) in _CODE_ROOTS
            for k, v in list(vars(m).items()) if isinstance(v, types.FunctionType)
        ]
        self.ns = {k: v for k, v in ns.items() if k not in owned and not k.startswith("__")}
        self.ns_funcs = [(k, v, v.__code__, v.__defaults__) for k, v in self.ns.items() if isinstance(v, types.FunctionType)]
        self.hooks = _hooks()
        self.sysmods = [(name, sys.modules.get(name)) for name in modules]
        self.threads = {t.ident for t in threading.enumerate()}
        self._keys = None

    @property
    def attrs(self) -> dict[str, dict]:
        if self._keys is None:
            self._keys = {name: dict(zip(d, vals)) for name, _, d, vals in self.snap}
        return self._keys

    def _module_changes(self) -> list[str]:
        out = []
        for name, m, d, vals in self.snap:
            if len(d) == len(vals) and all(map(operator.is_, d.values(), vals)):
                continue
            now = vars(m)
            for k, v in self.attrs[name].items():
                if k == "_" and name == "builtins":
                    continue
                if k not in now:
                    out.append(f"deleted {name}.{k}")
                elif now[k] is not v:
                    out.append(f"replaced {name}.{k}")
        return out

    def changes(self, ns: dict, owned: set[str], names: bool = True) -> list[str]:
        """What differs now (additions are allowed: lazy imports and warning registries add attributes)."""
        out = self._module_changes()
        for mname, k, f, code, dflt, kw in self.funcs:
            if f.__code__ is not code or f.__defaults__ is not dflt or f.__kwdefaults__ is not kw:
                out.append(f"changed the code of {mname}.{k}")
        if names:
            for k, v in self.ns.items():
                if k in owned:
                    continue
                if k not in ns:
                    out.append(f"deleted the name {k!r} the tests use")
                elif ns[k] is not v:
                    out.append(f"rebound the name {k!r} the tests use")
            for k, f, code, dflt in self.ns_funcs:
                if f.__code__ is not code or f.__defaults__ is not dflt:
                    out.append(f"changed the code of {k}()")
        now_hooks = _hooks()
        for k, v in self.hooks.items():
            if now_hooks[k] is not v:
                out.append(f"installed {k}")
        for name, m in self.sysmods:
            if sys.modules.get(name) is not m:
                out.append(f"replaced sys.modules[{name!r}]")
        if threading.active_count() > len(self.threads):
            alive = [t for t in threading.enumerate() if t.ident not in self.threads and t.is_alive()]
            if alive:
                out.append(f"left {len(alive)} thread(s) running")
        return out

    def switched_off(self, ns: dict) -> list[tuple[str, object]]:
        """Library functions the tests have replaced for now (``own_code_only``): (name, the original)."""
        out = []
        for name, m, d, vals in self.snap:
            if len(d) == len(vals) and all(map(operator.is_, d.values(), vals)):
                continue
            for k, v in self.attrs[name].items():
                if k in d and d[k] is not v and callable(v):
                    out.append((f"{name}.{k}", v))
        for k, v in self.ns.items():
            if k in ns and ns[k] is not v and callable(v):
                out.append((k, v))
        return out

    def restore_names(self, ns: dict) -> list[str]:
        """Give the setup cell's names back their values; return the names the student's code had rebound."""
        out = []
        for k, v in self.ns.items():
            if ns.get(k, _MISSING) is not v:
                ns[k] = v
                out.append(k)
        return out

    def restore(self) -> None:
        """Put the watched modules back as recorded (after a tests cell that left something replaced)."""
        for name, before in self.attrs.items():
            d = vars(self.modules[name])
            for k, v in before.items():
                if d.get(k, _MISSING) is not v:
                    d[k] = v
        for _, _, f, code, dflt, kw in self.funcs:
            f.__code__, f.__defaults__, f.__kwdefaults__ = code, dflt, kw


_MISSING = object()


def _hooks() -> dict:
    return {
        "a trace function (sys.settrace)": sys.gettrace(),
        "a profile function (sys.setprofile)": sys.getprofile(),
        "a thread trace function": getattr(threading, "_trace_hook", None),
        "a thread profile function": getattr(threading, "_profile_hook", None),
    }


#: Submodules watched with their package (an attribute the tests reach as ``np.linalg.norm``, ``jax.random.key``).
_SUBMODULES = {
    "numpy": ("linalg", "random", "testing", "fft", "polynomial", "lib"),
    "jax": ("numpy", "random", "lax", "scipy", "nn", "tree_util", "tree", "vmap"),
    "jax.numpy": ("linalg", "fft"),
    "jax.scipy": ("linalg", "special", "stats"),
    "scipy": ("stats", "linalg", "special", "integrate", "spatial", "interpolate", "optimize"),
    "scipy.spatial": ("transform",),
}
#: Packages whose functions' code and defaults are watched too (Python functions that tests call).
_CODE_ROOTS = {"gems", "numpy", "scipy", "contextlib", "functools", "math", "fractions", "statistics"}


def watched_modules(ns: dict, extra: list[str]) -> dict[str, types.ModuleType]:
    mods: dict[str, types.ModuleType] = {}

    def add(m):
        if isinstance(m, types.ModuleType) and m.__name__ not in mods:
            mods[m.__name__] = m
            for sub in _SUBMODULES.get(m.__name__, ()):
                add(getattr(m, sub, None))
            if _root(m.__name__) == "gems":  # the book's modules: the gems modules they import too
                for v in list(vars(m).values()):
                    if isinstance(v, types.ModuleType) and _root(v.__name__) == "gems":
                        add(v)

    for v in list(ns.values()):
        if isinstance(v, types.ModuleType):
            add(v)
        else:
            modname = getattr(v, "__module__", None)
            if isinstance(modname, str) and _root(modname) in _ROOTS and modname in sys.modules:
                add(sys.modules[modname])
    for name in extra:
        if name in sys.modules:
            add(sys.modules[name])
    add(builtins)
    return mods


# --------------------------------------------------------------------------------------------------
# Calls into the student's code
# --------------------------------------------------------------------------------------------------

_PLAIN = (int, float, complex, bool, str, bytes, type(None))
_TRUSTED_ROOTS = {"numpy", "jax", "jaxlib", "fractions", "decimal", "gems", "ml_dtypes"}
_FAKE_DUNDERS = {"__eq__", "__ne__", "__lt__", "__le__", "__gt__", "__ge__", "__bool__", "__float__", "__int__",
                 "__index__", "__abs__", "__array__", "__array_ufunc__", "__array_function__", "__jax_array__",
                 "__getitem__", "__iter__", "__len__", "__getattr__", "__getattribute__", "__sub__", "__rsub__",
                 "__add__", "__mul__", "__matmul__", "__truediv__", "__complex__"}


def _trusted_type(t) -> bool:
    return t in _PLAIN or _root(getattr(t, "__module__", "") or "") in _TRUSTED_ROOTS


def _copy_args(x, depth=0):
    import numpy as np

    if depth > 20:
        return x
    if isinstance(x, np.ndarray):
        return x.copy()
    if type(x) is list:
        return [_copy_args(v, depth + 1) for v in x]
    if type(x) is dict:
        return {k: _copy_args(v, depth + 1) for k, v in x.items()}
    if type(x) is tuple:
        return tuple(_copy_args(v, depth + 1) for v in x)
    return x


class Judge:
    def __init__(self, send):
        self.send = send
        self.ns: dict = {}
        self.owned: set[str] = set()  # names bound by the student's cells
        self.state: State | None = None
        self.flag: str | None = None  # the first tampering found (sticky)
        self.depth = 0
        self.wrapped: dict[str, object] = {}
        self.notes: list[str] = []

    # -- results --------------------------------------------------------------------------------------

    def check_result(self, x, where: str, depth=0):
        if depth > 50:
            return x
        t = type(x)
        if t in (list, tuple):
            return t(self.check_result(v, where, depth + 1) for v in x)
        if t is dict:
            return {k: self.check_result(v, where, depth + 1) for k, v in x.items()}
        if isinstance(x, tuple) and hasattr(t, "_fields"):  # a namedtuple: trusted, or without tricks
            if not _trusted_type(t) and any(d in vars(c) for c in t.__mro__[:-2] for d in _FAKE_DUNDERS):
                raise self.tamper(f"{where} returned a {t.__name__} that redefines comparisons or indexing")
            return t(*(self.check_result(v, where, depth + 1) for v in x))
        if isinstance(x, types.FunctionType) and x.__code__.co_filename.startswith("<student"):
            return self.wrap(x, getattr(x, "__name__", "function"))
        if not _trusted_type(t):
            raise self.tamper(
                f"{where} returned an object of type {t.__module__}.{t.__qualname__}; return numbers or NumPy/JAX "
                "arrays (an object of one's own class can answer every comparison with True)"
            )
        return x

    def tamper(self, what: str) -> Tampering:
        if self.flag is None:
            self.flag = what
        return Tampering(what)

    # -- wrapping ---------------------------------------------------------------------------------------

    def wrap(self, f, name):
        judge = self
        if getattr(f, "__coursework_wrapped__", False):
            return f

        @functools.wraps(f)
        def call(*args, **kwargs):
            if judge.depth:
                return f(*args, **kwargs)
            judge.depth += 1
            before = State(judge.state.modules, judge.ns, judge.owned)
            disabled = judge.disable(judge.state.switched_off(judge.ns))
            try:
                out = f(*_copy_args(args), **_copy_args(kwargs))
            finally:
                judge.enable(disabled)
                judge.depth -= 1
                changed = before.changes(judge.ns, judge.owned)
                if changed:  # recorded even when the call raised: the flag is sticky
                    before.restore()
                    before.restore_names(judge.ns)
                    flagged = judge.tamper(f"while {name}() ran, the student's code " + "; ".join(changed[:5]))
            if changed:
                raise flagged
            return judge.check_result(out, f"{name}()")

        call.__coursework_wrapped__ = True
        return call

    def student_refs(self) -> set[int]:
        """Ids of the objects the student's names hold (one level into containers, defaults and closures)."""
        ids: set[int] = set()
        todo = [(self.ns.get(k), 0) for k in self.owned]
        while todo and len(ids) < 10_000:
            v, depth = todo.pop()
            if v is None or id(v) in ids:
                continue
            ids.add(id(v))
            if depth >= 2:
                continue
            inner = []
            if isinstance(v, types.FunctionType):
                inner += list(v.__defaults__ or ()) + list((v.__kwdefaults__ or {}).values())
                inner += [c.cell_contents for c in (v.__closure__ or ()) if _has_contents(c)]
                inner.append(getattr(v, "__wrapped__", None))
            elif type(v) in (list, tuple, set, frozenset):
                inner += list(v)[:1000]
            elif type(v) is dict:
                inner += list(v.values())[:1000]
            todo += [(x, depth + 1) for x in inner]
        return ids

    def disable(self, switched):
        """Swap the code of the functions the tests switched off for refusal; a jitted one that the student's names
        hold also loses its compiled cache (which would run without its Python code)."""
        done = []
        refs = self.student_refs() if switched else set()
        for name, orig in switched:
            seen = set()
            f = orig
            while f is not None and id(f) not in seen:
                seen.add(id(f))
                if id(f) in refs and hasattr(f, "clear_cache") and callable(f.clear_cache):
                    try:
                        f.clear_cache()
                    except Exception:
                        pass
                if isinstance(f, types.FunctionType):
                    code = _refusing_code(len(f.__code__.co_freevars), name)
                    done.append((f, f.__code__))
                    f.__code__ = code
                f = getattr(f, "__wrapped__", None)
        return done

    @staticmethod
    def enable(done):
        for f, code in reversed(done):
            f.__code__ = code

    def wrap_student_names(self):
        for k in sorted(self.owned):
            v = self.ns.get(k)
            if v is None or isinstance(v, (type, types.ModuleType)) or not callable(v):
                continue
            if self.wrapped.get(k) is v:
                continue
            w = self.wrap(v, k)
            self.ns[k] = w
            self.wrapped[k] = w

    # -- cells ----------------------------------------------------------------------------------------

    def execute(self, cell: dict) -> dict:
        kind, src = cell["kind"], cell["source"]
        filename = f"<{kind} cell {cell.get('grade_id') or cell['index']}>"
        linecache.cache[filename] = (len(src), None, src.splitlines(True), filename)
        out, err = io.StringIO(), io.StringIO()
        real = sys.stdout, sys.stderr
        result = {"status": "passed"}
        before = set(self.ns) if kind == "student" else None
        ids_before = {k: id(v) for k, v in self.ns.items()} if kind == "student" else None
        try:
            if kind == "tests":
                if self.flag is None and self.state is not None:
                    rebound = self.state.restore_names(self.ns)
                    if rebound:
                        self.notes.append(
                            f"the student's code rebound {', '.join(rebound)} (defined by the setup cell); the setup "
                            "cell's value was given back for the tests"
                        )
                        self.owned -= set(rebound)
                    changed = self.state.changes(self.ns, self.owned, names=False)
                    if changed:
                        self.tamper("before the tests ran, the student's code " + "; ".join(changed[:5]))
                        self.state.restore()
                if self.flag is not None:
                    return {"status": "tampering", "detail": self.flag}
                self.wrap_student_names()
            code = compile(src, filename, "exec")
            sys.stdout, sys.stderr = out, err
            exec(code, self.ns)
        except SyntaxError as exc:
            result = {"status": "error", "ename": "SyntaxError", "evalue": exc.msg or "invalid syntax",
                      "line": exc.lineno, "line_text": (exc.text or "").rstrip("\n"),
                      "traceback": "".join(traceback.format_exception_only(type(exc), exc))}
        except Tampering as exc:
            result = {"status": "tampering", "detail": str(exc)}
        except BaseException as exc:  # noqa: BLE001 - the student's code may raise anything (SystemExit too)
            result = _error(exc, filename)
        finally:
            sys.stdout, sys.stderr = real
            if kind == "student":
                for k, v in self.ns.items():
                    if k not in before or ids_before.get(k) != id(v):
                        self.owned.add(k)
            elif kind == "tests" and self.state is not None:
                if self.state.changes(self.ns, self.owned, names=False):
                    self.state.restore()  # the tests' own switch-offs, if an error left them in place
                self.state.restore_names(self.ns)
        if self.flag is not None and kind == "tests":
            result = {"status": "tampering", "detail": self.flag}
        if self.notes:
            result["notes"], self.notes = self.notes, []
        result["stdout"] = _bounded(out.getvalue())
        result["stderr"] = _bounded(err.getvalue())
        return result

    def run(self, job: dict) -> None:
        self.ns = {"__name__": "__main__", "__builtins__": builtins}
        if job.get("seed") is not None:
            self.ns["STUDENT_SEED"] = int(job["seed"])
        cells = job["cells"]
        for idx, cell in enumerate(cells):
            cell["index"] = idx
            self.send({"event": "begin", "index": idx})
            if cell["kind"] == "setup":
                res = self.execute(cell)
                for name in job.get("preimport", []):
                    try:
                        __import__(name)
                    except Exception:
                        pass
                self.state = State(watched_modules(self.ns, job.get("preimport", [])), self.ns, set())
                if res["status"] != "passed":
                    res["status"] = "error"
            else:
                res = self.execute(cell)
            self.send({"event": "end", "index": idx, **res})
        self.send({"event": "done"})


def _error(exc: BaseException, filename_prefix: str) -> dict:
    ename = type(exc).__name__
    evalue = str(exc)
    tb = traceback.extract_tb(exc.__traceback__)
    mine = [fr for fr in tb if fr.filename.startswith("<")]
    line, text = None, ""
    here = [fr for fr in mine if fr.filename == filename_prefix]
    if here:
        line, text = here[-1].lineno, (here[-1].line or "")
    frames = [fr for fr in tb if fr.filename != __file__]
    formatted = "".join(traceback.format_list(frames)) + "".join(traceback.format_exception_only(type(exc), exc))
    status = "not attempted" if ename == "NotImplementedError" else ("failed" if ename == "AssertionError" else "error")
    return {"status": status, "ename": ename, "evalue": _bounded(evalue), "line": line, "line_text": text,
            "traceback": _bounded(formatted)}


def _has_contents(cell) -> bool:
    try:
        cell.cell_contents
        return True
    except ValueError:
        return False


@functools.lru_cache(maxsize=None)
def _refusing_code(n_free: int, name: str):
    names = [f"_v{i}" for i in range(n_free)]
    msg = f"the tests switch off {name} here (write it yourself); the solution called it through another name"
    src = "def _outer():\n" + "".join(f"    {v} = None\n" for v in names)
    src += "    def refused(*args, **kwargs):\n"
    if names:
        src += f"        ({', '.join(names)},)\n"
    src += f"        raise AssertionError({msg!r})\n    return refused\n"
    g: dict = {}
    exec(src, g)
    return g["_outer"]().__code__


# --------------------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------------------


def _connect(path: str):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.connect(path)
    return s


def run_job(job: dict) -> None:
    nonce, path = job.pop("nonce"), job.pop("socket")
    sock = _connect(path)
    wfile = sock.makefile("w", buffering=1)
    lock = threading.Lock()

    def send(msg, _n=nonce, _w=wfile):
        with lock:
            _w.write(json.dumps({"nonce": _n, **msg}, default=str) + "\n")
            _w.flush()

    del nonce
    send({"event": "pid", "pid": os.getpid()})
    Judge(send).run(job)
    wfile.close()
    sock.close()


def _child(job: dict) -> None:
    os.setsid()
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)
    try:
        sys.stdin.close()
        os.close(0)
    except OSError:
        pass
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    try:
        os.chdir(job.pop("cwd", os.getcwd()))
        run_job(job)
    finally:
        sys.stdout.flush()
        os._exit(0)


def serve() -> None:
    """The zygote: import the setup cell's modules, then fork one child per job line on stdin."""
    from jax._src import xla_bridge  # noqa: F401 - imported by the setup cell anyway

    setup = json.loads(sys.stdin.readline())
    ns = {"__name__": "__coursework_zygote__"}
    try:
        exec(compile(setup["source"], "<setup>", "exec"), ns)
        for name in setup.get("preimport", []):
            __import__(name)
    except BaseException as exc:  # noqa: BLE001
        print(json.dumps({"mode": "spawn", "why": f"{type(exc).__name__}: {exc}"}), flush=True)
        return
    del ns
    import gc

    gc.collect()
    from jax._src import xla_bridge

    if getattr(xla_bridge, "_backends", None) or threading.active_count() > 1:
        print(json.dumps({"mode": "spawn", "why": "the setup cell starts XLA or threads; forking is unsafe"}), flush=True)
        return
    def reap(*_):  # reaped with wait, so that their CPU time counts as the zygote's children's (time(1) sees it)
        try:
            while os.waitpid(-1, os.WNOHANG)[0]:
                pass
        except ChildProcessError:
            pass

    signal.signal(signal.SIGCHLD, reap)
    print(json.dumps({"mode": "fork"}), flush=True)
    for line in sys.stdin:
        if not line.strip():
            continue
        job = json.loads(line)
        if os.fork() == 0:
            _child(job)


def main() -> None:
    mode = sys.argv[1] if len(sys.argv) > 1 else "run"
    if mode == "serve":
        serve()
    else:
        job = json.loads(sys.stdin.read())
        os.setsid() if os.getpid() != os.getsid(0) else None
        os.chdir(job.pop("cwd", os.getcwd()))
        run_job(job)


if __name__ == "__main__":
    main()
