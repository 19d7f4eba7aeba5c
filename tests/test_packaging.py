"""A plain, non-editable install carries the shaders, the demos and the schema."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_wheel_ships_its_data_and_runs_without_the_source_tree(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(tmp_path), str(ROOT)],
        check=True, capture_output=True, cwd=tmp_path,
    )
    (wheel,) = tmp_path.glob("inbetween_studio-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        for shader in (ROOT / "shaders").glob("*.glsl"):
            assert f"shaders/{shader.name}" in names
        for demo in (ROOT / "assets").glob("*.json"):
            assert f"assets/{demo.name}" in names
        assert "app/schema.json" in names
        assert any(n.endswith("entry_points.txt") for n in names)
        site = tmp_path / "site"
        zf.extractall(site)

    # run from the unpacked wheel only: the checkout must not be importable
    probe = (
        "import importlib.resources as r, json, app, spline\n"
        f"assert app.__file__.startswith({str(site)!r}), app.__file__\n"
        "assert r.files('shaders').joinpath('lines.glsl').read_text().strip()\n"
        "assert json.loads(r.files('app').joinpath('schema.json').read_text())\n"
        "from app.cli import main\n"
        "demo = str(r.files('assets').joinpath('ball.json'))\n"
        "raise SystemExit(main(['sample', demo, '--at', '1,12']))\n"
    )
    env = dict(os.environ, PYTHONPATH=str(site))
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    assert '"ball_rig/location.y"' in out.stdout
