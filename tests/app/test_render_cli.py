"""``inbetween render`` end to end on a small document."""

import json
from pathlib import Path

import moderngl
import pytest
from PIL import Image

from app.cli import main
from app.gl import context
from app.gl.context import GLUnavailable, create_headless_context, make_current

DOC = {
    "format": "inbetween", "version": 1, "fps": 12, "frame_start": 1, "frame_end": 16,
    "background": [0.1, 0.1, 0.12],
    "objects": [
        {"name": "ball", "kind": "circle", "radius": 0.8, "color": [0.95, 0.45, 0.3]},
        {"name": "box", "kind": "rectangle", "width": 2, "height": 1, "location.y": -3,
         "color": [0.3, 0.6, 0.9]},
    ],
    "tracks": [{"target": "ball/location.x",
                "keys": [{"frame": 1, "value": -5.0}, {"frame": 16, "value": 5.0}]}],
}


@pytest.fixture(autouse=True)
def _shared_context_back(gl_ctx):
    """The command makes and releases its own context, which stays current (released):
    make the session's shared context current again for the tests that follow."""
    yield
    make_current(gl_ctx)


@pytest.fixture
def doc_file(tmp_path):
    path = tmp_path / "shot.json"
    path.write_text(json.dumps(DOC))
    return path


def run(*argv) -> int:
    return main(["render", *map(str, argv)])


def test_writes_numbered_frames_and_a_looping_gif(doc_file, tmp_path, capsys):
    out = tmp_path / "frames"
    gif = tmp_path / "anim" / "shot.gif"
    status = run(doc_file, "--out", out, "--frames", "12-14", "--size", "96x54", "--gif", gif,
                 "--overlays", "ticks,paths")
    assert status == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "frame_0012.png", "frame_0013.png", "frame_0014.png"]
    with Image.open(out / "frame_0012.png") as frame:
        assert frame.size == (96, 54) and frame.mode == "RGB"
    with Image.open(gif) as animation:
        assert animation.n_frames == 3
        assert animation.info["loop"] == 0
        assert animation.info["duration"] == pytest.approx(1000 / 12, abs=10)
    assert "3/3 frames" in capsys.readouterr().err  # the progress line


def test_frames_move_between_renders(doc_file, tmp_path):
    run(doc_file, "--out", tmp_path, "--frames", "1-16", "--size", "64x36")
    first = Image.open(tmp_path / "frame_0001.png").tobytes()
    last = Image.open(tmp_path / "frame_0016.png").tobytes()
    assert first != last


def test_default_range_is_the_documents(doc_file, tmp_path):
    assert run(doc_file, "--out", tmp_path, "--size", "32x18") == 0
    names = sorted(p.name for p in tmp_path.glob("frame_*.png"))
    assert names[0] == "frame_0001.png" and names[-1] == "frame_0016.png" and len(names) == 16


def test_output_is_deterministic(doc_file, tmp_path):
    for name in ("a", "b"):
        assert run(doc_file, "--out", tmp_path / name, "--frames", "3-5", "--size", "80x45",
                   "--gif", tmp_path / f"{name}.gif", "--overlays", "onion,ticks,grid") == 0
    for frame in ("frame_0003.png", "frame_0004.png", "frame_0005.png"):
        assert (tmp_path / "a" / frame).read_bytes() == (tmp_path / "b" / frame).read_bytes()
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()


def test_no_gl_context_is_a_clear_error(doc_file, tmp_path, monkeypatch, capsys):
    def unavailable():
        raise GLUnavailable("cannot create a headless OpenGL 3.3 context on EGL (test)")

    monkeypatch.setattr(context, "create_headless_context", unavailable)
    assert run(doc_file, "--out", tmp_path) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["inbetween: error: cannot create a headless OpenGL 3.3 context on EGL (test)"]


