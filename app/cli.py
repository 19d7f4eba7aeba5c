"""The ``inbetween`` command line.

Each subcommand lives in ``app/commands/<module>.py`` and provides
``register(subparsers)`` (adds its parser and sets ``func=run``) and
``run(args) -> int``. Command modules import nothing heavy at module level:
``inbetween sample`` must start in well under a second and the non-drawing
commands never load GL.

Errors are one line on stderr, ``inbetween: error: <message>``, exit status 2,
argparse's usage errors included. A command returns 2 after printing its
message with :func:`error`, or lets a :class:`app.validation.DocumentError`
escape for :func:`main` to print. The refusals of the safety policy
(:class:`app.limits.LimitError`, :class:`app.safe_io.UnsafePathError`,
:class:`app.atomic.UnsafeDestinationError`) and the ways Python itself gives up
on hostile input (too deep, too large, too many digits, out of memory) are
printed the same way. Any other exception is a bug and keeps its traceback,
for whoever fixes it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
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
    "tracks": "tracks",
}

#: Exit status for bad input or a failed command.
EXIT_USAGE = 2


def error(message: str) -> int:
    """Print ``inbetween: error: MESSAGE`` on stderr and return the exit status 2.

    Line breaks inside ``message`` (a driver's multi-line log, a name read from a
    file) are flattened: whatever reads stderr gets exactly one line.
    """
    print(f"inbetween: error: {_one_line(message)}", file=sys.stderr)
    return EXIT_USAGE


def _one_line(message: str) -> str:
    return str(message).replace("\r\n", " ").replace("\n", " ").replace("\r", " ")


class _Parser(argparse.ArgumentParser):
    """argparse with the house error format: one line, ``inbetween: error: …``, exit 2."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"inbetween: error: {_one_line(message)} "
                              f"(see '{self.prog} --help')\n")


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
    parser = _Parser(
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

    # Loaded before the command runs: the refusals are worded even where the failure
    # leaves no room to import anything (out of memory, out of stack).
    from app import atomic, limits, safe_io, validation  # noqa: F401

    source = getattr(args, "file", None)
    try:
        with warnings.catch_warnings():
            # numpy reports overflow and invalid values as RuntimeWarnings of two
            # lines each; results that must be finite are checked where they are
            # made, so the warnings would only break the one-line rule.
            warnings.simplefilter("ignore", RuntimeWarning)
            return int(func(args) or 0)
    except KeyboardInterrupt:
        print("inbetween: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (e.g. `inbetween sample ... | head`): not an error
        # of ours; point stdout at devnull so the interpreter's final flush is quiet.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except Exception as err:
        message = _refusal(err, f"{source}: " if isinstance(source, str) else "")
        if message is None:
            raise  # a bug: keep the traceback
        return error(message)


def _refusal(err: Exception, where: str) -> str | None:
    """The one-line message for an exception a command let escape, ``where`` naming
    its input (``FILE: `` or nothing); None for a bug."""
    from app.atomic import UnsafeDestinationError
    from app.limits import LimitError
    from app.safe_io import UnsafePathError
    from app.validation import DocumentError

    if isinstance(err, DocumentError | LimitError | UnsafeDestinationError):
        return str(err)
    if isinstance(err, UnsafePathError):  # its message is the reason alone
        return f"{where}{err}"
    if isinstance(err, RecursionError):
        return f"{where}nested too deeply to process"
    if isinstance(err, MemoryError):
        return f"{where}out of memory: the input is too large for this machine"
    if isinstance(err, OverflowError):
        return f"{where}a number is too large: {err}"
    if isinstance(err, ValueError) and "integer string conversion" in str(err):
        return f"{where}an integer has more than {sys.get_int_max_str_digits():,} digits"
    return None


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
