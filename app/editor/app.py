"""The editor application: one frame of UI over an :class:`EditorState`.

``EditorApp.frame(dt, framebuffer)`` is the whole frame (input already in
ImGui's io): advance playback, autosave, draw the menu bar, the dock space and
every panel, then draw ImGui's output with our moderngl renderer. The window
(:mod:`app.editor.platform`) and the headless runner
(:mod:`app.editor.headless`) both call it, so screenshots and tests exercise
exactly what a user sees; :mod:`app.editor.launch` starts either.

The menus and dialogs reach the application through the
:class:`~app.editor.actions.Actions` it builds here (commands named by the
shortcut table), so they never import this module.

The frame loop never dies with unsaved work: an exception anywhere in a frame
(a panel, a menu action, a save, a dialog, the renderer) costs that part one
frame. The document goes to the recovery file first, then the error is shown
in a modal and on stderr, and the loop goes on (see :meth:`EditorApp.contain`).
"""

from __future__ import annotations

import contextlib
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from imgui_bundle import imgui

from app.editor import (
    autosave,
    dialogs,
    dope_sheet,
    edits,
    graph_editor,
    menus,
    outliner,
    properties,
    sound,
)
from app.editor import help as help_window
from app.editor.actions import Actions, View
from app.editor.imgui_renderer import ImGuiRenderer
from app.editor.layout import DOCKSPACE_NAME, LAYOUT_VERSION, PANELS, build_default_layout
from app.editor.settings import EditorConfig, read_layout, valid_size, write_layout
from app.editor.shortcuts import global_shortcuts, pressed
from app.editor.state import EditorState
from app.editor.theme import apply_theme, load_fonts
from app.editor.viewport import Viewport
from app.editor.wording import describe, load_problem, printable, reason, save_problem

#: UI frames before the editor looks as it will: docking builds in frame 1, windows
#: size themselves over the next ones (screenshots and scripts wait for them).
SETTLE_FRAMES = 6


# ---------------------------------------------------------------------------
# Failures: how ImGui is put back together after one
# ---------------------------------------------------------------------------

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


def end_frame_in_progress() -> None:
    """End an ImGui frame a failure left open, so the next ``new_frame`` is legal."""
    with _imgui_recovering(), contextlib.suppress(Exception):
        if imgui.get_current_context().within_frame_scope:
            imgui.end_frame()


