"""``inbetween export --lottie / --spine``: files, warnings, --strict, standard output."""

import json

import numpy as np

from app.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_lottie_and_spine_files_are_written_with_a_summary(tmp_path, capsys):
    lottie, spine = tmp_path / "ball.json", tmp_path / "ball.spine.json"
    status, out, err = run(capsys, "export", "assets/ball.json", "--lottie", str(lottie),
                           "--spine", str(spine))
    assert status == 0 and err == ""
    animation = json.loads(lottie.read_text())
    skeleton = json.loads(spine.read_text())
    assert animation["fr"] == 24 and len(animation["layers"]) >= 9
    assert skeleton["skeleton"]["spine"].startswith("4.2") and "animation" in skeleton["animations"]
    assert f"wrote {lottie}: {len(animation['layers'])} layers" in out
    assert f"wrote {spine}: {len(skeleton['bones'])} bones" in out


def test_what_lottie_cannot_hold_is_a_warning_line_or_with_strict_an_error(tmp_path, capsys):
    out_file = tmp_path / "lamp.json"
    status, out, err = run(capsys, "export", "assets/lamp.json", "--lottie", str(out_file))
    warnings = err.strip().splitlines()
    assert status == 0 and warnings and out_file.exists()
    assert all(line.startswith("inbetween: warning: assets/lamp.json: ") for line in warnings)
    assert f"{len(warnings)} warnings" in out
    strict = tmp_path / "strict.json"
    status, out, err = run(capsys, "export", "assets/lamp.json", "--lottie", str(strict),
                           "--strict")
    assert status == 2 and len(err.strip().splitlines()) == 1 and not strict.exists()
    assert err.startswith("inbetween: error: assets/lamp.json: ")


def test_spine_to_standard_output_is_strict_json_and_the_summary_goes_to_stderr(capsysbinary):
    status = main(["export", "assets/pendulum.json", "--spine", "-"])
    out, err = capsysbinary.readouterr()
    assert status == 0 and b"wrote standard output" in err
    assert json.loads(out, parse_constant=lambda name: 1 / 0)["skeleton"]["fps"] == 24


def test_two_outputs_on_standard_output_are_refused(capsys):
    status, out, err = run(capsys, "export", "assets/ball.json", "--lottie", "-", "--spine", "-")
    assert status == 2 and out == "" and "only one output" in err


def test_spine_with_textures_writes_the_atlas_and_page_beside_the_skeleton(tmp_path, capsys):
    from PIL import Image

    Image.fromarray(np.full((4, 4, 4), 200, dtype=np.uint8), "RGBA").save(tmp_path / "wood.png")
    doc = {"format": "inbetween", "version": 2, "objects": [
        {"name": "plank", "kind": "mesh", "texture": "wood.png",
         "vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]],
         "triangles": [[0, 1, 2], [0, 2, 3]]}]}
    source = tmp_path / "plank.json"
    source.write_text(json.dumps(doc))
    out = tmp_path / "out" / "plank.spine.json"
    out.parent.mkdir()
    status, printed, err = run(capsys, "export", str(source), "--spine", str(out))
    assert status == 0 and err == ""
    assert f"wrote {out} (and {out.with_suffix('.png')}, {out.with_suffix('.atlas')})" in printed
    atlas = (tmp_path / "out" / "plank.spine.atlas").read_text().splitlines()
    assert atlas[0] == "plank.spine.png" and "wood" in atlas
    assert Image.open(tmp_path / "out" / "plank.spine.png").size == (8, 8)  # 4 + 2·2 padding
    skeleton = json.loads(out.read_text())
    assert skeleton["skins"][0]["attachments"]["plank"]["plank"]["path"] == "wood"
    # on standard output there is no place for the atlas: a warning names the region
    status = main(["export", str(source), "--spine", "-"])
    assert status == 0 and "pack it as region 'wood'" in capsys.readouterr().err
