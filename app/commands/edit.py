"""``inbetween edit [FILE]``: the interactive editor (or its headless twin).

::

    inbetween edit assets/ball.json
    inbetween edit assets/ball.json --headless --size 1280x720 --screenshot ui.png --frame 12
    inbetween edit shot.json --headless --python edits.py     # scripted session

This module is the command line's side: the options, their checks and the
one-line errors. Running the editor is :mod:`app.editor.launch`'s, loaded only
when the checks pass (it brings ImGui and OpenGL).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from app.commands.arguments import (
    finite_number,
    frame_number,
    image_size,
    non_negative_int,
    positive_number,
    quoted,
)
from app.limits import MAX_FRAMES_PER_COMMAND

#: UI scales --scale accepts: beyond them the UI is either sub-pixel or so large
#: that ImGui's layout has no room left (a zero-sized dock space is an assertion).
MIN_SCALE, MAX_SCALE = 0.25, 8.0


def ui_scale(text: str) -> float:
    value = finite_number(text)
    if not MIN_SCALE <= value <= MAX_SCALE:
        raise argparse.ArgumentTypeError(f"must be {MIN_SCALE:g}..{MAX_SCALE:g}: {quoted(text)}")
    return value


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "edit",
        help="open the interactive editor",
        description="Open FILE (or a new document) in the editor: viewport, graph editor, "
                    "timeline / dope sheet, properties and outliner. With --headless the "
                    "same UI is drawn offscreen (EGL, no display needed), e.g. to take a "
                    "screenshot or to run a script of edits.",
    )
    parser.add_argument("file", metavar="FILE", nargs="?",
                        help="document to open (a missing file starts a new document there)")
    parser.add_argument("--headless", action="store_true",
                        help="draw offscreen on EGL instead of opening a window")
    parser.add_argument("--size", type=image_size(64, 8192), default=None, metavar="WxH",
                        help="UI size in pixels (headless: default 1280x720; window: the "
                             "initial window size)")
    parser.add_argument("--scale", type=ui_scale, default=1.0,
                        help=f"headless: framebuffer pixels per UI pixel (simulates high DPI; "
                             f"{MIN_SCALE:g}..{MAX_SCALE:g})")
    parser.add_argument("--screenshot", metavar="OUT.png",
                        help="write a PNG of the whole editor after the layout settles "
                             "(with a window: then quit)")
    parser.add_argument("--frame", type=frame_number, default=None, metavar="N",
                        help="current frame to show")
    parser.add_argument("--play", action="store_true", help="start playing")
    parser.add_argument("--frames", type=non_negative_int, default=None, metavar="N",
                        help="UI frames to run before the screenshot / before quitting "
                             "(default 6 headless)")
    parser.add_argument("--python", metavar="SCRIPT",
                        help="run a Python script with `app`, `state` and `ui` (headless: a "
                             "simulated-input driver) in scope, after the layout settles")
    parser.add_argument("--autosave", type=positive_number, default=None, metavar="SECONDS",
                        help="autosave interval (default 30 s, or the config file's)")
    parser.add_argument("--no-config", action="store_true",
                        help="neither read nor write ~/.config/inbetween (headless never does)")
    parser.set_defaults(func=run)


def run(args) -> int:
    from app.cli import error

    problem = argument_problem(args)
    if problem is not None:
        return error(problem)
    from app.editor.launch import LaunchError
    from app.gl.context import GLUnavailable

    try:
        _launch(args)
    except (LaunchError, GLUnavailable) as exc:
        return error(str(exc))
    return 0


def argument_problem(args) -> str | None:
    """Why the options cannot work together, known before the editor starts."""
    if args.frames is not None and not 1 <= args.frames <= MAX_FRAMES_PER_COMMAND:
        return f"--frames must be 1..{MAX_FRAMES_PER_COMMAND:,}"
    if args.headless and not (args.screenshot or args.python):
        return "--headless needs --screenshot OUT.png and/or --python SCRIPT"
    if args.screenshot:
        return screenshot_problem(args.screenshot)
    return None


def _launch(args) -> None:
    """Open FILE in the editor as the options say (see :mod:`app.editor.launch`)."""
    from app.editor import launch

    state, problem = launch.initial_state(args.file)
    if args.frame is not None:
        state.set_frame(args.frame)
    if args.play:
        state.playing = True
    if args.python and not Path(args.python).is_file():
        raise launch.LaunchError(f"{args.python}: no such script")
    options = launch.LaunchOptions(size=args.size, scale=args.scale, frames=args.frames,
                                   script=args.python, screenshot=args.screenshot,
                                   autosave=args.autosave, remember=not args.no_config)
    if args.headless:
        launch.launch_headless(state, problem, options)
        return
    from app.editor.platform import WindowUnavailable

    try:
        launch.launch_window(state, problem, options)
    except WindowUnavailable as exc:
        raise launch.LaunchError(f"{exc}; try --headless --screenshot OUT.png") from exc


def screenshot_problem(out: str) -> str | None:
    """Why the screenshot could not be written to ``out``, known before the editor
    starts (seconds of start-up, then a failure); None when it looks writable.

    The write itself goes through :mod:`app.atomic` and checks again.
    """
    from app.atomic import STDOUT, UnsafeDestinationError, check_destination

    if out == STDOUT:
        return None
    folder = Path(out).parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent  # missing folders are created: the nearest one that is
    if not folder.is_dir():
        return f"{out}: cannot write: {folder} is not a folder"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"{out}: cannot write: no permission to write in {folder}"
    try:
        check_destination(out)  # a symlink, a directory, a device: refused
    except UnsafeDestinationError as exc:
        return str(exc)
    except OSError as exc:
        return f"{out}: cannot write: {exc.strerror or exc}"
    return None
