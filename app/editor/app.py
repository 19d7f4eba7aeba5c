"""The editor application: one frame of UI over an :class:`EditorState`.

``EditorApp.frame(dt, framebuffer)`` is the whole frame (input already in
ImGui's io): advance playback, autosave, draw the menu bar, the dock space and
every panel, then draw ImGui's output with our moderngl renderer. The window
(:mod:`app.editor.platform`) and the headless runner
(:mod:`app.editor.headless`) both call it, so screenshots and tests exercise
exactly what a user sees.

The frame loop never dies with unsaved work: an exception anywhere in a frame
(a panel, a menu action, a save, a dialog, the renderer) costs that part one
frame. The document goes to the recovery file first, then the error is shown
in a modal and on stderr, and the loop goes on (see :meth:`EditorApp.contain`).
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import json
import math
import os
import sys
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from imgui_bundle import imgui

from app.editor import autosave, dialogs, menus, outliner, properties
from app.editor import commands as doc_commands
from app.editor import help as help_window
from app.editor.imgui_renderer import ImGuiRenderer
from app.editor.shortcuts import global_shortcuts, pressed
from app.editor.state import EditorState
from app.editor.viewport import Viewport

DOCKSPACE_NAME = "InbetweenDockSpace"
# Bumped when the default arrangement changes, so an old remembered layout is replaced.
LAYOUT_VERSION = 1
PANELS = ("Viewport", "Graph Editor", "Timeline", "Properties", "Outliner", "History")
BASE_FONT_SIZE = 15.0


# ---------------------------------------------------------------------------
# Configuration remembered between sessions (~/.config/inbetween/)
# ---------------------------------------------------------------------------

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
        if isinstance(window, dict) and _valid_size(window.get("size")):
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


def _valid_size(size: Any) -> bool:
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


# ---------------------------------------------------------------------------
# Look: a dark theme with tidy spacing
# ---------------------------------------------------------------------------

ACCENT = (0.28, 0.47, 0.75)


def apply_theme(scale: float) -> None:
    style = imgui.get_style()
    imgui.style_colors_dark(style)
    c = imgui.Col_

    def rgb(v: float, a: float = 1.0) -> imgui.ImVec4:
        return imgui.ImVec4(v, v, v + 0.01, a)

    def acc(a: float = 1.0, k: float = 1.0) -> imgui.ImVec4:
        return imgui.ImVec4(ACCENT[0] * k, ACCENT[1] * k, ACCENT[2] * k, a)

    colors = {
        c.text: imgui.ImVec4(0.88, 0.88, 0.89, 1.0),
        c.text_disabled: rgb(0.50),
        c.window_bg: rgb(0.165),
        c.child_bg: rgb(0.145),
        c.popup_bg: rgb(0.12, 0.98),
        c.border: rgb(0.08),
        c.border_shadow: rgb(0.0, 0.0),
        c.frame_bg: rgb(0.11),
        c.frame_bg_hovered: rgb(0.14),
        c.frame_bg_active: rgb(0.09),
        c.title_bg: rgb(0.11),
        c.title_bg_active: rgb(0.13),
        c.title_bg_collapsed: rgb(0.11),
        c.menu_bar_bg: rgb(0.135),
        c.scrollbar_bg: rgb(0.13),
        c.scrollbar_grab: rgb(0.30),
        c.scrollbar_grab_hovered: rgb(0.36),
        c.scrollbar_grab_active: rgb(0.42),
        c.check_mark: acc(1.0, 1.35),
        c.slider_grab: acc(1.0, 1.1),
        c.slider_grab_active: acc(1.0, 1.3),
        c.button: rgb(0.27),
        c.button_hovered: rgb(0.33),
        c.button_active: acc(1.0),
        c.header: acc(0.55),
        c.header_hovered: acc(0.35, 1.1),
        c.header_active: acc(0.75),
        c.separator: rgb(0.09),
        c.separator_hovered: acc(0.8),
        c.separator_active: acc(1.0),
        c.resize_grip: rgb(0.3, 0.25),
        c.resize_grip_hovered: acc(0.6),
        c.resize_grip_active: acc(0.9),
        c.tab: rgb(0.12),
        c.tab_hovered: rgb(0.22),
        c.tab_selected: rgb(0.19),
        c.tab_selected_overline: acc(1.0, 1.2),
        c.tab_dimmed: rgb(0.12),
        c.tab_dimmed_selected: rgb(0.165),
        c.tab_dimmed_selected_overline: rgb(0.3, 0.0),
        c.docking_preview: acc(0.6),
        c.docking_empty_bg: rgb(0.10),
        c.plot_lines: acc(1.0, 1.3),
        c.table_header_bg: rgb(0.19),
        c.table_border_strong: rgb(0.08),
        c.table_border_light: rgb(0.12),
        c.table_row_bg: rgb(0.0, 0.0),
        c.table_row_bg_alt: rgb(1.0, 0.025),
        c.text_selected_bg: acc(0.45),
        c.nav_cursor: acc(1.0),
        c.modal_window_dim_bg: rgb(0.0, 0.45),
    }
    for idx, value in colors.items():
        style.set_color_(idx, value)
    style.window_padding = imgui.ImVec2(8, 8)
    style.frame_padding = imgui.ImVec2(7, 4)
    style.item_spacing = imgui.ImVec2(8, 5)
    style.item_inner_spacing = imgui.ImVec2(6, 4)
    style.cell_padding = imgui.ImVec2(6, 3)
    style.indent_spacing = 16
    style.scrollbar_size = 12
    style.grab_min_size = 10
    style.window_border_size = 1
    style.child_border_size = 1
    style.popup_border_size = 1
    style.frame_border_size = 0
    style.window_rounding = 4
    style.child_rounding = 3
    style.frame_rounding = 3
    style.popup_rounding = 4
    style.scrollbar_rounding = 6
    style.grab_rounding = 3
    style.tab_rounding = 3
    style.window_title_align = imgui.ImVec2(0.0, 0.5)
    style.window_menu_button_position = imgui.Dir.none
    style.separator_text_border_size = 1
    if scale != 1.0:
        style.scale_all_sizes(scale)
        style.font_scale_dpi = scale


def _font_path(name: str) -> Path | None:
    import imgui_bundle

    path = Path(imgui_bundle.__file__).parent / "assets" / "fonts" / name
    return path if path.exists() else None


def load_fonts() -> None:
    io = imgui.get_io()
    regular = _font_path("Roboto/Roboto-Regular.ttf")
    if regular is not None:
        cfg = imgui.ImFontConfig()
        cfg.oversample_h = 2
        io.font_default = io.fonts.add_font_from_file_ttf(str(regular), BASE_FONT_SIZE, cfg)
    else:
        io.fonts.add_font_default()


# ---------------------------------------------------------------------------
# Failures: how they are worded, and how ImGui is put back together after one
# ---------------------------------------------------------------------------

#: Longest exception text quoted in a message (characters): a 5,000-digit
#: number or a whole document in an exception must not fill the screen.
MAX_REASON_CHARS = 300


def _shorten(text: str) -> str:
    text = text.strip().splitlines()[0] if text.strip() else ""
    if len(text) > MAX_REASON_CHARS:
        text = text[:MAX_REASON_CHARS - 1] + "…"
    return text


def describe(exc: BaseException) -> str:
    """``TypeName: first line of the message``, shortened (for unexpected errors)."""
    text = _shorten(str(exc))
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _reason(exc: BaseException, path=None) -> str:
    """What went wrong, as a user reads it: an OS error by its own words. The caller
    names ``path`` already, so a message that starts with it loses that start."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    text = describe(exc) if not isinstance(exc, OSError) else _shorten(str(exc))
    return text.removeprefix(f"{path}: ") if path is not None else text


