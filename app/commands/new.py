"""``inbetween new FILE [--force]``: write a starter document (``-``: print it)."""

from __future__ import annotations

import os


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "new",
        help="write a starter document",
        description="Write a small starter document to FILE: an orange ball that rolls "
                    "across the frame and hops once (two tracks of bezier keys). "
                    "FILE '-' prints it on standard output.",
    )
    parser.add_argument("file", metavar="FILE",
                        help="the document to create (.json), or - for standard output")
    parser.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    parser.set_defaults(func=run)


def run(args) -> int:
    from app.atomic import STDOUT, UnsafeDestinationError, check_destination
    from app.cli import error
    from app.document import new_document, save

    if args.file == STDOUT:
        save(new_document(), STDOUT)  # app.atomic writes "-" to standard output
        return 0
    if os.path.isdir(args.file):
        return error(f"{args.file} is a directory")
    try:
        # Before "already exists": a symlink or a device is refused even with --force.
        check_destination(args.file)
    except UnsafeDestinationError as err:
        return error(str(err))
    if os.path.exists(args.file) and not args.force:
        return error(f"{args.file} already exists (use --force to overwrite it)")
    try:
        save(new_document(), args.file)
    except UnsafeDestinationError as err:  # it became a link meanwhile
        return error(str(err))
    except OSError as err:
        return error(f"{args.file}: cannot write: {err.strerror or err}")
    print(f"wrote {args.file}")
    return 0
