"""The editor never dies with unsaved work.

An exception anywhere in a frame costs that part of the UI one frame: the
document goes to the recovery file first, the error is shown in a modal, and
the frame loop goes on. Saves and recoveries that fail are messages, never
crashes; hostile command-line arguments are one line and exit status 2.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from PIL import Image

from app.editor import edits, outliner
from app.editor.app import EditorApp
from app.editor.settings import EditorConfig


def _dirty(ui) -> None:
    """An unsaved edit, so there is work to lose."""
    edits.rename_object(ui.state, "box", "crate")
    assert ui.state.dirty


def _recovery(ui):
    return ui.app.autosave.path


def _titles(ui) -> list[str]:
    return [d.title for d in ui.app.dialogs.queue]


def _dismiss_all(ui, limit: int = 12) -> list[str]:
    """Press Enter on every queued modal; returns their titles."""
    seen = []
    while ui.app.dialogs.modal_open and len(seen) < limit:
        seen.append(ui.app.dialogs.current.title)
        ui.key("enter")
    assert not ui.app.dialogs.modal_open, seen
    return seen


# -- an exception inside a frame ------------------------------------------------------------


def test_a_panel_that_raises_once_keeps_the_work_and_the_editor(open_editor, scene_file,
                                                                monkeypatch, capsys):
    ui = open_editor(scene_file)
    ui.app.raise_errors = False
    _dirty(ui)
    rec = _recovery(ui)
    assert not rec.exists()                       # autosave is not due (interval 1e9 s)
    real, calls = outliner.draw, []

    def fails_once(state):
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("injected outliner bug")
        real(state)

    monkeypatch.setattr(outliner, "draw", fails_once)
    ui.frames(3)
    assert len(calls) == 3                         # the loop went on after the failure
    # The work is on disk, byte for byte what a save would have written...
    assert rec.read_text(encoding="utf-8") == ui.state.text()
    assert "crate" in [o["name"] for o in json.loads(rec.read_text())["objects"]]
    # ...and the user is told, in a modal that names the error and the recovery file.
    assert _titles(ui) == ["Internal error"]
    text = ui.app.dialogs.current.text
    assert "Outliner failed: RuntimeError: injected outliner bug" in text
    assert str(rec) in text
    assert "injected outliner bug" in capsys.readouterr().err   # the traceback, once
    ui.click("button:OK")
    assert not ui.app.dialogs.modal_open
    ui.click("outliner:object:crate")             # the panel works again
    assert ui.state.selection.objects == {"crate"}


def test_a_failure_every_frame_is_reported_once(open_editor, scene_file, monkeypatch, capsys):
    ui = open_editor(scene_file)
    ui.app.raise_errors = False

    def always(state):
        raise ValueError("outliner broken for good")

    monkeypatch.setattr(outliner, "draw", always)
    ui.frames(20)
    assert _titles(ui) == ["Internal error"]
    assert "Nothing unsaved was lost." in ui.app.dialogs.current.text   # clean document
    assert not _recovery(ui).exists()
    assert capsys.readouterr().err.count("ValueError: outliner broken for good") == 1
    # The rest of the editor still draws and answers.
    assert "panel:Properties" in ui.state.ui_rects


def test_a_failure_outside_the_panels_is_contained_too(open_editor, scene_file, monkeypatch):
    """The UI renderer fails for one frame (after ImGui's frame has ended)."""
    ui = open_editor(scene_file)
    ui.app.raise_errors = False
    _dirty(ui)
    real, calls = ui.app.renderer.render, []

    def render(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise MemoryError("out of GPU memory (test)")
        return real(*args, **kwargs)

    monkeypatch.setattr(ui.app.renderer, "render", render)
    ui.frames(3)
    assert len(calls) == 3
    assert _recovery(ui).read_text() == ui.state.text()
    assert _titles(ui) == ["Internal error"]
    assert "MemoryError: out of GPU memory (test)" in ui.app.dialogs.current.text


def test_a_failure_while_playing_stops_playback(open_editor, scene_file, monkeypatch):
    ui = open_editor(scene_file)
    ui.app.raise_errors = False
    ui.state.playing = True

    def broken(dt):
        raise ZeroDivisionError("fps went to zero")

    monkeypatch.setattr(ui.state, "advance_playback", broken)
    ui.frames(1)
    assert not ui.state.playing
    monkeypatch.undo()
    ui.frames(2)                                  # the next frames draw the report
    assert _titles(ui) == ["Internal error"]
    assert "ZeroDivisionError: fps went to zero" in ui.app.dialogs.current.text


def test_a_dialog_that_raises_is_closed_not_shown_every_frame(open_editor, scene_file):
    from app.editor.dialogs import Dialog

    class Broken(Dialog):
        title = "Broken"

        def draw(self, dialogs):
            raise KeyError("no such field")

    ui = open_editor(scene_file)
    ui.app.raise_errors = False
    ui.app.dialogs.push(Broken())
    ui.frames(3)
    assert _titles(ui) == ["Internal error"]      # the broken one is gone: no lock-up
    assert "The Broken dialog failed: KeyError" in ui.app.dialogs.current.text


# -- a document that cannot be saved normally ---------------------------------------------


def _lone_surrogate_name(ui) -> str:
    """Rename an object to a name with a lone surrogate, in place: validation (which
    may refuse such a name) is bypassed, as a bug elsewhere could."""
    name = "b\ud800x"
    ui.state.doc.object("box").name = name
    ui.state.touch(geometry=True)
    return name


def test_a_lone_surrogate_name_is_autosaved_and_ctrl_s_is_a_message(open_editor, scene_file):
    ui = open_editor(scene_file, autosave_seconds=0.05)
    ui.app.raise_errors = False   # panels cannot draw such a name: contained, reported
    name = _lone_surrogate_name(ui)
    before = scene_file.read_bytes()
    ui.frames(6)                                  # autosave is due after 3 frames
    rec = _recovery(ui)
    saved = json.loads(rec.read_bytes().decode("ascii", errors="strict"))
    assert name in [o["name"] for o in saved["objects"]]   # the escape reads back exactly
    seen = _dismiss_all(ui)                       # reports of the panels that failed
    assert set(seen) <= {"Internal error"}
    ui.key("s", mods=("ctrl",))
    ui.frames(1)
    assert _titles(ui) == ["Cannot save"]
    assert str(scene_file) in ui.app.dialogs.current.text
    assert scene_file.read_bytes() == before      # nothing half-written over the file
    assert ui.state.dirty
    assert any("Cannot save scene.json" in m for m in ui.state.messages)
    ui.key("enter")
    ui.frames(3)                                  # still alive, still drawing
    assert "panel:Viewport" in ui.state.ui_rects
    assert name in [o["name"] for o in json.loads(rec.read_text())["objects"]]


def test_a_document_the_saver_refuses_still_reaches_the_recovery_file(open_editor, scene_file):
    """When the canonical writer refuses the document (it checks before writing), the
    recovery file gets it as plain JSON: the work survives, to be repaired by hand."""
    ui = open_editor(scene_file)
    ui.state.doc.object("box").props["location.x"] = float("nan")
    ui.state.touch(geometry=True)
    assert ui.app.autosave.write_now()
    text = _recovery(ui).read_text()
    data = json.loads(text)                       # Python reads NaN back
    box = next(o for o in data["objects"] if o["name"] == "box")
    assert np.isnan(box["location.x"])
    assert box["width"] == 2 and box["height"] == 1
    ui.app.raise_errors = False
    assert not ui.app.save()
    assert _titles(ui) == ["Cannot save"]
    assert "location.x" in ui.app.dialogs.current.text
    assert str(_recovery(ui)) in ui.app.dialogs.current.text


def test_an_autosave_that_cannot_write_is_a_status_not_a_crash(open_editor, tmp_path,
                                                               scene_doc):
    from app.document import save

    folder = tmp_path / "shot"
    folder.mkdir()
    path = folder / "scene.json"
    save(scene_doc, path)
    (folder / "scene.recovery.json").symlink_to(tmp_path / "elsewhere.json")  # planted
    ui = open_editor(path, autosave_seconds=0.05)
    _dirty(ui)
    ui.frames(6)
    assert not (tmp_path / "elsewhere.json").exists()
    assert ui.app.autosave.status_text().startswith("autosave failed: ")
    assert "symbolic link" in ui.app.autosave.status_text()


# -- recovery files that cannot be used ---------------------------------------------------


def _huge_integer(data: dict) -> str:
    return json.dumps(data).replace('"fps": 24', '"fps": ' + "9" * 5000)


def _overflowing_handles(data: dict) -> str:
    data["tracks"][0]["keys"] = [{"frame": 1, "value": 1e308},
                                 {"frame": 1.000001, "value": -1e308},
                                 {"frame": 3, "value": 1e308}]
    return json.dumps(data)


@pytest.mark.parametrize("make", [_huge_integer, _overflowing_handles],
                         ids=["5000-digit integer", "non-finite derived handles"])
def test_a_bad_recovery_file_is_a_message_and_changes_nothing(open_editor, scene_file,
                                                              scene_data, make):
    rec = scene_file.with_name("scene.recovery.json")
    rec.write_text(make(scene_data))
    ui = open_editor(scene_file)      # raise_errors stays on: nothing may escape at all
    before = ui.state.text()
    assert _titles(ui) == ["Recover unsaved work"]
    ui.click("button:Recover")
    assert _titles(ui) == ["Cannot recover"]
    message = ui.app.dialogs.current.text
    assert message.startswith(f"{rec}: ") and "<string>" not in message
    assert len(message) < 400
    assert ui.state.text() == before and not ui.state.dirty
    ui.frames(2)                                  # the new modal places itself
    ui.click("button:OK")
    ui.frames(3)
    assert not ui.app.dialogs.modal_open
    assert rec.exists()                           # still there, to try again or discard


def test_a_recovery_file_that_is_a_fifo_does_not_hang(open_editor, scene_file):
    rec = scene_file.with_name("scene.recovery.json")
    os.mkfifo(rec)
    os.utime(rec, (scene_file.stat().st_mtime + 10,) * 2)
    ui = open_editor(scene_file)
    ui.click("button:Recover")
    assert _titles(ui) == ["Cannot recover"]
    assert "is not a regular recovery file" in ui.app.dialogs.current.text


def test_opening_a_bad_file_from_the_editor_is_a_message(open_editor, scene_file, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "inbetween", "version": 1, "fps": ' + "9" * 5000 + "}")
    ui = open_editor(scene_file)
    assert not ui.app.open_document(bad)
    ui.frames(1)
    assert _titles(ui) == ["Cannot open the document"]
    assert str(bad) in ui.app.dialogs.current.text
    assert ui.state.path == scene_file


# -- settings ------------------------------------------------------------------------------


def test_settings_that_cannot_be_written_cost_a_status_message(gl_ctx, tmp_path, scene_doc,
                                                               capsys):
    from app.editor.state import EditorState

    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the config folder should be")
    app = EditorApp(gl_ctx, EditorState(scene_doc, None), config_directory=blocker / "inbetween")
    try:
        app.remember({"size": [800, 600], "pos": [0, 0], "maximized": False})
    finally:
        app.shutdown()
    folder = blocker / "inbetween"
    assert f"Cannot save the editor settings in {folder}: Not a directory" in app.state.messages
    assert "inbetween: warning: Cannot save the editor settings" in capsys.readouterr().err


@pytest.mark.parametrize("content", [
    "[" * 100_000,                                          # deeper than the parser goes
    '{"window": {"size": [800, 600], "pos": [1e308, "x"]}, "autosave_seconds": Infinity}',
    '{"layout_version": ' + "1" * 5000 + "}",
    '{"recent": ["/tmp/\\ud800.json", "/tmp/ok.json"]}',
], ids=["deep", "odd values", "huge integer", "surrogate path"])
def test_damaged_settings_give_defaults(tmp_path, content):
    (tmp_path / "editor.json").write_text(content)
    cfg = EditorConfig.load(tmp_path)
    assert cfg.autosave_seconds == 30.0
    assert cfg.window["pos"] is None
    assert cfg.recent in ([], ["/tmp/ok.json"])


def test_a_settings_file_that_is_a_fifo_does_not_hang(tmp_path):
    os.mkfifo(tmp_path / "editor.json")
    assert EditorConfig.load(tmp_path).window["size"] == [1440, 900]


# -- the command line ----------------------------------------------------------------------


@pytest.mark.parametrize("option", [
    ["--scale", "1e308"], ["--scale", "0"], ["--scale", "-2"], ["--scale", "nan"],
    ["--frame", "nan"], ["--frame", "inf"], ["--frame", "1e308"], ["--frames", "0"],
], ids=lambda o: " ".join(o) if isinstance(o, list) else o)
def test_hostile_arguments_are_one_line_and_exit_2(capsys, scene_file, tmp_path, option):
    from app.cli import main

    out = tmp_path / "x.png"
    assert main(["edit", str(scene_file), "--headless", "--screenshot", str(out), *option]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("inbetween: error: ") and option[0] in err
    assert not out.exists()


def _screenshot_targets(tmp_path) -> dict:
    folder = tmp_path / "a-folder"
    folder.mkdir()
    link = tmp_path / "link.png"
    link.symlink_to(tmp_path / "victim.png")
    not_a_folder = tmp_path / "file.txt"
    not_a_folder.write_text("x")
    return {"directory": (folder, "not a regular file"),
            "symlink": (link, "symbolic link"),
            "under a file": (not_a_folder / "x.png", "is not a folder")}


@pytest.mark.parametrize("which", ["directory", "symlink", "under a file"])
def test_screenshot_destinations_that_cannot_be_written(capsys, scene_file, tmp_path, which):
    from app.cli import main

    target, reason = _screenshot_targets(tmp_path)[which]
    assert main(["edit", str(scene_file), "--headless", "--screenshot", str(target)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("inbetween: error: ") and reason in lines[0]
    assert not (tmp_path / "victim.png").exists()


def test_the_screenshot_is_written_atomically_and_never_through_a_link(gl_ctx, tmp_path):
    from app.atomic import UnsafeDestinationError
    from app.editor.headless import HeadlessRunner

    runner = HeadlessRunner((32, 16), ctx=gl_ctx)
    try:
        out = runner.screenshot(tmp_path / "deep" / "shot.png")
        with Image.open(out) as img:
            assert img.size == (32, 16) and img.format == "PNG"
        assert sorted(p.name for p in out.parent.iterdir()) == ["shot.png"]  # no temporaries
        link = tmp_path / "link.png"
        link.symlink_to(tmp_path / "victim.png")
        with pytest.raises(UnsafeDestinationError):
            runner.screenshot(link)
        assert not (tmp_path / "victim.png").exists()
    finally:
        runner.release()


def test_a_bad_file_opens_the_editor_with_its_message(tmp_path, capsys):
    """`inbetween edit bad.json --headless --screenshot`: the picture shows the editor on a
    new document with the message in a modal; the command then fails (exit 2, one line)."""
    from app.cli import main

    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "inbetween", "version": 1, "fps": -3}')
    shot, plain = tmp_path / "bad.png", tmp_path / "plain.png"
    assert main(["edit", str(bad), "--headless", "--screenshot", str(shot)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [f"inbetween: error: {bad}: fps: must be > 0 (got -3.0)"]
    assert bad.read_text() == '{"format": "inbetween", "version": 1, "fps": -3}'
    # The same editor without the file (the same new document), without the modal.
    assert main(["edit", "--headless", "--screenshot", str(plain)]) == 0
    a = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    b = np.asarray(Image.open(plain).convert("RGB")).astype(int)
    # A modal dims everything behind it (darker only); its own text is brighter.
    brighter = (a - b).max(axis=2) > 30
    h, w = brighter.shape
    rows, cols = np.nonzero(brighter)
    assert len(rows) > 500                        # the message's text and the OK button
    assert h / 4 < rows.min() and rows.max() < 3 * h / 4
    assert w / 4 < cols.min() and cols.max() < 3 * w / 4


def test_the_layout_is_kept_through_the_atomic_writer(gl_ctx, tmp_path, scene_doc):
    """ImGui does not write layout.ini itself (it would follow a planted symlink):
    the editor reads it bounded and writes it atomically, and a refusal is a message."""
    from app.editor.headless import HeadlessRunner, UIDriver
    from app.editor.state import EditorState

    config = tmp_path / "config"

    def session():
        runner = HeadlessRunner((800, 500), ctx=gl_ctx)
        app = EditorApp(gl_ctx, EditorState(scene_doc.copy(), None), config_directory=config)
        UIDriver(app, runner).frames(3)
        return app, runner

    app, runner = session()
    app.remember()
    app.shutdown()
    runner.release()
    assert "[Docking]" in (config / "layout.ini").read_text()
    assert json.loads((config / "editor.json").read_text())["layout_version"] >= 1
    app, runner = session()
    try:
        assert not app._layout_needs_build           # the remembered layout was loaded
        (config / "layout.ini").unlink()
        (config / "layout.ini").symlink_to(tmp_path / "victim.ini")
        app.remember()
    finally:
        app.shutdown()
        runner.release()
    assert not (tmp_path / "victim.ini").exists()
    assert any("symbolic link" in m for m in app.state.messages)


def test_the_window_loop_survives_a_failing_iteration():
    from app.editor import platform

    class FakeWindow:
        def __init__(self):
            self.swaps = 0

        def begin_frame(self, wait=False):
            return 0.016

        def end_frame(self):
            self.swaps += 1

    window, seen, frames = FakeWindow(), [], []

    def frame(dt):
        frames.append(dt)
        if len(frames) == 2:
            raise RuntimeError("one bad iteration")
        return len(frames) < 4

    platform.run_window(window, frame, lambda: False, on_error=lambda exc: seen.append(exc) or True)
    assert len(frames) == 4 and [str(e) for e in seen] == ["one bad iteration"]
    assert window.swaps == 2                          # frames 1 and 3; 2 failed, 4 ended it

    def always(dt):
        raise RuntimeError("broken for good")

    seen.clear()
    with pytest.raises(RuntimeError, match="broken for good"):
        platform.run_window(window, always, lambda: False,
                            on_error=lambda exc: seen.append(exc) or True)
    assert len(seen) == platform.MAX_FAILURES_IN_A_ROW - 1   # then it gives up


def test_sigterm_ends_the_window_loop_through_python():
    """So the launcher's ``finally`` can write the recovery file (a signal would kill it)."""
    import signal
    import time

    from app.editor.launch import signals_end_the_loop

    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as ended, signals_end_the_loop():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
    assert ended.value.code == 128 + signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) == before
