"""Menus and dialogs reach the editor through Actions, whose commands the shortcut
table names; the Render window shows a failed render as `inbetween render` says it."""

from __future__ import annotations

import numpy as np
import pytest

from app.editor.actions import Actions, View
from app.editor.shortcuts import COMMANDS
from app.editor.state import EditorState


def _actions(state, commands) -> Actions:
    def refuse(*_args, **_kwargs):
        raise AssertionError("not part of this test")

    return Actions(state, View({}), commands, recent=list, open_document=refuse,
                   open_recent=refuse, save=refuse, recover=refuse, discard_recovery=refuse,
                   contain=refuse)


def test_every_command_needs_a_handler_and_every_handler_a_command(scene_doc):
    state = EditorState(scene_doc, None)
    ran: list[str] = []
    handlers = {name: (lambda name=name: ran.append(name)) for name in COMMANDS}
    actions = _actions(state, handlers)
    actions.run("play")
    actions.run("reset_layout")
    assert ran == ["play", "reset_layout"]
    with pytest.raises(ValueError, match="without a handler: \\['save'\\]"):
        _actions(state, {k: v for k, v in handlers.items() if k != "save"})
    with pytest.raises(ValueError, match="for no command: \\['bogus'\\]"):
        _actions(state, {**handlers, "bogus": lambda: None})


def test_reset_layout_from_the_menu_shows_every_panel_again(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.menu("View", "Outliner")
    assert "panel:Outliner" not in ui.state.ui_rects and not ui.app.view.panels["Outliner"]
    ui.menu("View", "Reset Layout")
    assert "panel:Outliner" in ui.state.ui_rects and all(ui.app.view.panels.values())


def test_frame_all_from_the_menu_is_the_viewports_frame_all(open_editor, scene_file):
    ui = open_editor(scene_file)
    vp = ui.app.viewport
    before = (vp.center.copy(), vp.height)
    ui.menu("View", "Frame All")
    after = (vp.center.copy(), vp.height)
    assert not np.allclose(after[0], before[0]) or after[1] != pytest.approx(before[1])
    vp.frame_all(ui.state)                      # the same framing, computed directly
    np.testing.assert_allclose(vp.center, after[0])
    assert vp.height == pytest.approx(after[1])


def test_open_recent_asks_about_unsaved_changes_first(open_editor, scene_file, tmp_path):
    other = tmp_path / "other.json"
    other.write_text(scene_file.read_text().replace('"box"', '"crate"'))
    ui = open_editor(scene_file)
    ui.app.config.recent = [str(other)]
    ui.click("outliner:object:box")
    ui.click("properties:key:box/rotation")          # an unsaved change
    ui.menu("File", "Open Recent", str(other))
    assert ui.app.dialogs.current.title == "Unsaved changes" and ui.state.path == scene_file
    ui.click("button:Don't Save")
    assert ui.state.path == other and "crate" in [o.name for o in ui.state.doc.objects]


def test_a_failed_render_reads_as_the_command_line_says_it(open_editor, scene_file, tmp_path,
                                                           capsys):
    from app.cli import main

    out = tmp_path / "frames"
    out.mkdir()
    (out / "frame_0004.png").symlink_to(tmp_path / "victim.png")
    assert main(["render", str(scene_file), "--out", str(out), "--frames", "3-5",
                 "--size", "32x18"]) == 2
    cli_message = capsys.readouterr().err.removeprefix("inbetween: error: ").rstrip("\n")
    ui = open_editor(scene_file)
    ui.menu("File", "Render...")
    settings = ui.app.dialogs.render_settings
    settings.directory = str(out)
    settings.first, settings.last = 3, 5
    settings.width, settings.height = 32, 18
    ui.click("button:Render")
    job = ui.app.dialogs.render_job
    job.join(30)
    ui.frames(2)
    assert job.finished and job.error == cli_message and "symbolic link" in cli_message
    assert ui.app.dialogs.current.title == "Render failed"
    assert ui.app.dialogs.current.text == cli_message
    assert not (tmp_path / "victim.png").exists()
