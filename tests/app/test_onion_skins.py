"""Onion skins from Document.onion: where the ghosts are (frames / keyframes mode), how
strong (opacity, fall-off), the renderer's pixels, and the `inbetween render` flags."""

from __future__ import annotations

import numpy as np
import pytest

from app.document import Document, OnionSettings, save
from app.render import Camera, Renderer
from app.render.onion import ghosts

BG = np.array([0.0, 0.0, 0.0])


def doc_dict() -> dict:
    # A white ball moving along x by 1 unit a frame, keys at frames 1, 4, 11, 20.
    return {
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 20,
        "background": [0, 0, 0], "camera": {"center": [0, 0], "height": 10},
        "objects": [{"name": "ball", "kind": "circle", "radius": 0.3, "color": [1, 1, 1]}],
        "tracks": [{"target": "ball/location.x", "keys": [
            {"frame": f, "value": f - 10.0, "interpolation": "linear"} for f in (1, 4, 11, 20)]}],
    }


def settings(**kw) -> OnionSettings:
    return OnionSettings(**kw)


def test_frames_mode_every_step_within_the_range():
    g = ghosts(settings(before=3, after=2, step=4, falloff=True, opacity=0.6), 10, 1, 20)
    frames = sorted(x.frame for x in g)
    assert frames == [2.0, 6.0, 14.0, 18.0]  # 10 - 12 = -2 is before frame_start
    alpha = {x.frame: x.alpha for x in g}
    assert alpha[6.0] == pytest.approx(0.6) and alpha[2.0] == pytest.approx(0.6 / 2)
    assert alpha[14.0] == pytest.approx(0.6) and alpha[18.0] == pytest.approx(0.3)
    assert [x.order for x in g] == sorted((x.order for x in g), reverse=True)  # far first


def test_keyframes_mode_uses_the_neighbouring_keys_and_no_falloff():
    s = settings(before=2, after=5, mode="keyframes", falloff=False, opacity=0.4,
                 before_color=(1, 0, 0), after_color=(0, 0, 1))
    g = ghosts(s, 11, 1, 20, key_frames=[1, 4, 11, 20, 4])
    assert sorted((x.frame, x.color) for x in g) == [(1.0, (1.0, 0.0, 0.0)),
                                                    (4.0, (1.0, 0.0, 0.0)),
                                                    (20.0, (0.0, 0.0, 1.0))]
    assert {x.alpha for x in g} == {0.4}


def pixel(rgb, x_world, size=(400, 100)):
    cam = Camera(center=(0.0, 0.0), height=10.0, size=size)
    px, py = cam.world_to_pixel(np.array([x_world, 0.0]))
    return rgb[int(round(py)), int(round(px))].astype(float) / 255


def render_frame(gl_ctx, doc, frame, overlays=("onion",), size=(400, 100)):
    from image_compare import read_rgb

    fb = gl_ctx.simple_framebuffer(size)
    r = Renderer(gl_ctx, doc)
    try:
        r.render(frame, fb, size, set(overlays))
        return read_rgb(fb, size)
    finally:
        r.release()
        fb.release()


def test_the_renderer_draws_ghosts_where_and_as_the_settings_say(gl_ctx):
    doc = Document.from_dict(doc_dict(), "<onion>")
    doc.onion = settings(before=2, after=1, step=3, before_color=(1.0, 0.0, 0.0),
                         after_color=(0.0, 0.0, 1.0), opacity=0.8, falloff=True)
    rgb = render_frame(gl_ctx, doc, 10)
    now, near, far, after = (pixel(rgb, x) for x in (0.0, -3.0, -6.0, 3.0))
    assert now == pytest.approx([1, 1, 1], abs=0.02)  # the ball itself
    assert near[0] > near[2] + 0.3 and after[2] > after[0] + 0.3  # before red, after blue
    assert near.sum() > far.sum() + 0.2  # the second ghost is fainter (opacity / 2)
    assert pixel(rgb, -9.0) == pytest.approx(BG, abs=0.02)  # no third ghost
    plain = render_frame(gl_ctx, doc, 10, overlays=())
    assert pixel(plain, -3.0) == pytest.approx(BG, abs=0.02)


def test_render_command_flags_override_the_document(tmp_path, gl_ctx):
    from PIL import Image

    from app.cli import main

    path = tmp_path / "shot.json"
    save(Document.from_dict(doc_dict(), "<onion>"), path)
    out = tmp_path / "frames"
    code = main(["render", str(path), "--out", str(out), "--frames", "11-11", "--size",
                 "400x100", "--overlays", "onion", "--onion-mode", "keyframes",
                 "--onion-before", "1", "--onion-after", "0", "--onion-before-color",
                 "0,1,0", "--no-onion-falloff", "--onion-opacity", "1"])
    assert code == 0
    rgb = np.asarray(Image.open(out / "frame_0011.png").convert("RGB"))
    ghost = pixel(rgb, 4 - 10.0)  # the previous key is at frame 4
    assert ghost[1] > ghost[0] + 0.3 and ghost[1] > ghost[2] + 0.3
    assert pixel(rgb, 10 - 10.0) == pytest.approx(BG, abs=0.02)  # frames mode would be here
    assert pixel(rgb, 20 - 10.0) == pytest.approx(BG, abs=0.02)  # no ghost after


@pytest.mark.parametrize("flag,value", [("--onion-before", "51"), ("--onion-step", "0"),
                                        ("--onion-opacity", "1.5"),
                                        ("--onion-after-color", "1,0")])
def test_bad_onion_flags_are_one_line(tmp_path, capsys, flag, value):
    from app.cli import main

    path = tmp_path / "shot.json"
    save(Document.from_dict(doc_dict(), "<onion>"), path)
    code = main(["render", str(path), "--out", str(tmp_path / "o"), flag, value])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and flag in err[0] and err[0].startswith("inbetween: error:")
    assert not (tmp_path / "o").exists()


def test_keyframes_mode_ghosts_each_object_at_its_own_keys(gl_ctx):
    data = doc_dict()
    data["objects"].append({"name": "box", "kind": "rectangle", "width": 0.6, "height": 0.6,
                            "location.y": 3.0, "color": [1, 1, 1]})
    data["tracks"].append({"target": "box/location.x", "keys": [
        {"frame": f, "value": f - 10.0, "interpolation": "linear"} for f in (1, 7, 20)]})
    data["camera"]["height"] = 10
    doc = Document.from_dict(data, "<two>")
    doc.onion = settings(before=1, after=0, mode="keyframes", before_color=(1.0, 0.0, 0.0),
                         opacity=1.0, falloff=False)
    rgb = render_frame(gl_ctx, doc, 10, size=(400, 160))

    def at(x, y):
        cam = Camera(center=(0.0, 0.0), height=10.0, size=(400, 160))
        px, py = cam.world_to_pixel(np.array([x, y]))
        return rgb[int(round(py)), int(round(px))].astype(float) / 255

    assert at(4 - 10.0, 0.0)[0] > 0.3  # the ball's previous key is frame 4
    assert at(7 - 10.0, 3.0)[0] > 0.3  # the box's is frame 7
    assert at(7 - 10.0, 0.0) == pytest.approx(BG, abs=0.02)  # not the box's key for the ball
    assert at(4 - 10.0, 3.0) == pytest.approx(BG, abs=0.02)
