"""``.lottie`` output: a dotLottie zip (manifest, animations/NAME.json, images/), played.

The archive is opened with :mod:`zipfile` (not with the exporter's code), its
animation played by rlottie from the unpacked folder, images read from the
files the archive holds, and compared with the same animation as plain JSON
with the images embedded.
"""

from __future__ import annotations

import base64
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from test_lottie import _textured, demo

from app.cli import main
from app.interchange.lottie import build_lottie, export_lottie


def _open(path: Path) -> tuple[dict, dict, dict[str, bytes]]:
    with zipfile.ZipFile(path) as archive:
        assert archive.testzip() is None
        names = archive.namelist()
        files = {n: archive.read(n) for n in names}
    manifest = json.loads(files.pop("manifest.json"))
    (ident,) = [a["id"] for a in manifest["animations"]]
    animation = json.loads(files.pop(f"animations/{ident}.json"))
    return manifest, animation, files


def test_a_dotlottie_holds_the_animation_and_its_images_as_files(tmp_path):
    doc, _ = _textured(tmp_path, [[0, 0], [1, 0], [1, 1], [0, 1]],
                       [[-2, -1], [2, -1], [2, 1], [-2, 1]])
    out = tmp_path / "my sprite.lottie"
    result = export_lottie(doc, out, base_dir=tmp_path)
    manifest, animation, files = _open(out)
    assert manifest["version"] == "1.0" and manifest["activeAnimationId"] == "my_sprite"
    (asset,) = animation["assets"]
    embedded = next(a for a in result.animation["assets"] if a["id"] == asset["id"])
    # the image moved out of the JSON into images/, byte for byte
    assert (asset["e"], asset["u"], asset["p"]) == (0, "/images/", f"{asset['id']}.png")
    assert files == {f"images/{asset['p']}": base64.b64decode(embedded["p"].split(",")[1])}
    # and nothing else changed
    assert {**animation, "assets": []} == {**result.animation, "assets": []}


def test_rlottie_plays_the_unpacked_archive_as_the_embedded_json(tmp_path):
    import rlottie_python as rlottie

    doc, _ = _textured(tmp_path, [[0, 0], [0.5, 0], [0.5, 0.5], [0, 0.5]],
                       [[-2, -1], [2, -1], [2, 1], [-2, 1]])
    size = (256, 144)
    out = tmp_path / "sprite.lottie"
    export_lottie(doc, out, base_dir=tmp_path, size=size)
    unpacked = tmp_path / "unpacked"
    with zipfile.ZipFile(out) as archive:
        archive.extractall(unpacked)
    text = (unpacked / "animations" / "sprite.json").read_text()
    played = rlottie.LottieAnimation.from_data(text, resource_path=str(unpacked))
    image = np.asarray(played.render_pillow_frame(frame_num=0, width=size[0], height=size[1]))
    embedded = json.dumps(build_lottie(doc, base_dir=tmp_path, size=size).animation)
    reference = np.asarray(rlottie.LottieAnimation.from_data(embedded).render_pillow_frame(
        frame_num=0, width=size[0], height=size[1]))
    assert reference[..., 3].sum() > 1000 * 255  # the image is drawn at all
    assert np.array_equal(image, reference)


def test_the_archive_is_reproducible_and_written_atomically(tmp_path):
    doc = demo("ball")
    (tmp_path / "again").mkdir()
    first, second = tmp_path / "ball.lottie", tmp_path / "again" / "ball.lottie"
    export_lottie(doc, first)
    export_lottie(doc, second)
    assert first.read_bytes() != b"" and first.read_bytes() == second.read_bytes()
    _, animation, files = _open(first)
    assert files == {} and animation == build_lottie(doc).animation
    # a destination that is a symbolic link is refused, nothing written through it
    link = tmp_path / "link.lottie"
    link.symlink_to(tmp_path / "elsewhere.lottie")
    with pytest.raises(OSError):
        export_lottie(doc, link)
    assert not (tmp_path / "elsewhere.lottie").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_the_command_line_writes_a_dotlottie(tmp_path, capsys):
    out = tmp_path / "pendulum.lottie"
    assert main(["export", "assets/pendulum.json", "--lottie", str(out)]) == 0
    assert f"wrote {out}:" in capsys.readouterr().out
    manifest, animation, _ = _open(out)
    assert manifest["animations"][0]["id"] == "pendulum" and animation["fr"] == 24
