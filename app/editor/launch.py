"""Starting the editor on a document: in a window, or headless (screenshots, scripts).

:mod:`app.commands.edit` turns the command line into :class:`LaunchOptions`
and prints a :class:`LaunchError` as its one-line error; this module knows
neither argparse nor that error format. A session ends either way with the
user's work safe: a window closed without the user's say (Ctrl+C, SIGTERM, a
failure nothing could contain) leaves the latest edits in the recovery file.
"""

from __future__ import annotations

import contextlib
import traceback
from dataclasses import dataclass
from pathlib import Path

from app.editor import edits
from app.editor.app import SETTLE_FRAMES, EditorApp, end_frame_in_progress
from app.editor.headless import HeadlessRunner, UIDriver, write_image
from app.editor.settings import EditorConfig, config_dir
from app.editor.state import EditorState
from app.editor.wording import describe, load_problem, write_problem


class LaunchError(Exception):
    """Why the editor could not do what it was started for, in one line."""


@dataclass(frozen=True)
class LaunchOptions:
    """How a session runs (what ``inbetween edit`` was asked for)."""

    size: tuple[int, int] | None = None  # UI pixels: headless 1280x720, window: remembered
    scale: float = 1.0                   # headless: framebuffer pixels per UI pixel
    frames: int | None = None            # UI frames before the screenshot / the end
    script: str | None = None            # a Python script run once the layout settled
    screenshot: str | None = None        # where the picture of the editor goes ("-": stdout)
    autosave: float | None = None        # seconds between autosaves (None: the config's)
    remember: bool = True                # window: read and write ~/.config/inbetween


def initial_state(file: str | None) -> tuple[EditorState, str | None]:
    """The state for FILE and why FILE could not be opened (None when it was).

    A file that cannot be read or is not a valid document still opens the
    editor, on a new untitled document (so a save cannot overwrite the file
    the user may want to repair), with the message shown in a dialog. Only
    FILE being a directory is a :class:`LaunchError`.
    """
    from app.document import load

    if file is None:
        return EditorState(edits.new_document(), None), None
    path = Path(file)
    if path.is_dir():
        raise LaunchError(f"{file} is a directory")
    if not path.exists():
        state = EditorState(edits.new_document(), path)
        state.dirty = True  # nothing on disk yet: saving is needed
        return state, None
    try:
        return EditorState(load(path), path), None
    except Exception as exc:  # DocumentError, or where the editor builds on the document
        return EditorState(edits.new_document(), None), load_problem(file, exc)


def run_script(script: str, app: EditorApp, ui) -> None:
    """Execute a user script with the editor in scope (like Blender's --python)."""
    source = Path(script).read_text(encoding="utf-8")
    code = compile(source, script, "exec")
    exec(code, {"__name__": "__main__", "__file__": script, "app": app, "state": app.state,
                "ui": ui, "Path": Path})


def _show_open_problem(app: EditorApp, problem: str | None) -> None:
    if problem is not None:
        app.dialogs.message("Cannot open the document", problem, first=True)


def _say_written(path: str) -> None:
    if path != "-":  # the picture itself went to stdout
        print(f"wrote {path}")


# ---------------------------------------------------------------------------
# Headless
# ---------------------------------------------------------------------------

def launch_headless(state: EditorState, problem: str | None, options: LaunchOptions) -> None:
    """Run the headless editor: settle, run the script, take the screenshot.

    A FILE that could not be opened (``problem``) is shown in its dialog (and
    in the screenshot, as a user would see it), then raised as the
    :class:`LaunchError`: a batch job asked to work on that file did not. The
    script is not run then: it was written for that document. Raises
    :class:`app.gl.context.GLUnavailable` when there is no EGL.
    """
    runner = HeadlessRunner(options.size or (1280, 720), scale=options.scale)
    app = EditorApp(runner.ctx, state, remember=False, ui_scale=1.0,
                    autosave_seconds=options.autosave)
    _show_open_problem(app, problem)
    ui = UIDriver(app, runner)
    try:
        ui.frames(options.frames or SETTLE_FRAMES)
        if options.script and problem is None:
            try:
                run_script(options.script, app, ui)
            except Exception as exc:  # the user's script: show where it failed, then fail
                traceback.print_exc()
                raise LaunchError(f"{options.script}: {describe(exc)}") from exc
            ui.frames(2)
        if options.screenshot:
            try:
                runner.screenshot(options.screenshot)
            except Exception as exc:
                raise LaunchError(write_problem(options.screenshot, exc)) from exc
            _say_written(options.screenshot)
    finally:
        app.shutdown()
        runner.release()
    if problem is not None:
        raise LaunchError(problem)