def write_problem(path, exc: BaseException) -> str:
    """One line for an output that could not be written: ``PATH: cannot write: ...``."""
    return f"{path}: cannot write: {_reason(exc, path)}"


def load_problem(source, exc: BaseException) -> str:
    """One line for a document or recovery file that cannot be used: ``SOURCE: ...``."""
    from app.safe_io import UnsafePathError
    from app.validation import DocumentError

    if isinstance(exc, DocumentError):
        # Re-sourced: a check made while building on the document names it
        # "<document being saved>", but the user knows it as this file.
        return str(DocumentError(str(source), exc.path, _shorten(exc.reason)))
    if isinstance(exc, UnsafePathError):
        return f"{source}: {_shorten(str(exc))}"
    if isinstance(exc, OSError):
        return f"{source}: cannot read: {_reason(exc)}"
    return f"{source}: {describe(exc)}"


def save_problem(exc: BaseException, path=None) -> str:
    """Why a save to ``path`` failed, without the path (the caller names the file)."""
    from app.validation import DocumentError

    if isinstance(exc, DocumentError):
        return ": ".join(p for p in (exc.path, _shorten(exc.reason)) if p)
    if isinstance(exc, UnicodeEncodeError):
        bad = exc.object[exc.start:exc.end] if isinstance(exc.object, str) else ""
        return f"the document holds text that UTF-8 cannot encode ({ascii(bad)})"
    return _reason(exc, path)


@contextlib.contextmanager
def _imgui_recovering(log: bool = True):
    """ImGui's error recovery reports what it repairs by raising and with a tooltip;
    here it must do neither (our own report is the modal). ``log``: its line on
    stdout too (not for a failure that repeats every frame)."""
    io = imgui.get_io()
    before = (io.config_error_recovery_enable_assert, io.config_error_recovery_enable_tooltip,
              io.config_error_recovery_enable_debug_log)
    io.config_error_recovery_enable_assert = False
    io.config_error_recovery_enable_tooltip = False
    io.config_error_recovery_enable_debug_log = log and before[2]
    try:
        yield
    finally:
        (io.config_error_recovery_enable_assert, io.config_error_recovery_enable_tooltip,
         io.config_error_recovery_enable_debug_log) = before