def test_context_failure_becomes_gl_unavailable(monkeypatch):
    def broken(**kwargs):
        raise moderngl.Error("eglInitialize failed")

    monkeypatch.setattr(moderngl, "create_standalone_context", broken)
    with pytest.raises(GLUnavailable, match="EGL.*eglInitialize failed"):
        create_headless_context()


def test_mp4_without_the_video_extra_says_how_to_get_it(doc_file, tmp_path, monkeypatch, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # makes the import fail
    assert run(doc_file, "--out", tmp_path / "f", "--mp4", tmp_path / "a.mp4") == 2
    assert "inbetween-studio[video]" in capsys.readouterr().err
    assert not (tmp_path / "f").exists()  # refused before rendering anything


def test_bad_document_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**DOC, "fps": -3}))
    assert run(bad, "--out", tmp_path / "f") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("inbetween: error: ") and "fps" in err[0]


def test_missing_texture_is_one_line_exit_2(tmp_path, capsys):
    mesh = {"name": "card", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
            "triangles": [[0, 1, 2]], "uvs": [[0, 0], [1, 0], [0, 1]], "texture": "gone.png"}
    path = tmp_path / "tex.json"
    path.write_text(json.dumps({**DOC, "objects": [mesh], "tracks": []}))
    assert run(path, "--out", tmp_path / "f", "--size", "16x16") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'gone.png' not found" in err[0]


def test_nothing_to_write_and_bad_options(doc_file, capsys):
    assert run(doc_file) == 2
    assert "nothing to write" in capsys.readouterr().err
    assert run(doc_file, "--out", "x", "--overlays", "sparkles") == 2
    assert "unknown overlay sparkles" in capsys.readouterr().err


def test_mp4_gets_every_frame_top_row_first(doc_file, tmp_path, monkeypatch):
    import sys
    import types

    calls, sent = {}, []

    def write_frames(path, size, **options):  # the imageio-ffmpeg generator protocol
        calls.update(path=path, size=size, **options)
        try:
            while True:
                data = yield
                if data is not None:
                    sent.append(data)
        except GeneratorExit:
            calls["closed"] = True
            Path(path).write_bytes(b"MP4" + b"".join(sent))  # what ffmpeg would have written

    fake = types.ModuleType("imageio_ffmpeg")
    fake.write_frames = write_frames
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", fake)
    movie = tmp_path / "shot.mp4"
    assert run(doc_file, "--out", tmp_path / "f", "--frames", "2-4", "--size", "48x30",
               "--mp4", movie) == 0
    # ffmpeg writes beside the movie, which is renamed into place once complete
    assert Path(calls["path"]).parent == tmp_path and calls["path"] != str(movie)
    assert calls["size"] == (48, 30) and calls["fps"] == 12
    assert calls["output_params"][:2] == ["-f", "mp4"]  # the temporary name has no .mp4
    assert calls["closed"]
    assert movie.read_bytes() == b"MP4" + b"".join(sent)
    assert not list(tmp_path.glob(".shot.mp4.*"))  # no temporary file left
    assert len(sent) == 3
    for frame, data in zip((2, 3, 4), sent, strict=True):
        with Image.open(tmp_path / "f" / f"frame_{frame:04d}.png") as png:
            assert data == png.tobytes()  # same pixels, same (top-down) row order


