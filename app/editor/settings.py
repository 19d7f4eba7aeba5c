"""What the editor remembers between sessions, in ``~/.config/inbetween/``.

``editor.json`` (window geometry, recent files, overlays, the layout's
version, the autosave interval) and ``layout.ini`` (ImGui's docking layout,
which the editor reads and writes itself: ImGui would write through a planted
symlink and not atomically). Both live in the user's home, where anything may
end up: reads are bounded and of regular files only, every value is checked,
and nothing in them can stop the editor starting.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


def config_dir() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "inbetween"


@dataclass
class EditorConfig:
    """Window geometry, recent files and view toggles, stored as JSON."""

    window: dict = field(default_factory=lambda: {"size": [1440, 900], "pos": None,
                                                   "maximized": False})
    recent: list[str] = field(default_factory=list)
    overlays: dict[str, bool] = field(default_factory=dict)
    layout_version: int = 0
    autosave_seconds: float = 30.0

    @classmethod
    def load(cls, directory: Path | None) -> EditorConfig:
        """The remembered settings; defaults for anything missing, damaged or odd.

        The file is ours but lives in the user's home, where anything may end up:
        every value is checked, and no content of it can stop the editor starting.
        """
        cfg = cls()
        if directory is None:
            return cfg
        try:
            data = json.loads(read_setting(directory / "editor.json").decode("utf-8"))
        except Exception:
            return cfg  # first run or a damaged file: defaults, never an error
        if not isinstance(data, dict):
            return cfg
        window = data.get("window")
        if isinstance(window, dict) and valid_size(window.get("size")):
            pos = window.get("pos")
            cfg.window = {"size": list(window["size"]),
                          "pos": list(pos) if _valid_position(pos) else None,
                          "maximized": window.get("maximized") is True}
        if isinstance(data.get("recent"), list):
            cfg.recent = [p for p in data["recent"] if isinstance(p, str) and _encodable(p)][:10]
        if isinstance(data.get("overlays"), dict):
            cfg.overlays = {str(k): bool(v) for k, v in data["overlays"].items()}
        if isinstance(data.get("layout_version"), int):
            cfg.layout_version = data["layout_version"]
        seconds = data.get("autosave_seconds")
        if isinstance(seconds, int | float) and math.isfinite(seconds) and seconds > 0:
            cfg.autosave_seconds = float(seconds)
        return cfg

    def save(self, directory: Path | None) -> None:
        if directory is None:
            return
        from app.atomic import atomic_write_text

        directory.mkdir(parents=True, exist_ok=True)
        data = {
            "window": self.window,
            "recent": self.recent[:10],
            "overlays": self.overlays,
            "layout_version": self.layout_version,
            "autosave_seconds": self.autosave_seconds,
        }
        atomic_write_text(directory / "editor.json", json.dumps(data, indent=2) + "\n")

    def add_recent(self, path: Path) -> None:
        text = str(Path(path).resolve())
        if not _encodable(text):
            return  # a file name that is not UTF-8 cannot be shown in a menu
        self.recent = [text] + [p for p in self.recent if p != text]
        del self.recent[10:]


#: Largest settings file read (editor.json, layout.ini): ours are a few KB.
MAX_SETTINGS_BYTES = 1 << 20


def read_setting(path: Path) -> bytes:
    """A settings file's bytes: regular files only, bounded (a FIFO there cannot hang
    the start-up, a huge file cannot fill the memory)."""
    from app.safe_io import read_regular_file

    return read_regular_file(path, MAX_SETTINGS_BYTES, "settings file")


def valid_size(size: Any) -> bool:
    return (isinstance(size, list) and len(size) == 2
            and all(type(v) is int and 200 <= v <= 16384 for v in size))


def _valid_position(pos: Any) -> bool:
    return (isinstance(pos, list) and len(pos) == 2
            and all(type(v) is int and abs(v) <= 100_000 for v in pos))


def _encodable(text: str) -> bool:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def read_layout(directory: Path | None) -> str | None:
    """The remembered docking layout (ImGui's ini text); None when there is none to use."""
    if directory is None:
        return None
    try:
        return read_setting(directory / "layout.ini").decode("utf-8")
    except Exception:
        return None  # none yet, or damaged: the default layout is built


def write_layout(directory: Path | None, text: str) -> None:
    """Keep the docking layout ``text`` (atomically, never through a link)."""
    from app.atomic import atomic_write_text

    if directory is None:
        return
    directory.mkdir(parents=True, exist_ok=True)
    atomic_write_text(directory / "layout.ini", text)