def _repair_imgui(saved, log: bool = True) -> None:
    """Close what a failed part of the UI left open (windows, children, style pushes)."""
    with _imgui_recovering(log), contextlib.suppress(Exception):
        imgui.internal.error_recovery_try_to_recover_state(saved)


def _end_frame_in_progress() -> None:
    """End an ImGui frame a failure left open, so the next ``new_frame`` is legal."""
    with _imgui_recovering(), contextlib.suppress(Exception):
        if imgui.get_current_context().within_frame_scope:
            imgui.end_frame()


# ---------------------------------------------------------------------------
# The application
# ---------------------------------------------------------------------------

@dataclass
class PanelServices:
    """What the Graph Editor and Timeline panels may use besides the state."""

    ctx: Any
    imgui_renderer: ImGuiRenderer
    app: EditorApp


class EditorApp:
    """Everything of the editor except the window and the event source."""

    def __init__(self, ctx, state: EditorState, *, config_directory: Path | None = None,
                 remember: bool = True, ui_scale: float = 1.0,
                 autosave_seconds: float | None = None, cache_directory: Path | None = None
                 ) -> None:
        self.ctx = ctx
        self.state = state
        self.config_directory = config_directory if remember else None
        self.config = EditorConfig.load(self.config_directory)
        for name, value in self.config.overlays.items():
            if name in state.overlays:
                state.overlays[name] = value
        self.imgui_ctx = imgui.create_context()
        imgui.set_current_context(self.imgui_ctx)
        io = imgui.get_io()
        io.config_flags |= imgui.ConfigFlags_.docking_enable.value
        # Keyboard navigation would steal Space / arrows from the animation shortcuts.
        io.config_flags &= ~imgui.ConfigFlags_.nav_enable_keyboard.value
        io.config_windows_move_from_title_bar_only = True
        # The layout is read and written here, not by ImGui: ImGui would write
        # through a planted symlink and not atomically (see app.atomic).
        io.set_ini_filename(None)
        self._reported: set[tuple[str, str]] = set()   # internal errors already shown
        self._settings_error: str | None = None
        layout = self._read_layout()
        if layout is not None:
            imgui.load_ini_settings_from_memory(layout)
        self._layout_needs_build = self.config.layout_version != LAYOUT_VERSION or layout is None
        self.ui_scale = ui_scale
        load_fonts()
        apply_theme(ui_scale)
        self.renderer = ImGuiRenderer(ctx)
        self.viewport = Viewport(ctx, self.renderer)
        self.dialogs = dialogs.Dialogs(self)
        interval = autosave_seconds if autosave_seconds is not None else \
            self.config.autosave_seconds
        self.autosave = autosave.Autosave(state, interval, cache_directory=cache_directory)
        self.services = PanelServices(ctx, self.renderer, self)
        self.show = {name: True for name in PANELS}
        self.show_help = False
        self.show_metrics = False
        self.quit_requested = False
        self.raise_errors = False
        self.frame_count = 0
        # None: draw a window's UI offscreen, then copy it (see _ui_target); True or
        # False forces one way for any framebuffer.
        self.offscreen_ui: bool | None = None
        self._canvas = None
        self._canvas_new = False
        self._panel_modules = {
            "Graph Editor": self._optional_panel("app.editor.graph_editor"),
            "Timeline": self._optional_panel("app.editor.dope_sheet"),
        }
        self.autosave.offer_recovery(self.dialogs)

    # -- the layout file (~/.config/inbetween/layout.ini) ----------------------
    def _read_layout(self) -> str | None:
        if self.config_directory is None:
            return None
        try:
            return read_setting(self.config_directory / "layout.ini").decode("utf-8")
        except Exception:
            return None  # none yet, or damaged: the default layout is built

    def _write_layout(self) -> None:
        from app.atomic import atomic_write_text

        if self.config_directory is None:
            return
        imgui.set_current_context(self.imgui_ctx)
        self.config_directory.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.config_directory / "layout.ini",
                          imgui.save_ini_settings_to_memory())

    def _save_layout_if_due(self) -> None:
        """ImGui asks every few seconds after the layout changed (it has no file name)."""
        io = imgui.get_io()
        if not io.want_save_ini_settings:
            return
        io.want_save_ini_settings = False
        try:
            self._write_layout()
        except Exception as exc:
            self._settings_failed(exc)

    def _settings_failed(self, exc: BaseException) -> None:
        """Settings that cannot be written cost the settings, never the session:
        said once in the status bar and on stderr."""
        message = f"Cannot save the editor settings in {self.config_directory}: {_reason(exc)}"
        if message == self._settings_error:
            return
        self._settings_error = message
        self.state.notify(message)
        print(f"inbetween: warning: {message}", file=sys.stderr)

    # -- panels written as separate modules ---------------------------------
    def _optional_panel(self, module_name: str):
        """(draw function, takes services?) of a panel module, or None if absent."""
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name != module_name:
                raise
            return None
        draw = getattr(module, "draw", None)
        if draw is None:
            return None
        n_params = len(inspect.signature(draw).parameters)
        return draw, n_params >= 2

    def _draw_panel_module(self, name: str) -> None:
        entry = self._panel_modules.get(name)
        if entry is None:
            imgui.text_disabled(f"The {name} is not available in this build.")
            return
        draw, wants_services = entry
        if wants_services:
            draw(self.state, self.services)
        else:
            draw(self.state)

    # -- one frame --------------------------------------------------------
    def frame(self, dt: float, framebuffer, force: bool = False) -> bool:
        """Run one UI frame and draw it into ``framebuffer``.

        Returns False when the picture is exactly the previous one and was not
        drawn again (the framebuffer still holds it; a window skips its swap),
        and for a frame that failed outside the parts :meth:`contain` guards.
        """
        imgui.set_current_context(self.imgui_ctx)
        try:
            return self._frame(dt, framebuffer, force)
        except Exception as exc:
            if self.raise_errors:
                raise
            _end_frame_in_progress()
            # A failure while playing would come back every frame; stopping gives the
            # user a still editor in which to read the message and save.
            self.state.playing = False
            self.internal_error("The editor", exc)
            return False
        finally:
            self.frame_count += 1

    def _frame(self, dt: float, framebuffer, force: bool) -> bool:
        self.state.advance_playback(dt)
        self.autosave.tick(dt)
        self.dialogs.poll_background()
        imgui.new_frame()
        self.state.ui_rects.clear()
        # Each part on its own: a broken menu must not take the panels with it.
        self.contain("A keyboard shortcut", self._handle_global_shortcuts)
        self.contain("The main menu", lambda: menus.draw_main_menu(self))
        self.contain("The status bar", self._draw_status_bar)
        self.contain("The dock space", self._draw_dockspace)
        self._draw_panels()
        if self.show_help:
            self.contain("The Help window", self._draw_help)
        if self.show_metrics:
            self.show_metrics = imgui.show_metrics_window(self.show_metrics) or False
        # Dialogs last: the report of anything that failed above shows in this frame.
        self.contain("A dialog", self.dialogs.draw)
        imgui.render()
        self._save_layout_if_due()
        bg = imgui.get_style().color_(imgui.Col_.docking_empty_bg)
        target = self._ui_target(framebuffer)
        drawn = self.renderer.render(imgui.get_draw_data(), target,
                                     force=force and target is framebuffer or self._canvas_new,
                                     clear=(bg.x, bg.y, bg.z))
        self._canvas_new = False
        if target is not framebuffer and (drawn or force):
            # The picture is kept offscreen, where it survives the swap (only the
            # changed regions are drawn again); the window gets a copy.
            self.ctx.copy_framebuffer(framebuffer, target)
            drawn = True
        return drawn

    def _draw_help(self) -> None:
        self.show_help = help_window.draw(self.state, self.show_help)

    # -- when something fails ---------------------------------------------
    def contain(self, where: str, draw: Callable[[], Any]) -> bool:
        """Run ``draw`` (UI code inside a frame); a bug in it costs one frame of that
        part, not the user's work. Returns False when it raised.

        ImGui's begin/end stack is repaired and :meth:`internal_error` reports it.
        ``raise_errors`` (tests) lets the exception propagate instead.
        """
        if self.raise_errors:
            draw()
            return True
        saved = imgui.internal.ErrorRecoveryState()
        imgui.internal.error_recovery_store_state(saved)
        try:
            draw()
        except Exception as exc:
            _repair_imgui(saved, log=(where, describe(exc)) not in self._reported)
            self.internal_error(where, exc)
            return False
        return True

    def internal_error(self, where: str, exc: BaseException) -> None:
        """Something failed inside a frame: keep the work, say so, carry on.

        The recovery file is written before anything else is tried (the report
        itself could fail). Each distinct failure is shown once in a modal and
        once with its traceback on stderr; a failure that repeats every frame
        stays in the status bar only.
        """
        state = self.state
        if state.dragging:
            with contextlib.suppress(Exception):  # back to the settled document
                state.cancel_drag()
        safe = self.autosave.rescue()
        summary = describe(exc)
        note = f"{where}: internal error ({summary})"
        if not state.messages or state.messages[-1] != note:
            state.notify(note)
        key = (where, summary)
        if key in self._reported:
            return
        self._reported.add(key)
        traceback.print_exception(exc)
        self.dialogs.message("Internal error",
                             f"{where} failed: {summary}\n\n{safe}\n\nThe editor goes on; "
                             "the details are on standard error.")

    def _ui_target(self, framebuffer):
        """Where the UI is drawn: ``framebuffer``, or for a window's own framebuffer
        (whose pixels do not survive a buffer swap) an offscreen one of its size."""
        offscreen = self.offscreen_ui if self.offscreen_ui is not None else framebuffer.glo == 0
        if not offscreen:
            return framebuffer
        size = tuple(framebuffer.size)
        if self._canvas is None or tuple(self._canvas.size) != size:
            self._release_canvas()
            self._canvas = self.ctx.framebuffer(color_attachments=[self.ctx.texture(size, 4)])
            self._canvas_new = True
        return self._canvas

    def _release_canvas(self) -> None:
        if self._canvas is not None:
            for attachment in self._canvas.color_attachments:
                attachment.release()
            self._canvas.release()
            self._canvas = None

    def _draw_dockspace(self) -> None:
        dock_id = imgui.get_id(DOCKSPACE_NAME)
        if self._layout_needs_build:
            self._build_layout(dock_id)
            self._layout_needs_build = False
        # The host window's background lies under the docked panels, which cover it:
        # a transparent one is skipped by ImGui (a whole screen less to fill per frame
        # on a software rasterizer). Empty areas show the framebuffer's clear colour.
        imgui.push_style_color(imgui.Col_.window_bg, imgui.ImVec4(0, 0, 0, 0))
        imgui.dock_space_over_viewport(dock_id, imgui.get_main_viewport())
        imgui.pop_style_color()

    def reset_layout(self) -> None:
        self._layout_needs_build = True

    def _build_layout(self, dock_id: int) -> None:
        """The default arrangement: outliner left, properties right, viewport over
        the graph editor over the timeline in the middle."""
        internal = imgui.internal
        vp = imgui.get_main_viewport()
        internal.dock_builder_remove_node(dock_id)
        internal.dock_builder_add_node(
            dock_id, int(internal.DockNodeFlagsPrivate_.dock_space.value))
        internal.dock_builder_set_node_pos(dock_id, vp.work_pos)
        internal.dock_builder_set_node_size(dock_id, vp.work_size)
        left, rest = internal.dock_builder_split_node_py(dock_id, imgui.Dir.left, 0.16)[1:]
        right, center = internal.dock_builder_split_node_py(rest, imgui.Dir.right, 0.23)[1:]
        bottom, top = internal.dock_builder_split_node_py(center, imgui.Dir.down, 0.46)[1:]
        timeline, graph = internal.dock_builder_split_node_py(bottom, imgui.Dir.down, 0.36)[1:]
        history, outline = internal.dock_builder_split_node_py(left, imgui.Dir.down, 0.32)[1:]
        internal.dock_builder_dock_window("Viewport", top)
        internal.dock_builder_dock_window("Graph Editor", graph)
        internal.dock_builder_dock_window("Timeline", timeline)
        internal.dock_builder_dock_window("Properties", right)
        internal.dock_builder_dock_window("Outliner", outline)
        internal.dock_builder_dock_window("History", history)
        internal.dock_builder_finish(dock_id)
        self.config.layout_version = LAYOUT_VERSION

    def _begin_panel(self, name: str, flags: int = 0, padding: tuple | None = None,
                     background: bool = True) -> bool:
        if padding is not None:
            imgui.push_style_var(imgui.StyleVar_.window_padding, imgui.ImVec2(*padding))
        if not background:
            imgui.push_style_color(imgui.Col_.window_bg, imgui.ImVec4(0, 0, 0, 0))
        # No close buttons on the panels: a docked layout with holes helps nobody, and the
        # View menu still hides and shows them.
        opened = imgui.begin(name, None, flags)[0]
        if not background:
            imgui.pop_style_color()
        if padding is not None:
            imgui.pop_style_var()
        pos, size = imgui.get_window_pos(), imgui.get_window_size()
        self.state.record_rect(f"panel:{name}", pos.x, pos.y, pos.x + size.x, pos.y + size.y)
        return opened

    def _draw_panels(self) -> None:
        no_scroll = int(imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_scroll_with_mouse)
        contents = {
            "Viewport": lambda: self.viewport.draw(self.state),
            "Graph Editor": lambda: self._draw_panel_module("Graph Editor"),
            "Timeline": lambda: self._draw_panel_module("Timeline"),
            "Properties": lambda: properties.draw(self.state),
            "Outliner": lambda: outliner.draw(self.state),
            "History": lambda: menus.draw_history_list(self.state),
        }
        for name in PANELS:
            if not self.show[name]:
                continue
            if name == "Viewport":
                # The scene image covers the panel; the header draws its own strip.
                visible = self._begin_panel(name, no_scroll, padding=(0, 0), background=False)
            elif name in ("Graph Editor", "Timeline"):
                visible = self._begin_panel(name, no_scroll, padding=(4, 4))
            else:
                visible = self._begin_panel(name)
            if visible:
                self.contain(name, contents[name])
            imgui.end()

    def _draw_status_bar(self) -> None:
        vp = imgui.get_main_viewport()
        height = imgui.get_frame_height()
        flags = int(imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_saved_settings
                    | imgui.WindowFlags_.menu_bar)
        if imgui.internal.begin_viewport_side_bar("##StatusBar", vp, imgui.Dir.down, height,
                                                   flags):
            if imgui.begin_menu_bar():
                state = self.state
                doc = state.doc
                imgui.text(f"Frames {doc.frame_start:g}-{doc.frame_end:g} at {doc.fps:g} fps")
                imgui.separator()
                imgui.text(f"{len(doc.objects)} objects, {len(doc.tracks)} tracks")
                if state.auto_key:
                    imgui.separator()
                    imgui.text_colored(imgui.ImVec4(0.95, 0.35, 0.3, 1), "Auto-key")
                job = self.dialogs.render_job
                if job is not None and not job.finished:
                    imgui.separator()
                    imgui.text(f"Rendering {job.done}/{job.total}")
                    imgui.set_next_item_width(imgui.get_font_size() * 6)
                    imgui.progress_bar(job.done / max(job.total, 1),
                                       imgui.ImVec2(imgui.get_font_size() * 6, 0), "")
                status = self.autosave.status_text()
                if status:
                    imgui.separator()
                    imgui.text_disabled(dialogs.printable(status))
                if state.messages:
                    imgui.separator()
                    imgui.text_disabled(dialogs.printable(state.messages[-1]))
                imgui.end_menu_bar()
        imgui.end()

    # -- global shortcuts -----------------------------------------------------
    def _handle_global_shortcuts(self) -> None:
        io = imgui.get_io()
        if io.want_text_input or self.dialogs.modal_open:
            return
        for sc in global_shortcuts():
            if pressed(sc.chord):
                self.run_action(sc.action)

    def run_action(self, action: str) -> None:
        """Menu items and shortcuts end here."""
        state = self.state
        doc = state.doc
        if action == "new":
            self.dialogs.guard_discard(self.new_document)
        elif action == "open":
            self.dialogs.guard_discard(self.dialogs.open_file)
        elif action == "save":
            self.save()
        elif action == "save_as":
            self.dialogs.save_file_as()
        elif action == "export":
            self.dialogs.export_keyframes()
        elif action == "render":
            self.dialogs.open_render()
        elif action == "quit":
            self.request_quit()
        elif action == "undo":
            state.undo()
        elif action in ("redo", "redo_alt"):
            state.redo()
        elif action == "history":
            self.show["History"] = True
            imgui.set_window_focus("History")
        elif action == "play":
            state.toggle_playback()
        elif action == "prev_frame":
            state.set_frame(state.frame - 1)
        elif action == "next_frame":
            state.set_frame(state.frame + 1)
        elif action == "first_frame":
            state.set_frame(doc.frame_start)
        elif action == "last_frame":
            state.set_frame(doc.frame_end)
        elif action == "help":
            self.show_help = not self.show_help

    # -- documents ------------------------------------------------------------
    def new_document(self) -> None:
        self.state.replace_document(doc_commands.new_document(), None)
        self.viewport.reset_view()
        self.autosave.document_changed()

    def open_document(self, path: Path) -> bool:
        """Load ``path``; a bad file shows its message in a modal and changes nothing."""
        from app.document import load

        try:
            doc = load(path)
        except Exception as exc:  # unreadable or invalid files come as DocumentError
            self.dialogs.message("Cannot open the document", load_problem(path, exc))
            return False
        problem = self.adopt_document(doc, path)
        if problem is not None:
            self.dialogs.message("Cannot open the document", problem)
            return False
        self.config.add_recent(path)
        self.autosave.offer_recovery(self.dialogs)
        return True

    def recover(self, rec: Path) -> bool:
        """Replace the document by the recovery file ``rec`` (kept dirty: not on disk yet);
        a recovery file that cannot be used is reported and changes nothing."""
        try:
            doc = autosave.read_recovery(rec)
        except Exception as exc:
            self.dialogs.message("Cannot recover", load_problem(rec, exc))
            return False
        problem = self.adopt_document(doc, self.state.path, dirty=True, source=rec)
        if problem is not None:
            self.dialogs.message("Cannot recover", problem)
            return False
        self.state.notify(f"Recovered from {rec.name}")
        return True

    def adopt_document(self, doc, path: Path | None, dirty: bool = False,
                       source: Path | None = None) -> str | None:
        """Make ``doc`` the edited document; returns why it cannot be, or None.

        A document that loads can still fail where the editor builds on it (the
        scene, the canonical text for undo: a value whose handles overflow).
        ``replace_document`` clears the undo history before it gets there, so
        the same construction is tried on a throw-away state first: a document
        that fails costs nothing of the one being edited.
        """
        try:
            EditorState(doc, path)
        except Exception as exc:
            return load_problem(source or path or "<document>", exc)
        self.state.replace_document(doc, path, dirty=dirty)
        self.viewport.reset_view()
        self.autosave.document_changed()
        return None

    def save(self, path: Path | None = None) -> bool:
        """Save to ``path`` (default: the document's); any failure becomes a message."""
        from app.document import save

        target = path or self.state.path
        if target is None:
            self.dialogs.save_file_as()
            return False
        try:
            save(self.state.doc, target)
        except Exception as exc:  # a document the saver refuses must not end the session
            reason = save_problem(exc, target)
            safe = self.autosave.rescue()
            self.state.notify(f"Cannot save {Path(target).name}: {reason}")
            self.dialogs.message("Cannot save", f"{target}: {reason}\n\n{safe}")
            return False
        old_path = self.state.path
        self.state.mark_saved(target)
        self.autosave.saved(old_path)
        self.config.add_recent(Path(target))
        self.state.notify(f"Saved {Path(target).name}")
        return True

    def request_quit(self) -> None:
        self.dialogs.guard_discard(self._confirm_quit)

    def _confirm_quit(self) -> None:
        self.quit_requested = True

    # -- shutdown ---------------------------------------------------------
    def remember(self, window_geometry: dict | None = None) -> None:
        """Write the config file (window size, layout version, overlays)."""
        if window_geometry is not None and _valid_size(list(window_geometry.get("size", []))):
            self.config.window = window_geometry
        self.config.overlays = dict(self.state.overlays)
        try:
            self.config.save(self.config_directory)
            self._write_layout()
        except Exception as exc:  # a read-only home must not stop the editor from quitting
            self._settings_failed(exc)

    def shutdown(self) -> None:
        self.dialogs.cancel_background()
        self.viewport.release()
        self.renderer.release()
        self._release_canvas()
        imgui.destroy_context(self.imgui_ctx)


