"""``inbetween new FILE [--force]``: write a starter document."""

from __future__ import annotations

import os


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "new",
        help="write a starter document",
        description="Write a small starter document to FILE: an orange ball that rolls "
                    "across the frame and hops once (two tracks of bezier keys).",
    )
    parser.add_argument("file", metavar="FILE", help="the document to create (.json)")
    parser.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    parser.set_defaults(func=run)


def run(args) -> int:
    from app.cli import error
    from app.document import new_document, save

    if os.path.exists(args.file) and not args.force:
        return error(f"{args.file} already exists (use --force to overwrite it)")
    if os.path.isdir(args.file):
        return error(f"{args.file} is a directory")
    try:
        save(new_document(), args.file)
    except OSError as err:
        return error(f"{args.file}: cannot write: {err.strerror or err}")
    print(f"wrote {args.file}")
    return 0
