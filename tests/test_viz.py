"""Headless 3-D rendering is set up in one place (gems.viz) and is silent and non-blank."""

import os
import subprocess
import sys

SCRIPT = r"""
from gems.viz import pyvista as pv
p = pv.Plotter(off_screen=True, window_size=(160, 120))
p.add_mesh(pv.Sphere(), color="tomato")
img = p.screenshot(return_img=True)
p.close()
print(img.shape, int(img.std() > 5))
"""


def test_pyvista_renders_headless_and_silently():
    env = {k: v for k, v in os.environ.items() if k not in {"DISPLAY", "WAYLAND_DISPLAY", "VTK_DEFAULT_OPENGL_WINDOW"}}
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(120, 160, 3) 1"
    assert out.stderr == "", f"VTK wrote to stderr (this would break nbval): {out.stderr[:300]}"