# ---------------------------------------------------------------------------
# Launching (``inbetween edit``)
# ---------------------------------------------------------------------------

SETTLE_FRAMES = 6   # docking builds in frame 1, windows size themselves over the next ones


def _initial_state(file: str | None) -> tuple[EditorState | None, str | None]:
    """The state for FILE and why FILE could not be opened (None when it was).

    A file that cannot be read or is not a valid document still opens the
    editor, on a new untitled document (so a save cannot overwrite the file
    the user may want to repair), with the message shown in a dialog. Only
    FILE being a directory is an error of the command line: (None, message).
    """
    from app.document import load

    if file is None:
        return EditorState(doc_commands.new_document(), None), None
    path = Path(file)
    if path.is_dir():
        return None, f"{file} is a directory"
    if not path.exists():
        state = EditorState(doc_commands.new_document(), path)
        state.dirty = True  # nothing on disk yet: saving is needed
        return state, None
    try:
        return EditorState(load(path), path), None
    except Exception as exc:  # DocumentError, or where the editor builds on the document
        return EditorState(doc_commands.new_document(), None), load_problem(file, exc)


def _run_script(script: str, app: EditorApp, ui) -> None:
    """Execute a user script with the editor in scope (like Blender's --python)."""
    source = Path(script).read_text(encoding="utf-8")
    code = compile(source, script, "exec")
    exec(code, {"__name__": "__main__", "__file__": script, "app": app, "state": app.state,
                "ui": ui, "Path": Path})