# ---------------------------------------------------------------------------
# The application
# ---------------------------------------------------------------------------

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
        layout = read_layout(self.config_directory)
        if layout is not None:
            imgui.load_ini_settings_from_memory(layout)
        self._layout_needs_build = self.config.layout_version != LAYOUT_VERSION or layout is None
        self.ui_scale = ui_scale
        load_fonts()
        apply_theme(ui_scale)
        self.renderer = ImGuiRenderer(ctx)
        self.viewport = Viewport(ctx, self.renderer)
        self.view = View({name: True for name in PANELS})
        self.actions = self._actions()
        self.dialogs = dialogs.Dialogs(self.actions)
        interval = autosave_seconds if autosave_seconds is not None else \
            self.config.autosave_seconds
        self.autosave = autosave.Autosave(state, interval, cache_directory=cache_directory)
        self.quit_requested = False
        self.raise_errors = False
        self.frame_count = 0
        # None: draw a window's UI offscreen, then copy it (see _ui_target); True or
        # False forces one way for any framebuffer.
        self.offscreen_ui: bool | None = None
        self._canvas = None
        self._canvas_new = False
        self.autosave.offer_recovery(self.dialogs)

    # -- what menus, dialogs and shortcuts can ask for --------------------------
    def _actions(self) -> Actions:
        return Actions(self.state, self.view, self._commands(),
                       recent=lambda: self.config.recent,
                       open_document=self.open_document,
                       open_recent=self.open_recent,
                       save=self.save,
                       recover=self.recover,
                       discard_recovery=lambda path=None: self.autosave.discard(path),
                       contain=self.contain)

    def _commands(self) -> dict[str, Callable[[], None]]:
        """The handler of every command of the shortcut table (and the menu-only ones).

        The dialogs are made after the actions they are given: handlers look them up
        when they run.
        """
        state = self.state
        return {
            "new": lambda: self.dialogs.guard_discard(self.new_document),
            "open": lambda: self.dialogs.guard_discard(self.dialogs.open_file),
            "save": lambda: self.save(),
            "save_as": lambda: self.dialogs.save_file_as(),
            "export": lambda: self.dialogs.export_keyframes(),
            "render": lambda: self.dialogs.open_render(),
            "quit": self.request_quit,
            "undo": state.undo,
            "redo": state.redo,
            "redo_alt": state.redo,
            "history": self._show_history,
            "play": state.toggle_playback,
            "prev_frame": lambda: state.set_frame(state.frame - 1),
            "next_frame": lambda: state.set_frame(state.frame + 1),
            "first_frame": lambda: state.set_frame(state.doc.frame_start),
            "last_frame": lambda: state.set_frame(state.doc.frame_end),
            "help": self._toggle_help,
            "frame_all": self._frame_all,
            "reset_layout": self.reset_layout,
        }

    def _show_history(self) -> None:
        self.view.panels["History"] = True
        imgui.set_window_focus("History")

    def _toggle_help(self) -> None:
        self.view.help = not self.view.help

    def _frame_all(self) -> None:
        self.viewport.frame_all_next = True

    # -- the layout file (~/.config/inbetween/layout.ini) ----------------------
    def _write_layout(self) -> None:
        if self.config_directory is None:
            return
        imgui.set_current_context(self.imgui_ctx)
        write_layout(self.config_directory, imgui.save_ini_settings_to_memory())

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
        message = f"Cannot save the editor settings in {self.config_directory}: {reason(exc)}"
        if message == self._settings_error:
            return
        self._settings_error = message
        self.state.notify(message)
        print(f"inbetween: warning: {message}", file=sys.stderr)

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
            end_frame_in_progress()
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
        self.contain("The main menu", lambda: menus.draw_main_menu(self.actions))
        self.contain("The status bar", self._draw_status_bar)
        self.contain("The dock space", self._draw_dockspace)
        self._draw_panels()
        # After the panels: a scrub they made this frame is heard this frame.
        self.contain("The sound", lambda: sound.follow(self.state))
        if self.view.help:
            self.contain("The Help window", self._draw_help)
        if self.view.metrics:
            self.view.metrics = imgui.show_metrics_window(self.view.metrics) or False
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
        self.view.help = help_window.draw(self.state, self.view.help)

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
            build_default_layout(dock_id)
            self.config.layout_version = LAYOUT_VERSION
            self._layout_needs_build = False
        # The host window's background lies under the docked panels, which cover it:
        # a transparent one is skipped by ImGui (a whole screen less to fill per frame
        # on a software rasterizer). Empty areas show the framebuffer's clear colour.
        imgui.push_style_color(imgui.Col_.window_bg, imgui.ImVec4(0, 0, 0, 0))
        imgui.dock_space_over_viewport(dock_id, imgui.get_main_viewport())
        imgui.pop_style_color()

    def reset_layout(self) -> None:
        """The default arrangement again, every panel shown (View > Reset Layout)."""
        self._layout_needs_build = True
        for name in self.view.panels:
            self.view.panels[name] = True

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
            "Graph Editor": lambda: graph_editor.draw(self.state),
            "Timeline": lambda: dope_sheet.draw(self.state),
            "Properties": lambda: properties.draw(self.state),
            "Outliner": lambda: outliner.draw(self.state),
            "History": lambda: menus.draw_history_list(self.state),
        }
        for name in PANELS:
            if not self.view.panels[name]:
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
                    imgui.text_disabled(printable(status))
                if state.messages:
                    imgui.separator()
                    imgui.text_disabled(printable(state.messages[-1]))
                imgui.end_menu_bar()
        imgui.end()

    # -- global shortcuts -----------------------------------------------------
    def _handle_global_shortcuts(self) -> None:
        io = imgui.get_io()
        if io.want_text_input or self.dialogs.modal_open:
            return
        for sc in global_shortcuts():
            if pressed(sc.chord):
                self.actions.run(sc.action)

    # -- documents ------------------------------------------------------------
    def new_document(self) -> None:
        self.state.replace_document(edits.new_document(), None)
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

    def open_recent(self, path: Path) -> None:
        """Open ``path`` once unsaved changes are saved or given up (File > Open Recent)."""
        self.dialogs.guard_discard(lambda: self.open_document(path))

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
            why = save_problem(exc, target)
            safe = self.autosave.rescue()
            self.state.notify(f"Cannot save {Path(target).name}: {why}")
            self.dialogs.message("Cannot save", f"{target}: {why}\n\n{safe}")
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
        if window_geometry is not None and valid_size(list(window_geometry.get("size", []))):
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
        sound.release(self.state)
        self.renderer.release()
        self._release_canvas()
        imgui.destroy_context(self.imgui_ctx)


