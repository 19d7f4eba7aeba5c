"""Every exported file passes the Khronos glTF Validator with no errors, warnings or infos.

The validator is the npm package ``gltf-validator``, pinned in package.json
beside this file and installed by ``npm --prefix tests/app/interchange ci``
(``make test`` does it); ``validate_gltf.mjs`` runs it on a batch of files.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from app.document import Document, load
from app.interchange.gltf_export import build_gltf, export_gltf
from app.interchange.gltf_io import write_gltf

HERE = Path(__file__).resolve().parent
ASSETS = HERE.parents[2] / "assets"
SCRIPT = HERE / "validate_gltf.mjs"
INSTALL = "npm --prefix tests/app/interchange ci"


def run_validator(files: list[Path]) -> dict:
    node = shutil.which("node")
    if node is None:
        pytest.fail("node is not installed: the glTF Validator runs on Node.js (apt-get install "
                    f"nodejs npm), then install the validator with `{INSTALL}`")
    if not (HERE / "node_modules" / "gltf-validator").is_dir():
        pytest.fail(f"the Khronos glTF Validator is not installed: run `{INSTALL}`")
    proc = subprocess.run([node, str(SCRIPT), *map(str, files)], capture_output=True, text=True,
                          timeout=120)
    if proc.returncode not in (0, 1):
        pytest.fail(f"validate_gltf.mjs failed ({proc.returncode}): {proc.stderr.strip()}")
    return json.loads(proc.stdout)


def kitchen_sink() -> Document:
    """Every kind of channel and node the exporter writes, in one document."""
    from PIL import Image  # noqa: F401  (the textured mesh needs a PNG on disk)

    third = [{"frame": 1, "value": 0.0, "interpolation": "bezier", "handle_left_type": "free",
              "handle_right_type": "free", "handle_left": [0, 0], "handle_right": [4, 1]},
             {"frame": 10, "value": 2.0, "handle_left_type": "free", "handle_right_type": "free",
              "handle_left": [7, 2.5], "handle_right": [11, 2]}]
    linear = [{"frame": 1, "value": 0.0, "interpolation": "linear"},
              {"frame": 30, "value": 400.0, "interpolation": "linear"}]
    step = [{"frame": 1, "value": 1.0, "interpolation": "constant"},
            {"frame": 12, "value": 0.5, "interpolation": "constant"}]
    bounce = [{"frame": 1, "value": 0.0, "interpolation": "bounce"}, {"frame": 20, "value": 3.0}]
    return Document.from_dict({
        "format": "inbetween", "version": 1, "fps": 24, "frame_start": 1, "frame_end": 30,
        "objects": [
            {"name": "cubic", "kind": "circle"},
            {"name": "spin", "kind": "rectangle", "parent": "cubic"},
            {"name": "steps", "kind": "polygon", "points": [[0, 0], [1, 0], [0.5, 1]]},
            {"name": "squashed", "kind": "empty", "scale.x": 2.0},
            {"name": "stretchy", "kind": "circle", "parent": "squashed", "auto_stretch": 0.5},
            {"name": "rider", "kind": "empty", "follow_path": {"path": "p", "orient": True}},
            {"name": "tex", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
             "triangles": [[0, 1, 2]], "uvs": [[0, 0], [1, 0], [0, 1]], "texture": "t.png"},
        ],
        "paths": [{"name": "p", "kind": "catmull_rom", "points": [[0, 0], [2, 3], [5, 1]]}],
        "tracks": [
            {"target": "cubic/location.x", "keys": third},
            {"target": "spin/rotation", "keys": linear},
            {"target": "steps/scale.x", "keys": step},
            {"target": "squashed/squash", "keys": bounce},
            {"target": "stretchy/location.y", "keys": bounce},
            {"target": "rider/path_offset", "keys": [{"frame": 1, "value": 0},
                                                     {"frame": 30, "value": 1}]},
        ],
    })


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> list[Path]:
    from PIL import Image

    out = tmp_path_factory.mktemp("validate")
    Image.new("RGBA", (8, 8), (20, 200, 90, 128)).save(out / "t.png")
    files = []
    for name in ("ball", "lamp", "pendulum"):
        builder, _, _ = build_gltf(load(ASSETS / f"{name}.json"), base_dir=ASSETS)
        for suffix, separate in ((".glb", False), (".gltf", False), ("_bin.gltf", True)):
            path = out / f"{name}{suffix}"
            write_gltf(builder, path, separate_bin=separate)  # one asset, every container
            files.append(path)
    sink = kitchen_sink()
    for path in (out / "sink.glb", out / "sink.gltf"):
        export_gltf(sink, path, base_dir=out)
        files.append(path)
    export_gltf(load(ASSETS / "ball.json"), out / "ball_part.glb", frames=(20, 40))
    files.append(out / "ball_part.glb")
    return files


def test_exports_are_valid_gltf_with_no_issues(exported):
    report = run_validator(exported)
    problems = []
    for entry in report["files"]:
        if entry["errors"] or entry["warnings"] or entry["infos"] or entry["hints"]:
            shown = "; ".join(f"{m['severity']} {m['code']} at {m['pointer']}: {m['message']}"
                              for m in entry["messages"][:5])
            problems.append(f"{Path(entry['file']).name}: {entry['errors']} errors, "
                            f"{entry['warnings']} warnings, {entry['infos']} infos, "
                            f"{entry['hints']} hints: {shown}")
    assert not problems, "\n".join(problems)
    assert len(report["files"]) == len(exported)


def test_the_validator_does_catch_problems(exported, tmp_path):
    # A control: the same run must flag a file we broke on purpose.
    broken = json.loads(exported[1].read_text())
    broken["nodes"][0]["rotation"] = [0.0, 0.0, 0.6, 0.6]
    path = tmp_path / "broken.gltf"
    path.write_text(json.dumps(broken))
    report = run_validator([path])
    codes = {m["code"] for m in report["files"][0]["messages"]}
    assert "ROTATION_NON_UNIT" in codes