def launch(args) -> int:
    from app.cli import error

    state, problem = _initial_state(args.file)
    if state is None:
        return error(problem)
    if args.frame is not None:
        state.set_frame(args.frame)
    if args.play:
        state.playing = True
    if args.python and not Path(args.python).is_file():
        return error(f"{args.python}: no such script")
    if args.headless:
        return _launch_headless(args, state, problem)
    return _launch_window(args, state, problem)


def _show_open_problem(app: EditorApp, problem: str | None) -> None:
    if problem is not None:
        app.dialogs.message("Cannot open the document", problem, first=True)


def _launch_headless(args, state: EditorState, problem: str | None) -> int:
    """Run the headless editor: settle, run the script, take the screenshot.

    A FILE that could not be opened is shown in its dialog (and in the
    screenshot, as a user would see it), then reported as the command's error
    (exit status 2): a batch job asked to work on that file did not. The script
    is not run then: it was written for that document.
    """
    from app.cli import error
    from app.editor.headless import HeadlessRunner, UIDriver
    from app.gl.context import GLUnavailable

    size = args.size or (1280, 720)
    try:
        runner = HeadlessRunner(size, scale=args.scale)
    except GLUnavailable as exc:
        return error(str(exc))
    app = EditorApp(runner.ctx, state, remember=False, ui_scale=1.0,
                    autosave_seconds=args.autosave)
    _show_open_problem(app, problem)
    ui = UIDriver(app, runner)
    try:
        ui.frames(args.frames or SETTLE_FRAMES)
        if args.python and problem is None:
            try:
                _run_script(args.python, app, ui)
            except Exception as exc:  # the user's script: show where it failed, then exit 2
                traceback.print_exc()
                return error(f"{args.python}: {describe(exc)}")
            ui.frames(2)
        if args.screenshot:
            try:
                runner.screenshot(args.screenshot)
            except Exception as exc:
                return error(write_problem(args.screenshot, exc))
            _say_written(args.screenshot)
    finally:
        app.shutdown()
        runner.release()
    return error(problem) if problem is not None else 0