def test_render_frames_raises_what_the_command_prints(doc_file, tmp_path, gl_ctx, capsys):
    """app.render.frames is shared by `inbetween render` and the editor's Render window:
    it raises RenderFailed (one line), the command prints it as its error."""
    import io

    from app.document import load
    from app.render.frames import RenderFailed, render_frames

    out = tmp_path / "frames"
    out.mkdir()
    (out / "frame_0002.png").symlink_to(tmp_path / "victim.png")
    with pytest.raises(RenderFailed) as failed:
        render_frames(gl_ctx, load(doc_file), tmp_path, range(1, 4), (16, 16), (), out=out)
    message = str(failed.value)
    assert "frame_0002.png" in message and "symbolic link" in message
    assert sorted(p.name for p in out.iterdir()) == ["frame_0002.png"]   # nothing drawn
    assert not (tmp_path / "victim.png").exists()
    make_current(gl_ctx)
    assert run(doc_file, "--out", out, "--frames", "1-3", "--size", "16x16") == 2
    assert capsys.readouterr().err == f"inbetween: error: {message}\n"
    # Done, it returns nothing (no exit status to mistake for a success flag).
    (tmp_path / "ok").mkdir()
    done = render_frames(gl_ctx, load(doc_file), tmp_path, range(1, 3), (16, 16), (),
                         out=tmp_path / "ok", progress_stream=io.StringIO())
    assert done is None and sorted(p.name for p in (tmp_path / "ok").iterdir()) == [
        "frame_0001.png", "frame_0002.png"]


def test_a_bug_while_rendering_keeps_its_type(doc_file, tmp_path, gl_ctx, monkeypatch):
    """Only the input's and the machine's failures become RenderFailed; a bug keeps its
    traceback for whoever fixes it."""
    from app.document import load
    from app.render.frames import RenderFailed, render_frames
    from app.render.renderer import Renderer

    def broken(self, *args, **kwargs):
        raise KeyError("a bug")

    monkeypatch.setattr(Renderer, "render", broken)
    with pytest.raises(KeyError) as raised:
        render_frames(gl_ctx, load(doc_file), tmp_path, range(1, 2), (16, 16), (),
                      out=tmp_path / "f")
    assert not isinstance(raised.value, RenderFailed)


def ball_and_box_pixels(png: Path) -> tuple[int, int]:
    """How many pixels have the ball's and the box's colours (DOC's, in 8 bits)."""
    import numpy as np

    with Image.open(png) as image:
        rgb = np.asarray(image.convert("RGB"), dtype=np.int16)
    counts = []
    for obj in DOC["objects"]:
        want = np.round(np.array(obj["color"]) * 255)
        counts.append(int((np.abs(rgb - want).max(axis=-1) <= 2).sum()))
    return counts[0], counts[1]


def test_render_frames_draws_on_its_own_context_after_another_was_released(doc_file, tmp_path):
    """EGL keeps a context that is released while current as the current one (its end
    waits until another is made current), so GL calls made for any other context go to
    that dead one. render_frames makes the context it is given current: its frames, and the
    programs cached for that context, are made in that context whatever ran before."""
    from app.document import load
    from app.render.frames import render_frames

    mine = create_headless_context()
    try:
        for attempt in ("empty_program_cache", "filled_program_cache"):
            create_headless_context().release()  # what `inbetween render` does in-process
            out = tmp_path / attempt
            out.mkdir()
            render_frames(mine, load(doc_file), tmp_path, range(1, 2), (64, 48), (), out=out)
            ball, box = ball_and_box_pixels(out / "frame_0001.png")
            assert ball > 10 and box > 10, attempt
    finally:
        mine.release()


def test_a_resumable_render_after_a_plain_one_in_the_same_process(doc_file, tmp_path):
    """`--resume` keeps one context per thread for its chunks (app.render.farm); a plain
    render in between (its own context, released) must not leave later chunks drawing
    into the released context. (The plain render draws other overlays, so its programs
    do not happen to have the names of the kept context's.)"""
    frames = ("--frames", "1-2", "--size", "48x36")
    assert run(doc_file, "--out", tmp_path / "first", *frames, "--resume") == 0
    assert run(doc_file, "--out", tmp_path / "plain", *frames, "--overlays", "grid,bones") == 0
    assert run(doc_file, "--out", tmp_path / "again", *frames, "--resume") == 0
    for name in ("frame_0001.png", "frame_0002.png"):
        assert min(ball_and_box_pixels(tmp_path / "first" / name)) > 10
        with Image.open(tmp_path / "first" / name) as first, \
                Image.open(tmp_path / "again" / name) as again:
            assert again.tobytes() == first.tobytes(), name
