"""Run-wide settings for pytest (unit tests and nbval alike), applied before anything imports JAX or VTK."""

import os
import pathlib

os.environ.setdefault("JAX_PLATFORMS", "cpu")
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
# One persistent JAX compilation cache for the test processes and the notebooks' kernels (they inherit the
# environment), kept in the build folder, never in the home directory.
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", str(pathlib.Path(__file__).parent / "_build" / "jax-cache"))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.05")

pytest_plugins = ["booktools.pytest_plugin"]

# The coursework fixtures are students' notebooks for the grader (some of them hostile), not pages of the book:
# nbval must not run them.
collect_ignore_glob = ["tests/coursework/fixtures/*.ipynb"]


def pytest_collection_modifyitems(config, items):
    """With ``pytest -n 2 --dist loadgroup`` (make test), a worker takes whole files, so that a file's JAX
    compilations are shared; the coursework tests share one session of grading, so they go to one worker. The
    browser tests are independent (each starts its own Chromium), so each is a group of its own."""
    import pytest

    for item in items:
        path = item.nodeid.split("::", 1)[0]
        if path.startswith("tests/coursework/"):
            group = "coursework"
        elif path.startswith("tests/browser/"):
            group = item.nodeid
        else:
            group = path
        item.add_marker(pytest.mark.xdist_group(group))
