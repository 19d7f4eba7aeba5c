"""``inbetween edit [FILE]``: the interactive editor (or its headless twin).

::

    inbetween edit assets/ball.json
    inbetween edit assets/ball.json --headless --size 1280x720 --screenshot ui.png --frame 12
    inbetween edit shot.json --headless --python edits.py     # scripted session
"""

from __future__ import annotations

from app.commands.arguments import image_size, positive_number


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
    parser.add_argument("--scale", type=positive_number, default=1.0,
                        help="headless: framebuffer pixels per UI pixel (simulates high DPI)")
    parser.add_argument("--screenshot", metavar="OUT.png",
                        help="write a PNG of the whole editor after the layout settles "
                             "(with a window: then quit)")
    parser.add_argument("--frame", type=float, default=None, metavar="N",
                        help="current frame to show")
    parser.add_argument("--play", action="store_true", help="start playing")
    parser.add_argument("--frames", type=int, default=None, metavar="N",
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

    if args.frames is not None and args.frames < 1:
        return error("--frames must be at least 1")
    if args.headless and not (args.screenshot or args.python):
        return error("--headless needs --screenshot OUT.png and/or --python SCRIPT")
    from app.editor.app import launch

    return launch(args)
