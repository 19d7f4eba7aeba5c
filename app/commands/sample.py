"""``inbetween sample FILE``: evaluate tracks at chosen frames and print the values.

Frames come from exactly one of ``--frames START:STOP[:STEP]`` (STOP included
when the steps land on it, as animators count frame ranges; STEP may be
fractional, default 1), ``--at F1,F2,...`` or ``--at-file PATH`` (numbers
separated by whitespace, commas or newlines). Output is JSON::

    {"tracks": {TARGET: {"samples": [[frame, value], ...],
                         "handles": [[[lx, ly], [rx, ry]], ...]}}}

(``handles`` only with ``--with-handles``: every key's handles after Blender's
recalculation) or CSV with the header ``target,frame,value``. Numbers are
printed with full precision (shortest text that reads back to the same double).
"""

from __future__ import annotations

import math
import re
import sys

_NEGATIVE_FRAMES = re.compile(r"^-[\d.]+(?:[eE][-+]?\d+)?(?:[:,\s][-+\d.eE,:\s]*)?$")

#: More samples than this is surely a typo in --frames (and would take minutes to print).
MAX_SAMPLES = 10_000_000


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "sample",
        help="print track values at chosen frames (JSON or CSV)",
        description="Evaluate the tracks of FILE at the given frames and print the values. "
                    "All tracks unless --track is given; a --track naming an animatable "
                    "property without a track samples its static value.",
        epilog="Frames may be negative: --frames -10:48 (or --frames=-10:48).",
    )
    if hasattr(parser, "_negative_number_matcher"):
        # Let "--frames -10:48" and "--at -5,0" through: argparse would take
        # anything starting with "-" that is not a plain number for an option.
        parser._negative_number_matcher = _NEGATIVE_FRAMES
    parser.add_argument("file", metavar="FILE", help="an Inbetween document (.json)")
    parser.add_argument("--track", action="append", metavar="TARGET", default=[],
                        help="a target such as ball/location.x or lamp/neck/rotation "
                             "(repeatable; default: every track of the document)")
    frames = parser.add_mutually_exclusive_group(required=True)
    frames.add_argument("--frames", metavar="START:STOP[:STEP]",
                        help="frames START, START+STEP, ... up to and including STOP "
                             "(STEP > 0, may be fractional, default 1)")
    frames.add_argument("--at", metavar="F1,F2,...", help="comma-separated frames")
    frames.add_argument("--at-file", metavar="PATH",
                        help="a file of frames separated by whitespace, commas or newlines "
                             "('-' reads standard input)")
    parser.add_argument("--with-handles", action="store_true",
                        help="also print each key's handles after recalculation (JSON only)")
    parser.add_argument("--format", choices=("json", "csv"), default="json",
                        help="output format (default json)")
    parser.set_defaults(func=run)


# ---------------------------------------------------------------------------
# Frame lists
# ---------------------------------------------------------------------------


class FrameSpecError(ValueError):
    """A --frames / --at / --at-file value that is not a list of finite frames."""


def _frame_number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FrameSpecError(f"{what}: not a number: {text!r}") from None
    if not math.isfinite(value):
        raise FrameSpecError(f"{what}: must be a finite number: {text!r}")
    return value


def frame_range(spec: str) -> list[float]:
    """``"START:STOP[:STEP]"`` → ``[START, START+STEP, ...]``, STOP included when reached.

    Each frame is ``START + i*STEP`` (no accumulated error), printed back
    rounded to 15 significant digits so that ``1:2:0.1`` gives 1.1, not
    1.1000000000000001.
    """
    parts = spec.split(":")
    if len(parts) not in (2, 3):
        raise FrameSpecError(f"--frames: expected START:STOP or START:STOP:STEP, got {spec!r}")
    start = _frame_number(parts[0], "--frames START")
    stop = _frame_number(parts[1], "--frames STOP")
    step = _frame_number(parts[2], "--frames STEP") if len(parts) == 3 else 1.0
    if step <= 0:
        raise FrameSpecError(f"--frames: STEP must be > 0, got {parts[2]!r}")
    if stop < start:
        raise FrameSpecError(f"--frames: STOP ({parts[1]}) is before START ({parts[0]})")
    # A relative slack so that 0:1:0.1 reaches 1 despite 1/0.1 = 9.999...
    count = math.floor((stop - start) / step * (1 + 1e-12) + 1e-9) + 1
    if count > MAX_SAMPLES:
        raise FrameSpecError(f"--frames: {count} frames is more than the limit of {MAX_SAMPLES}")
    return [float(f"{start + i * step:.15g}") for i in range(count)]