def _say_written(path: str) -> None:
    if path != "-":  # the picture itself went to stdout
        print(f"wrote {path}")


def _launch_window(args, state: EditorState, problem: str | None) -> int:
    from app.cli import error
    from app.editor.platform import GlfwWindow, WindowUnavailable, run_window

    directory = None if args.no_config else config_dir()
    config = EditorConfig.load(directory)
    size = args.size or tuple(config.window.get("size", (1440, 900)))
    pos = config.window.get("pos") if args.size is None else None
    try:
        window = GlfwWindow(state.title, size, pos=tuple(pos) if pos else None,
                            maximized=bool(config.window.get("maximized")) and not args.size)
    except WindowUnavailable as exc:
        return error(f"{exc}; try --headless --screenshot OUT.png")
    app = EditorApp(window.ctx, state, config_directory=directory, remember=directory is not None,
                    ui_scale=window.content_scale, autosave_seconds=args.autosave)
    _show_open_problem(app, problem)
    frames_left = [args.frames or (SETTLE_FRAMES if args.screenshot else None)]
    script_done = [args.python is None]
    screenshot_failed: list[str] = []

    def frame(dt: float) -> bool:
        if window.should_close:
            window.cancel_close()
            app.request_quit()
        window.needs_swap = app.frame(dt, window.framebuffer, force=window.take_damage())
        window.set_title(state.title)
        if not script_done[0] and app.frame_count >= SETTLE_FRAMES:
            script_done[0] = True
            try:
                _run_script(args.python, app, None)
            except Exception as exc:  # the user's script; the editor stays open
                traceback.print_exc()
                app.dialogs.message("Script failed", f"{args.python}: {describe(exc)}")
        if frames_left[0] is not None:
            frames_left[0] -= 1
            if frames_left[0] <= 0:
                if args.screenshot:
                    try:
                        _save_window_screenshot(window, args.screenshot)
                    except Exception as exc:
                        screenshot_failed.append(write_problem(args.screenshot, exc))
                return False
        return not app.quit_requested

    def idle() -> bool:
        return not (state.playing or state.dragging or app.dialogs.render_job is not None
                    and not app.dialogs.render_job.finished) and frames_left[0] is None

    def survive(exc: Exception) -> bool:
        # Outside EditorApp.frame (window events, the title, the swap): same rule.
        app.internal_error("The window", exc)
        return True

    start_revision = state.revision
    try:
        with _signals_end_the_loop():
            run_window(window, frame, idle, on_error=survive)
    finally:
        if state.dirty and state.revision != start_revision and not app.quit_requested:
            # Leaving without the user's say (Ctrl+C, SIGTERM, a failure nothing could
            # contain): the latest work goes to the recovery file, offered next time.
            app.autosave.write_now()
        with contextlib.suppress(Exception):
            app.remember(window.geometry())
        if not state.dirty:
            app.autosave.discard()  # saved, or nothing was ever changed
        _end_frame_in_progress()
        app.shutdown()
        window.close()
    if screenshot_failed:
        return error(screenshot_failed[0])
    return 0


@contextlib.contextmanager
def _signals_end_the_loop():
    """SIGTERM and SIGHUP (a closed terminal) end the editor through Python's unwinding,
    so the ``finally`` above writes the recovery file; they would kill it outright."""
    import signal

    def leave(signum, _frame):
        raise SystemExit(128 + signum)

    previous = {}
    for name in ("SIGTERM", "SIGHUP"):
        number = getattr(signal, name, None)
        if number is not None:
            with contextlib.suppress(ValueError, OSError):  # not the main thread
                previous[number] = signal.signal(number, leave)
    try:
        yield
    finally:
        for number, handler in previous.items():
            with contextlib.suppress(ValueError, OSError, TypeError):
                signal.signal(number, handler)


def _save_window_screenshot(window, path: str) -> None:
    import numpy as np

    from app.editor.headless import write_image

    fbo = window.framebuffer
    w, h = fbo.size
    data = fbo.read(components=3, alignment=1)
    _ = window.ctx.error  # reading the default framebuffer may leave a GL error pending
    rgb = np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)[::-1]
    write_image(path, np.ascontiguousarray(rgb))
    _say_written(path)