# ---------------------------------------------------------------------------
# In a window
# ---------------------------------------------------------------------------

def launch_window(state: EditorState, problem: str | None, options: LaunchOptions) -> None:
    """Run the editor in a window until the user quits (or ``options.frames`` ran).

    Raises :class:`app.editor.platform.WindowUnavailable` when no window can be
    opened, :class:`LaunchError` when the screenshot asked for could not be
    written.
    """
    from app.editor.platform import run_window

    window, app = _open(state, options)
    _show_open_problem(app, problem)
    session = _WindowSession(window, app, options)
    start_revision = state.revision
    try:
        with signals_end_the_loop():
            run_window(window, session.frame, session.idle, on_error=session.survive)
    finally:
        _close(window, app, start_revision)
    if session.screenshot_failed is not None:
        raise LaunchError(session.screenshot_failed)


def _open(state: EditorState, options: LaunchOptions):
    """The window (where and as large as last time, unless a size is given) and the app."""
    from app.editor.platform import GlfwWindow

    directory = config_dir() if options.remember else None
    config = EditorConfig.load(directory)
    size = options.size or tuple(config.window.get("size", (1440, 900)))
    pos = config.window.get("pos") if options.size is None else None
    window = GlfwWindow(state.title, size, pos=tuple(pos) if pos else None,
                        maximized=bool(config.window.get("maximized")) and not options.size)
    app = EditorApp(window.ctx, state, config_directory=directory, remember=directory is not None,
                    ui_scale=window.content_scale, autosave_seconds=options.autosave)
    return window, app


def _close(window, app: EditorApp, start_revision: int) -> None:
    state = app.state
    if state.dirty and state.revision != start_revision and not app.quit_requested:
        # Leaving without the user's say (Ctrl+C, SIGTERM, a failure nothing could
        # contain): the latest work goes to the recovery file, offered next time.
        app.autosave.write_now()
    with contextlib.suppress(Exception):
        app.remember(window.geometry())
    if not state.dirty:
        app.autosave.discard()  # saved, or nothing was ever changed
    end_frame_in_progress()
    app.shutdown()
    window.close()


class _WindowSession:
    """What a windowed session does around each frame: the script once the layout
    settled, the frame count of ``--frames`` and the screenshot at its end."""

    def __init__(self, window, app: EditorApp, options: LaunchOptions) -> None:
        self.window = window
        self.app = app
        self.options = options
        self.frames_left = options.frames or (SETTLE_FRAMES if options.screenshot else None)
        self.script_done = options.script is None
        self.screenshot_failed: str | None = None

    def frame(self, dt: float) -> bool:
        """One frame; False ends the loop."""
        window, app = self.window, self.app
        if window.should_close:
            window.cancel_close()
            app.request_quit()
        window.needs_swap = app.frame(dt, window.framebuffer, force=window.take_damage())
        window.set_title(app.state.title)
        if not self.script_done and app.frame_count >= SETTLE_FRAMES:
            self._run_script()
        if self.frames_left is not None:
            self.frames_left -= 1
            if self.frames_left <= 0:
                self._take_screenshot()
                return False
        return not app.quit_requested

    def _run_script(self) -> None:
        self.script_done = True
        try:
            run_script(self.options.script, self.app, None)
        except Exception as exc:  # the user's script; the editor stays open
            traceback.print_exc()
            self.app.dialogs.message("Script failed", f"{self.options.script}: {describe(exc)}")

    def _take_screenshot(self) -> None:
        if not self.options.screenshot:
            return
        try:
            _save_window_screenshot(self.window, self.options.screenshot)
        except Exception as exc:
            self.screenshot_failed = write_problem(self.options.screenshot, exc)

    def idle(self) -> bool:
        """Nothing moves on its own: the loop may wait for events."""
        state, job = self.app.state, self.app.dialogs.render_job
        busy = state.playing or state.dragging or job is not None and not job.finished
        return not busy and self.frames_left is None

    def survive(self, exc: Exception) -> bool:
        # Outside EditorApp.frame (window events, the title, the swap): same rule.
        self.app.internal_error("The window", exc)
        return True


@contextlib.contextmanager
def signals_end_the_loop():
    """SIGTERM and SIGHUP (a closed terminal) end the editor through Python's unwinding,
    so the launcher's ``finally`` writes the recovery file; they would kill it outright."""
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

    fbo = window.framebuffer
    w, h = fbo.size
    data = fbo.read(components=3, alignment=1)
    _ = window.ctx.error  # reading the default framebuffer may leave a GL error pending
    rgb = np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)[::-1]
    write_image(path, np.ascontiguousarray(rgb))
    _say_written(path)
