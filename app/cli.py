"""The ``inbetween`` command line.

Each subcommand lives in ``app/commands/<module>.py`` and provides
``register(subparsers)`` (adds its parser and sets ``func=run``) and
``run(args) -> int``. Command modules import nothing heavy at module level:
``inbetween sample`` must start in well under a second and the non-drawing
commands never load GL.

Errors are one line on stderr, ``inbetween: error: <message>``, exit status 2.
A command may return 2 after printing its own message, or raise
:class:`CommandError` (or let a :class:`app.validation.DocumentError` escape)
and let :func:`main` print it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

#: Subcommand modules, in the order ``--help`` lists them (module → command name).
COMMAND_MODULES: dict[str, str] = {
    "new": "new",
    "validate": "validate",
    "sample": "sample",
    "render": "render",
    "pose": "pose",
    "edit": "edit",
    "export": "export",
    "import_gltf": "import",
}

#: Exit status for bad input or a failed command.
EXIT_USAGE = 2


class CommandError(Exception):
    """A user-facing failure of a command; :func:`main` prints it and exits with status 2."""


def error(message: str) -> int:
    """Print ``inbetween: error: MESSAGE`` on stderr and return the exit status 2."""
    print(f"inbetween: error: {message}", file=sys.stderr)
    return EXIT_USAGE


class _VersionAction(argparse.Action):
    """``--version``, looking the version up only when asked (keeps start-up fast)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="print the version and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from importlib.metadata import PackageNotFoundError, version

        try:
            number = version("inbetween-studio")
        except PackageNotFoundError:  # running from a source tree that is not installed
            number = "unknown"
        print(f"inbetween {number}")
        parser.exit(0)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="inbetween",
        description="Inbetween: keyframe animation with splines. Create, check, sample, "
                    "render and edit Inbetween documents (.json).",
        epilog="Run 'inbetween COMMAND --help' for the options of a command.",
    )
    parser.add_argument("--version", action=_VersionAction)
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    for name in COMMAND_MODULES:
        module = importlib.import_module(f"app.commands.{name}")
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # --help, --version, or an argparse usage error
        return exit_.code if isinstance(exit_.code, int) else EXIT_USAGE
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE

    from app.validation import DocumentError

    try:
        return int(func(args) or 0)
    except (CommandError, DocumentError) as err:
        return error(str(err))
    except KeyboardInterrupt:
        print("inbetween: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (e.g. `inbetween sample ... | head`): not an error
        # of ours; point stdout at devnull so the interpreter's final flush is quiet.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
