"""Figure set-up shared by every chapter: headless pyvista and a quiet matplotlib.

pyvista (VTK) must be told how to open an OpenGL context *before* VTK is first imported. On a
machine with no display (CI, a server, a container) the only working choice here is EGL; without
the hint VTK first tries X11, fails, and prints a timestamped warning that would change the stored
outputs nbval compares. On a desktop with a display nothing is forced.

Use it as the first import of any notebook that draws in 3-D::

    from gems.viz import pyvista as pv   # configured; static PNG output in notebooks
"""

from __future__ import annotations

import os
import sys

__all__ = ["headless", "configure_pyvista", "pyvista"]


def headless() -> bool:
    """True on Linux with neither an X11 nor a Wayland display."""
    return sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def configure_pyvista():
    """Import pyvista configured for off-screen rendering with static images; return the module.

    Raises ``RuntimeError`` if VTK was already imported without the headless hint, since the
    window class can no longer be changed then.
    """
    if headless():
        if "vtkmodules" in sys.modules and os.environ.get("VTK_DEFAULT_OPENGL_WINDOW") != "vtkEGLRenderWindow":
            raise RuntimeError("VTK was imported before gems.viz; import gems.viz first to render headless")
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
        os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
    import pyvista as pv

    pv.OFF_SCREEN = pv.OFF_SCREEN or headless()
    try:
        pv.set_jupyter_backend("static")
    except Exception:  # pragma: no cover - no IPython/trame: plotting still works off-screen
        pass
    pv.global_theme.window_size = [640, 480]
    pv.global_theme.anti_aliasing = "ssaa"
    pv.global_theme.font.size = 14
    return pv



def __getattr__(name):  # lazy: importing gems.viz does not load VTK until `pyvista` is asked for
    if name == "pyvista":
        global pyvista
        pyvista = configure_pyvista()
        return pyvista
    raise AttributeError(name)