def frame_list(text: str, what: str) -> list[float]:
    """Numbers separated by commas, whitespace or newlines."""
    tokens = [t for t in re.split(r"[\s,]+", text) if t]
    if not tokens:
        raise FrameSpecError(f"{what}: no frames given")
    if len(tokens) > MAX_SAMPLES:
        raise FrameSpecError(f"{what}: more than {MAX_SAMPLES} frames")
    return [_frame_number(t, what) for t in tokens]


def _frames(args) -> list[float]:
    if args.frames is not None:
        return frame_range(args.frames)
    if args.at is not None:
        return frame_list(args.at, "--at")
    what = f"--at-file {args.at_file}"
    try:
        if args.at_file == "-":
            text = sys.stdin.read()
        else:
            with open(args.at_file, encoding="utf-8") as f:
                text = f.read()
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or err
        raise FrameSpecError(f"{what}: cannot read: {reason}") from None
    return frame_list(text, what)


# ---------------------------------------------------------------------------
# Sampling and output
# ---------------------------------------------------------------------------


def _targets(doc, requested: list[str], source: str) -> list[str]:
    """The targets to sample, in order, without repeats; unknown ones are refused."""
    from app.validation import parse_target, target_problem

    if not requested:
        return [track.target for track in doc.tracks]
    valid: set[str] | None = None
    result: list[str] = []
    for target in requested:
        if target in result:
            continue
        if doc.track_for(target) is None:
            valid = valid if valid is not None else set(doc.animatable_targets())
            if target not in valid:
                try:
                    parse_target(target)
                except ValueError as err:
                    raise _UserError(f"--track: {err}") from None
                objects = {obj.name: obj.to_dict() for obj in doc.objects}
                raise _UserError(f"--track {target!r}: {target_problem(target, objects)} "
                                 f"in {source}")
        result.append(target)
    return result


class _UserError(Exception):
    """A --track that names nothing animatable."""


def _sample(doc, targets: list[str], frames, with_handles: bool) -> dict[str, dict]:
    import numpy as np

    out: dict[str, dict] = {}
    for target in targets:
        track = doc.track_for(target)
        if track is None:
            values = np.full(frames.shape, doc.static_value(target), dtype=float)
            handles = np.zeros((0, 2, 2))
        else:
            values = np.asarray(track.fcurve.evaluate(frames), dtype=float)
            handles = np.asarray(track.fcurve.handles(), dtype=float) if with_handles else None
        out[target] = {"values": values, "handles": handles}
    return out


def _write_json(stream, frames: list[float], results: dict[str, dict], with_handles: bool) -> None:
    import json

    frame_text = [repr(f) for f in frames]
    stream.write('{\n  "tracks": {')
    for t, (target, result) in enumerate(results.items()):
        stream.write(",\n" if t else "\n")
        stream.write(f"    {json.dumps(target, ensure_ascii=False)}: {{\n")
        values = result["values"].tolist()
        rows = ",\n".join(f"        [{f}, {v!r}]" for f, v in zip(frame_text, values, strict=True))
        stream.write(f'      "samples": [\n{rows}\n      ]')
        if with_handles:
            handles = result["handles"].tolist()
            rows = ",\n".join(f"        [[{lx!r}, {ly!r}], [{rx!r}, {ry!r}]]"
                              for (lx, ly), (rx, ry) in handles)
            body = f"[\n{rows}\n      ]" if rows else "[]"
            stream.write(f',\n      "handles": {body}')
        stream.write("\n    }")
    stream.write("\n  }\n}\n" if results else "}\n}\n")


def _write_csv(stream, frames: list[float], results: dict[str, dict]) -> None:
    import csv

    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(["target", "frame", "value"])
    for target, result in results.items():
        writer.writerows((target, repr(f), repr(v))
                         for f, v in zip(frames, result["values"].tolist(), strict=True))


def run(args) -> int:
    from app.cli import error
    from app.document import DocumentError, load

    if args.with_handles and args.format != "json":
        return error("--with-handles needs --format json (CSV has one value per row)")
    try:
        frames = _frames(args)
        doc = load(args.file)
        targets = _targets(doc, args.track, args.file)
    except (FrameSpecError, _UserError, DocumentError) as err:
        return error(str(err))

    import numpy as np

    results = _sample(doc, targets, np.asarray(frames, dtype=float), args.with_handles)
    if args.format == "csv":
        _write_csv(sys.stdout, frames, results)
    else:
        _write_json(sys.stdout, frames, results, args.with_handles)
    return 0
