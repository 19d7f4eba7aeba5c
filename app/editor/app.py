"""The editor application: one frame of UI over an :class:`EditorState`.

``EditorApp.frame(dt, framebuffer)`` is the whole frame (input already in
ImGui's io): advance playback, autosave, draw the menu bar, the dock space and
every panel, then draw ImGui's output with our moderngl renderer. The window
(:mod:`app.editor.platform`) and the headless runner
(:mod:`app.editor.headless`) both call it, so screenshots and tests exercise
exactly what a user sees.
"""

from __future__ import annotations

import importlib
import inspect
import json
import os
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
        cfg = cls()
        if directory is None:
            return cfg
        try:
            data = json.loads((directory / "editor.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return cfg  # first run or a damaged file: defaults, never an error
        if not isinstance(data, dict):
            return cfg
        window = data.get("window")
        if isinstance(window, dict) and _valid_size(window.get("size")):
            cfg.window.update(window)
        if isinstance(data.get("recent"), list):
            cfg.recent = [str(p) for p in data["recent"] if isinstance(p, str)][:10]
        if isinstance(data.get("overlays"), dict):
            cfg.overlays = {str(k): bool(v) for k, v in data["overlays"].items()}
        if isinstance(data.get("layout_version"), int):
            cfg.layout_version = data["layout_version"]
        if isinstance(data.get("autosave_seconds"), int | float) and data["autosave_seconds"] > 0:
            cfg.autosave_seconds = float(data["autosave_seconds"])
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
        self.recent = [text] + [p for p in self.recent if p != text]
        del self.recent[10:]


def _valid_size(size: Any) -> bool:
    return (isinstance(size, list) and len(size) == 2
            and all(isinstance(v, int) and 200 <= v <= 16384 for v in size))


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
        if self.config_directory is not None:
            self.config_directory.mkdir(parents=True, exist_ok=True)
            io.set_ini_filename(str(self.config_directory / "layout.ini"))
        else:
            io.set_ini_filename(None)
        self._layout_needs_build = self.config.layout_version != LAYOUT_VERSION or not (
            self.config_directory is not None and (self.config_directory / "layout.ini").exists()
        )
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
        drawn again (the framebuffer still holds it; a window skips its swap).
        """
        imgui.set_current_context(self.imgui_ctx)
        self.state.advance_playback(dt)
        self.autosave.tick(dt)
        self.dialogs.poll_background()
        imgui.new_frame()
        self.state.ui_rects.clear()
        self._handle_global_shortcuts()
        menus.draw_main_menu(self)
        self._draw_status_bar()
        self._draw_dockspace()
        self._draw_panels()
        self.dialogs.draw()
        if self.show_help:
            self.show_help = help_window.draw(self.state, self.show_help)
        if self.show_metrics:
            self.show_metrics = imgui.show_metrics_window(self.show_metrics) or False
        imgui.render()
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
        self.frame_count += 1
        return drawn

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
                self._guarded(name, contents[name])
            imgui.end()

    def _guarded(self, name: str, draw) -> None:
        """Draw a panel; a bug in it costs that panel one frame, not the user's work.

        The exception is reported on stderr and in the status bar, a drag in
        progress is cancelled, and ImGui's begin/end stack is repaired.
        ``raise_errors`` (tests) lets it propagate instead.
        """
        if self.raise_errors:
            draw()
            return
        saved = imgui.internal.ErrorRecoveryState()
        imgui.internal.error_recovery_store_state(saved)
        try:
            draw()
        except Exception as exc:
            import traceback

            traceback.print_exc()
            io = imgui.get_io()
            asserting = io.config_error_recovery_enable_assert
            io.config_error_recovery_enable_assert = False  # repair quietly, don't raise
            try:
                imgui.internal.error_recovery_try_to_recover_state(saved)
            finally:
                io.config_error_recovery_enable_assert = asserting
            if self.state.dragging:
                self.state.cancel_drag()
            self.state.notify(f"{name}: internal error ({type(exc).__name__}: {exc})")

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
                    imgui.text_disabled(status)
                if state.messages:
                    imgui.separator()
                    imgui.text_disabled(state.messages[-1])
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
        from app.document import DocumentError, load

        try:
            doc = load(path)
        except DocumentError as exc:  # unreadable files come as DocumentError too
            self.dialogs.message("Cannot open the document", str(exc))
            return False
        self.state.replace_document(doc, path)
        self.viewport.reset_view()
        self.config.add_recent(path)
        self.autosave.document_changed()
        self.autosave.offer_recovery(self.dialogs)
        return True

    def save(self, path: Path | None = None) -> bool:
        from app.document import save

        target = path or self.state.path
        if target is None:
            self.dialogs.save_file_as()
            return False
        try:
            save(self.state.doc, target)
        except OSError as exc:
            self.dialogs.message("Cannot save", f"{target}: {exc.strerror or exc}")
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
            if self.config_directory is not None:
                imgui.save_ini_settings_to_disk(str(self.config_directory / "layout.ini"))
        except OSError:
            pass  # a read-only home must not stop the editor from quitting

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
    """The state for FILE; (None, message) when it cannot be opened."""
    from app.document import DocumentError, load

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
    except DocumentError as exc:
        return None, str(exc)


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
        return _launch_headless(args, state)
    return _launch_window(args, state)


def _launch_headless(args, state: EditorState) -> int:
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
    ui = UIDriver(app, runner)
    try:
        ui.frames(args.frames or SETTLE_FRAMES)
        if args.python:
            try:
                _run_script(args.python, app, ui)
            except Exception as exc:  # the user's script: show where it failed, then exit 2
                import traceback

                traceback.print_exc()
                return error(f"{args.python}: {type(exc).__name__}: {exc}")
            ui.frames(2)
        if args.screenshot:
            try:
                runner.screenshot(args.screenshot)
            except OSError as exc:
                return error(f"{args.screenshot}: cannot write: {exc.strerror or exc}")
            print(f"wrote {args.screenshot}")
    finally:
        app.shutdown()
        runner.release()
    return 0


def _launch_window(args, state: EditorState) -> int:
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
    frames_left = [args.frames or (SETTLE_FRAMES if args.screenshot else None)]
    script_done = [args.python is None]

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
                import traceback

                traceback.print_exc()
                app.dialogs.message("Script failed", f"{args.python}: {type(exc).__name__}: "
                                                     f"{exc}")
        if frames_left[0] is not None:
            frames_left[0] -= 1
            if frames_left[0] <= 0:
                if args.screenshot:
                    _save_window_screenshot(window, args.screenshot)
                return False
        return not app.quit_requested

    def idle() -> bool:
        return not (state.playing or state.dragging or app.dialogs.render_job is not None
                    and not app.dialogs.render_job.finished) and frames_left[0] is None

    try:
        run_window(window, frame, idle)
    finally:
        app.remember(window.geometry())
        if not state.dirty:
            app.autosave.discard()  # saved, or nothing was ever changed
        app.shutdown()
        window.close()
    return 0


def _save_window_screenshot(window, path: str) -> None:
    from PIL import Image

    fbo = window.framebuffer
    w, h = fbo.size
    data = fbo.read(components=3, alignment=1)
    _ = window.ctx.error  # reading the default framebuffer may leave a GL error pending
    Image.frombytes("RGB", (w, h), data).transpose(Image.FLIP_TOP_BOTTOM).save(path)
    print(f"wrote {path}")
