"""Dialogs drawn with ImGui: file browser, messages, confirm-discard, recovery, render.

Modal dialogs wait in a queue and show one at a time, so a message raised
while another dialog is open (a bad file picked in the Open dialog) appears
right after it. The Render window is not modal: rendering runs in a
background thread with its own headless GL context while the user works on.

Dialogs reach the editor through :class:`~app.editor.actions.Actions` (save,
open, recover), never by importing the application that draws them.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from imgui_bundle import imgui

from app.editor.actions import Actions
from app.editor.wording import printable
from app.render.frames import RenderFailed, render_frames

BUTTON_WIDTH = 110.0


def _buttons(*labels: str, record=None) -> str | None:
    """A row of equal buttons right-aligned; returns the clicked label."""
    style = imgui.get_style()
    total = len(labels) * BUTTON_WIDTH + (len(labels) - 1) * style.item_spacing.x
    avail = imgui.get_content_region_avail().x
    if avail > total:
        imgui.set_cursor_pos_x(imgui.get_cursor_pos_x() + avail - total)
    clicked = None
    for i, label in enumerate(labels):
        if i:
            imgui.same_line()
        if imgui.button(label, imgui.ImVec2(BUTTON_WIDTH, 0)):
            clicked = label
        if record is not None:
            record(f"button:{label.split('##')[0]}")
    return clicked


class Dialog:
    """One modal: ``draw`` returns True when it is finished; subclasses set ``title``."""

    def draw(self, dialogs: Dialogs) -> bool:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass
class Message(Dialog):
    title: str
    text: str

    def draw(self, dialogs: Dialogs) -> bool:
        imgui.push_text_wrap_pos(imgui.get_font_size() * 36)
        imgui.text_wrapped(printable(self.text))
        imgui.pop_text_wrap_pos()
        imgui.spacing()
        if imgui.is_key_pressed(imgui.Key.enter) or imgui.is_key_pressed(imgui.Key.escape):
            return True
        return _buttons("OK", record=dialogs.record) == "OK"


@dataclass
class ConfirmDiscard(Dialog):
    then: Callable[[], None]
    title: str = "Unsaved changes"

    def draw(self, dialogs: Dialogs) -> bool:
        state = dialogs.actions.state
        name = state.path.name if state.path else "the untitled document"
        imgui.text(printable(f"Save the changes to {name} first?"))
        imgui.text_disabled("Your changes are lost if you don't save them.")
        imgui.spacing()
        choice = _buttons("Save", "Don't Save", "Cancel", record=dialogs.record)
        if imgui.is_key_pressed(imgui.Key.escape):
            choice = "Cancel"
        if choice == "Save":
            if state.path is None:
                dialogs.save_file_as(after=self.then)
            elif dialogs.actions.save():
                self.then()
            return True
        if choice == "Don't Save":
            dialogs.actions.discard_recovery()
            self.then()
            return True
        return choice == "Cancel"


@dataclass
class OfferRecovery(Dialog):
    recovery: Path
    title: str = "Recover unsaved work"

    def draw(self, dialogs: Dialogs) -> bool:
        state = dialogs.actions.state
        try:
            stamp = time.strftime("%Y-%m-%d %H:%M:%S",
                                  time.localtime(self.recovery.stat().st_mtime))
        except OSError:
            stamp = "an earlier session"
        name = state.path.name if state.path else "an untitled document"
        imgui.text(printable(f"Unsaved changes to {name} were autosaved at {stamp}."))
        imgui.text_disabled(printable(str(self.recovery)))
        imgui.text("Recover them? (Undo history is not recovered.)")
        imgui.spacing()
        choice = _buttons("Recover", "Discard", "Not Now", record=dialogs.record)
        if choice == "Recover":
            dialogs.actions.recover(self.recovery)  # a bad file is reported in its own dialog
            return True
        if choice == "Discard":
            dialogs.actions.discard_recovery(self.recovery)
            return True
        return choice == "Not Now"


@dataclass
class FileBrowser(Dialog):
    """Pick a file: folders and ``.json`` files of a directory, or a typed path."""

    mode: str                              # "open" | "save" | "export"
    on_pick: Callable[[Path], None]
    directory: Path = field(default_factory=Path.cwd)
    name: str = ""
    title: str = "Open"
    _entries: list[tuple[str, bool]] | None = None
    _focus_name: bool = True
    # Shown name -> real name, for files whose names are not UTF-8 (shown escaped).
    _real_names: dict[str, str] = field(default_factory=dict)

    def _list(self) -> list[tuple[str, bool]]:
        if self._entries is None:
            try:
                items = list(os.scandir(self.directory))
            except OSError:
                items = []
            dirs = sorted((e.name for e in items if e.is_dir() and not e.name.startswith(".")),
                          key=str.lower)
            files = sorted((e.name for e in items if e.is_file() and e.name.endswith(".json")
                            and not e.name.endswith(".recovery.json")), key=str.lower)
            self._entries = [(d, True) for d in dirs] + [(f, False) for f in files]
        return self._entries

    def _cd(self, path: Path) -> None:
        self.directory = path.resolve()
        self._entries = None

    def draw(self, dialogs: Dialogs) -> bool:
        em = imgui.get_font_size()
        if imgui.button("Up"):
            self._cd(self.directory.parent)
        imgui.same_line()
        imgui.text(printable(str(self.directory)))
        picked = self._draw_entries(em)
        imgui.set_next_item_width(em * 34)
        if self._focus_name:
            imgui.set_keyboard_focus_here()
            self._focus_name = False
        entered, self.name = imgui.input_text_with_hint(
            "##name", "file name or path", self.name,
            imgui.InputTextFlags_.enter_returns_true.value)
        dialogs.record("dialog:file/name")
        imgui.spacing()
        ok_label = {"open": "Open", "save": "Save", "export": "Export"}[self.mode]
        choice = _buttons(ok_label, "Cancel", record=dialogs.record)
        if imgui.is_key_pressed(imgui.Key.escape) or choice == "Cancel":
            return True
        if (choice == ok_label or entered) and self.name.strip():
            picked = self._typed_path()
        return picked is not None and self._pick(picked)

    def _draw_entries(self, em: float) -> Path | None:
        """The folder's list: a click picks a name (or enters a folder), a double click
        a file; returns the file double-clicked."""
        picked = None
        if imgui.begin_child("##files", imgui.ImVec2(em * 34, em * 18),
                             imgui.ChildFlags_.borders.value):
            for entry, is_dir in self._list():
                shown = printable(entry)
                label = f"[{shown}]" if is_dir else shown
                clicked, _ = imgui.selectable(label, shown == self.name and not is_dir,
                                              imgui.SelectableFlags_.allow_double_click.value)
                if not clicked:
                    continue
                if is_dir:
                    self._cd(self.directory / entry)
                    break
                self.name = shown
                self._real_names[shown] = entry
                if imgui.is_mouse_double_clicked(0):
                    picked = self.directory / entry
        imgui.end_child()
        return picked

    def _typed_path(self) -> Path:
        """The typed name or path (a name shown escaped stands for its real name)."""
        typed = self.name.strip()
        path = Path(os.path.expanduser(self._real_names.get(typed, typed)))
        return path if path.is_absolute() else self.directory / path

    def _pick(self, picked: Path) -> bool:
        """Use ``picked``; True when the dialog is done (a folder is entered instead)."""
        if picked.is_dir():
            self._cd(picked)
            self.name = ""
            return False
        if self.mode != "open" and picked.suffix == "":
            picked = picked.with_suffix(".json")
        self.on_pick(picked)
        return True


# ---------------------------------------------------------------------------
# Rendering in the background
# ---------------------------------------------------------------------------

@dataclass
class RenderSettings:
    directory: str = "out/render"
    first: int = 1
    last: int = 48
    width: int = 1280
    height: int = 720
    overlays: dict[str, bool] = field(default_factory=dict)
    gif: bool = False


class RenderJob:
    """Renders a snapshot of the document to PNG files on a worker thread.

    The worker owns a separate headless GL context: GL contexts belong to one
    thread, and the editor's own keeps drawing the UI meanwhile. Progress is
    read by the UI each frame; ``cancel()`` stops after the current frame.
    """

    def __init__(self, doc, settings: RenderSettings, base_dir: Path | None,
                 source: str | None = None) -> None:
        self.doc = doc.copy()  # the user may keep editing while this renders
        self.settings = settings
        self.base_dir = base_dir
        self.source = source  # the document's name in messages about its content
        self.total = max(settings.last - settings.first + 1, 0)
        self.done = 0
        self.error: str | None = None
        self.finished = False
        self.reported = False
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, name="inbetween-render", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    def join(self, timeout: float | None = None) -> None:
        self._thread.join(timeout)

    def _run(self) -> None:
        try:
            self._render()
        except RenderFailed as exc:  # the same one line `inbetween render` prints
            self.error = str(exc)
        except Exception as exc:  # shown in the Render window, never a crash
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self.finished = True

    def _render(self) -> None:
        import io

        from app.gl.context import create_headless_context

        s = self.settings
        out = Path(s.directory)
        out.mkdir(parents=True, exist_ok=True)
        frames = range(s.first, s.last + 1)
        ctx = create_headless_context()

        def keep_going(done: int) -> bool:
            self.done = done
            return not self._cancel.is_set()

        try:
            # the same code as `inbetween render`: PNG names, shared GIF palette, encoding
            render_frames(ctx, self.doc, self.base_dir, frames, (int(s.width), int(s.height)),
                          {k for k, v in s.overlays.items() if v}, out=out,
                          gif=out / "animation.gif" if s.gif else None,
                          progress_stream=io.StringIO(), keep_going=keep_going,
                          source=self.source)
        finally:
            ctx.release()


# ---------------------------------------------------------------------------
# The dialog manager
# ---------------------------------------------------------------------------

class Dialogs:
    def __init__(self, actions: Actions) -> None:
        self.actions = actions
        self.queue: list[Dialog] = []
        self._opened: Dialog | None = None
        self._shown = False
        self._serial = 0
        self._ids: dict[int, str] = {}
        self.render_settings = RenderSettings()
        self.render_job: RenderJob | None = None
        self.show_render = False

    # -- queries --------------------------------------------------------------
    @property
    def modal_open(self) -> bool:
        return bool(self.queue)

    @property
    def current(self) -> Dialog | None:
        return self.queue[0] if self.queue else None

    def record(self, name: str) -> None:
        self.actions.state.record_item(name)

    # -- requests -------------------------------------------------------------
    def push(self, dialog: Dialog) -> None:
        self.queue.append(dialog)

    def message(self, title: str, text: str, first: bool = False) -> None:
        """Queue a message; ``first`` puts it before the others (only before the first
        frame: a dialog already on screen must not be displaced)."""
        if first:
            self.queue.insert(0, Message(title, text))
        else:
            self.push(Message(title, text))

    def guard_discard(self, then: Callable[[], None]) -> None:
        """Run ``then`` now, or after the user agreed to lose or save unsaved work."""
        if self.actions.state.dirty:
            self.push(ConfirmDiscard(then))
        else:
            then()

    def _start_dir(self) -> Path:
        path = self.actions.state.path
        return path.resolve().parent if path is not None else Path.cwd()

    def open_file(self) -> None:
        self.push(FileBrowser("open", self.actions.open_document, self._start_dir(),
                              title="Open Document"))

    def save_file_as(self, after: Callable[[], None] | None = None) -> None:
        def pick(path: Path) -> None:
            if self.actions.save(path) and after is not None:
                after()

        path = self.actions.state.path
        self.push(FileBrowser("save", pick, self._start_dir(),
                              name=path.name if path else "untitled.json",
                              title="Save Document As"))

    def export_keyframes(self) -> None:
        stem = self.actions.state.path.stem if self.actions.state.path else "untitled"
        self.push(FileBrowser("export", self._export, self._start_dir(),
                              name=f"{stem}.baked.json", title="Export Keyframe JSON"))

    def _export(self, path: Path) -> None:
        from app.interchange.baked import write_baked

        try:
            write_baked(self.actions.state.doc, path)
        except Exception as exc:  # any failure becomes a message, the editor goes on
            self.message("Export failed", f"{path}: {exc}")
            return
        self.actions.state.notify(f"Exported baked keyframes to {path.name}")

    def offer_recovery(self, recovery: Path) -> None:
        if not any(isinstance(d, OfferRecovery) for d in self.queue):
            self.push(OfferRecovery(recovery))

    def open_render(self) -> None:
        doc = self.actions.state.doc
        s = self.render_settings
        if self.render_job is None:
            s.first, s.last = int(doc.frame_start), int(doc.frame_end)
            # A render is the finished picture unless overlays are asked for.
            s.overlays = {k: False for k in self.actions.state.overlays}
            if self.actions.state.path is not None:
                s.directory = printable(str(Path("out") / self.actions.state.path.stem))
        self.show_render = True

    def start_render(self) -> None:
        if self.render_job is not None and not self.render_job.finished:
            return
        path = self.actions.state.path
        base = path.resolve().parent if path is not None else None
        self.render_job = RenderJob(self.actions.state.doc, self.render_settings, base,
                                    source=str(path) if path is not None else None)
        self.render_job.start()

    def poll_background(self) -> None:
        """Report a render that ended since the last frame (once)."""
        job = self.render_job
        if job is None or not job.finished or job.reported:
            return
        job.reported = True
        if job.error:
            self.message("Render failed", job.error)
        elif job.cancelled:
            self.actions.state.notify(f"Render cancelled after {job.done} frame(s)")
        else:
            self.actions.state.notify(f"Rendered {job.done} frame(s) to {job.settings.directory}")

    def cancel_background(self) -> None:
        if self.render_job is not None:
            self.render_job.cancel()
            self.render_job.join(5.0)

    # -- drawing ------------------------------------------------------------
    def _popup_id(self, dialog: Dialog) -> str:
        key = id(dialog)
        if key not in self._ids:
            self._serial += 1
            self._ids = {key: f"{dialog.title}##dialog{self._serial}"}
        return self._ids[key]

    def draw(self) -> None:
        if self.show_render:
            self._draw_render_window()
        dialog = self.current
        if dialog is None:
            return
        popup = self._popup_id(dialog)
        if self._opened is not dialog:
            imgui.open_popup(popup)
            self._opened = dialog
            self._shown = False
        vp = imgui.get_main_viewport()
        imgui.set_next_window_pos(vp.get_center(), imgui.Cond_.appearing, imgui.ImVec2(0.5, 0.5))
        flags = int(imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_saved_settings)
        if imgui.begin_popup_modal(popup, None, flags)[0]:
            self._shown = True
            pos, size = imgui.get_window_pos(), imgui.get_window_size()
            self.actions.state.record_rect("dialog", pos.x, pos.y, pos.x + size.x, pos.y + size.y)
            result: list[bool] = []
            # A dialog that fails would fail again every frame and, being modal, lock
            # the editor: it is closed, and the failure reported in a dialog of its own.
            drawn = self.actions.contain(f"The {dialog.title} dialog",
                                     lambda: result.append(dialog.draw(self)))
            finished = not drawn or result[0]
            if finished:
                imgui.close_current_popup()
                if self.queue and self.queue[0] is dialog:
                    self.queue.pop(0)
                self._opened = None
            imgui.end_popup()
        elif self._shown:
            # Closed by ImGui itself (never expected with no close button): drop it.
            self.queue.pop(0)
            self._opened = None
        else:
            self._opened = None  # the open request did not take (a menu was closing): retry

    def _draw_render_window(self) -> None:
        s = self.render_settings
        job = self.render_job
        busy = job is not None and not job.finished
        em = imgui.get_font_size()
        imgui.set_next_window_size(imgui.ImVec2(em * 26, 0), imgui.Cond_.appearing)
        vp = imgui.get_main_viewport()
        imgui.set_next_window_pos(vp.get_center(), imgui.Cond_.appearing, imgui.ImVec2(0.5, 0.5))
        opened, self.show_render = imgui.begin(
            "Render", self.show_render,
            int(imgui.WindowFlags_.no_docking | imgui.WindowFlags_.always_auto_resize))
        if opened:
            imgui.begin_disabled(busy)
            imgui.set_next_item_width(em * 16)
            _, s.directory = imgui.input_text("Output folder", s.directory)
            imgui.set_next_item_width(em * 16)
            _, (s.first, s.last) = _pair(imgui.input_int2("Frames", [s.first, s.last]))
            imgui.set_next_item_width(em * 16)
            _, (s.width, s.height) = _pair(imgui.input_int2("Size", [s.width, s.height]))
            s.width, s.height = max(16, min(s.width, 8192)), max(16, min(s.height, 8192))
            imgui.text("Overlays")
            for name in s.overlays:
                imgui.same_line()
                _, s.overlays[name] = imgui.checkbox(name, s.overlays[name])
            _, s.gif = imgui.checkbox("Also write an animated GIF", s.gif)
            imgui.end_disabled()
            imgui.separator()
            if job is not None:
                self._draw_progress(job)
            self._draw_render_buttons(job, busy)
        imgui.end()

    def _draw_progress(self, job: RenderJob) -> None:
        fraction = job.done / job.total if job.total else 1.0
        label = f"{job.done} / {job.total} frames"
        if job.finished:
            label += " (cancelled)" if job.cancelled else \
                (" (failed)" if job.error else " done")
        imgui.progress_bar(fraction, imgui.ImVec2(-1, 0), label)
        if job.finished and job.done and not job.error:
            imgui.text_disabled(f"Written to {Path(self.render_settings.directory).resolve()}")

    def _draw_render_buttons(self, job: RenderJob | None, busy: bool) -> None:
        if busy:
            if _buttons("Cancel", record=self.record) == "Cancel":
                job.cancel()
            return
        choice = _buttons("Render", "Close", record=self.record)
        if choice == "Render":
            s = self.render_settings
            if s.last < s.first:
                self.message("Nothing to render", "The last frame is before the first.")
            else:
                self.start_render()
        elif choice == "Close":
            self.show_render = False


def _pair(result):
    changed, values = result
    return changed, (int(values[0]), int(values[1]))

