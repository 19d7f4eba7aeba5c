"""What the menus and dialogs may ask of the editor: named commands and a few calls.

The application (:mod:`app.editor.app`) draws the menus and dialogs, so they
must not import it (the imports would go round in a circle): it hands them an
:class:`Actions` instead. Its commands are named by the shortcut table
(:data:`app.editor.shortcuts.COMMANDS`), so a key, a menu item and the Help
window name the same action, and a command without a handler (or a handler for
no command) is refused when the editor starts, not when someone clicks.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.editor.shortcuts import COMMANDS
from app.editor.state import EditorState


@dataclass
class View:
    """What the View and Help menus show and hide (besides the state's overlays)."""

    panels: dict[str, bool]
    help: bool = False
    metrics: bool = False


@dataclass
class Actions:
    """The editor as its menus and dialogs see it.

    ``commands`` maps every name of :data:`~app.editor.shortcuts.COMMANDS` to
    what it does; the calls below take an argument a command cannot.
    """

    state: EditorState
    view: View
    commands: Mapping[str, Callable[[], None]]
    #: The recently opened files, most recent first.
    recent: Callable[[], Sequence[str]]
    #: Open a document now (the caller has dealt with unsaved changes); False if it failed.
    open_document: Callable[[Path], bool]
    #: Open a document once unsaved changes are saved or given up.
    open_recent: Callable[[Path], None]
    #: Save to the path given (default: the document's); False if it failed.
    save: Callable[..., bool]
    #: Replace the document by a recovery file; False if it could not be used.
    recover: Callable[[Path], bool]
    #: Delete a recovery file (default: the current document's).
    discard_recovery: Callable[..., None]
    #: Run UI code so that a failure in it costs that part one frame (see EditorApp.contain).
    contain: Callable[[str, Callable[[], Any]], bool]

    def __post_init__(self) -> None:
        missing = [name for name in COMMANDS if name not in self.commands]
        unknown = sorted(set(self.commands) - set(COMMANDS))
        if missing or unknown:
            raise ValueError(f"commands without a handler: {missing}; "
                             f"handlers for no command: {unknown}")

    def run(self, name: str) -> None:
        """Run the command ``name`` (a key press or a menu item)."""
        self.commands[name]()
