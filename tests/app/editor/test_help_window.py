"""The Keyboard Shortcuts window closes with Esc, as a window opened on top should."""

from __future__ import annotations

HELP = "panel:Keyboard Shortcuts"


def test_escape_closes_the_help_window(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.key("f1")
    ui.frames(2)
    assert HELP in ui.state.ui_rects and ui.app.view.help
    ui.key("escape")
    ui.frames(1)
    assert HELP not in ui.state.ui_rects and not ui.app.view.help
    ui.key("f1")                                   # and it opens again as before
    ui.frames(2)
    assert HELP in ui.state.ui_rects


def test_escape_elsewhere_leaves_the_help_window_open(open_editor, scene_file):
    """Esc belongs to the focused window: in a panel it cancels that panel's drag."""
    ui = open_editor(scene_file)
    ui.key("f1")
    ui.frames(2)
    ui.click("panel:Outliner")                     # the focus moves to the Outliner
    ui.key("escape")
    ui.frames(1)
    assert HELP in ui.state.ui_rects and ui.app.view.help
