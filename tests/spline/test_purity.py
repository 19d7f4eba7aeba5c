"""The spline engine is pure numpy: importing it pulls in no GL, windowing, UI or imaging."""

import json
import subprocess
import sys
from pathlib import Path

FORBIDDEN = ("moderngl", "glfw", "imgui_bundle", "imgui", "PIL")

PROBE = """
import importlib, json, pkgutil, sys
import spline
names = sorted(m.name for m in pkgutil.walk_packages(spline.__path__, "spline."))
for name in names:
    importlib.import_module(name)
forbidden = {forbidden!r}
loaded = sorted(m for m in sys.modules if m.split(".")[0] in forbidden)
print(json.dumps({{"modules": names, "loaded": loaded, "init": spline.__file__}}))
"""


def test_importing_every_spline_module_loads_no_gl_ui_or_imaging():
    # a fresh interpreter: this test session itself has moderngl loaded (conftest)
    root = Path(__file__).resolve().parents[2]  # run from the repository root
    out = subprocess.run(
        [sys.executable, "-c", PROBE.format(forbidden=FORBIDDEN)],
        capture_output=True,
        text=True,
        cwd=root,
        check=True,
    )
    report = json.loads(out.stdout)
    assert Path(report["init"]) == root / "spline" / "__init__.py"  # the real package
    for module in ("spline.bases", "spline.path", "spline.timing", "spline.presets"):
        assert module in report["modules"]
    assert report["loaded"] == []
