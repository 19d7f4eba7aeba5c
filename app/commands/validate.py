"""``inbetween validate FILE``: "ok", or every problem of the document, one per line."""

from __future__ import annotations

import sys


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "validate",
        help="check a document and list its problems",
        description="Check FILE completely. Prints 'ok' and exits 0 when it is a valid "
                    "Inbetween document; otherwise prints every problem found, one per "
                    "line as 'FILE: JSON.PATH: reason', on stderr and exits 2.",
    )
    parser.add_argument("file", metavar="FILE", help="the document to check (.json)")
    parser.set_defaults(func=run)


def run(args) -> int:
    from app.document import validate_file

    errors = validate_file(args.file)
    if not errors:
        print("ok")
        return 0
    for problem in errors:
        print(problem, file=sys.stderr)
    return 2
