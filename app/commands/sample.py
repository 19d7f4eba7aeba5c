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
The JSON is strict: a track that evaluates to NaN or infinity is refused with
the track and the frame named, never printed as ``NaN``.

At most :data:`app.limits.MAX_FRAMES_PER_COMMAND` frames, each within
±:data:`app.limits.MAX_MAGNITUDE`; a frame file is read only when it is a
regular file of at most :data:`MAX_FRAME_FILE_BYTES` (``/dev/zero`` would be
read forever).
"""

from __future__ import annotations

import re
import sys
from argparse import ArgumentTypeError

from app.commands.arguments import frame_number
from app.limits import MAX_FRAME_FILE_BYTES, MAX_FRAMES_PER_COMMAND, LimitError, frame_count
from app.messages import quoted

_NEGATIVE_FRAMES = re.compile(r"^-[\d.]+(?:[eE][-+]?\d+)?(?:[:,\s][-+\d.eE,:\s]*)?$")
_TOKEN = re.compile(r"[^\s,]+")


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
        return frame_number(text)
    except ArgumentTypeError as err:
        raise FrameSpecError(f"{what}: {err}") from None


def frame_range(spec: str) -> list[float]:
    """``"START:STOP[:STEP]"`` → ``[START, START+STEP, ...]``, STOP included when reached.

    Each frame is ``START + i*STEP`` (no accumulated error), printed back
    rounded to 15 significant digits so that ``1:2:0.1`` gives 1.1, not
    1.1000000000000001. The count is checked against the limit before the
    list is made.
    """
    parts = spec.split(":")
    if len(parts) not in (2, 3):
        raise FrameSpecError(f"--frames: expected START:STOP or START:STOP:STEP, "
                             f"got {quoted(spec)}")
    start = _frame_number(parts[0], "--frames START")
    stop = _frame_number(parts[1], "--frames STOP")
    step = _frame_number(parts[2], "--frames STEP") if len(parts) == 3 else 1.0
    try:
        count = frame_count(start, stop, step, "--frames")
    except LimitError as err:
        raise FrameSpecError(str(err)) from None
    return [float(f"{start + i * step:.15g}") for i in range(count)]


def frame_list(text: str, what: str) -> list[float]:
    """Numbers separated by commas, whitespace or newlines (at most the frame limit)."""
    frames = []
    for match in _TOKEN.finditer(text):  # lazily: a huge file never becomes a huge list
        if len(frames) == MAX_FRAMES_PER_COMMAND:
            raise FrameSpecError(f"{what}: more than the limit of "
                                 f"{MAX_FRAMES_PER_COMMAND:,} frames per command")
        frames.append(_frame_number(match.group(), what))
    if not frames:
        raise FrameSpecError(f"{what}: no frames given")
    return frames


def _read_frame_file(path: str) -> str:
    """The text of ``--at-file PATH`` (``-``: standard input), bounded in size."""
    from app.safe_io import read_regular_file

    if path == "-":
        stream = getattr(sys.stdin, "buffer", sys.stdin)
        data = stream.read(MAX_FRAME_FILE_BYTES + 1)
        if len(data) > MAX_FRAME_FILE_BYTES:
            raise FrameSpecError(f"--at-file -: standard input is longer than the limit of "
                                 f"{MAX_FRAME_FILE_BYTES:,} bytes")
    else:
        data = read_regular_file(path, MAX_FRAME_FILE_BYTES, "file")
    return data.decode("utf-8") if isinstance(data, bytes) else data


def _frames(args) -> list[float]:
    from app.safe_io import UnsafePathError

    if args.frames is not None:
        return frame_range(args.frames)
    if args.at is not None:
        return frame_list(args.at, "--at")
    what = f"--at-file {args.at_file}"
    try:
        text = _read_frame_file(args.at_file)
    except UnsafePathError as err:
        raise FrameSpecError(f"{what}: {err}") from None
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


#: Values evaluated at once when sampling many tracks (bounds the batch's memory).
_BATCH_VALUES = 4_000_000


def _sample(doc, targets: list[str], frames, with_handles: bool) -> dict[str, dict]:
    """Values (and handles) of ``targets`` at ``frames``; animated tracks are evaluated
    together in :class:`spline.batch.TrackSet` batches (one curve at a time costs
    about a millisecond of numpy overhead each: 20k tracks took seconds)."""
    import numpy as np

    from spline.batch import TrackSet

    out: dict[str, dict] = {}
    animated = []
    for target in targets:
        track = doc.track_for(target)
        if track is None:
            out[target] = {"values": np.full(frames.shape, doc.static_value(target), dtype=float),
                           "handles": np.zeros((0, 2, 2))}
        else:
            out[target] = {"values": None, "handles": None}
            animated.append((target, track.fcurve))
    chunk = max(1, _BATCH_VALUES // max(1, frames.shape[0]))
    for start in range(0, len(animated), chunk):
        part = animated[start:start + chunk]
        values = TrackSet([curve for _, curve in part]).bake(frames)
        for (target, curve), row in zip(part, values, strict=True):
            out[target]["values"] = row
            if with_handles:
                out[target]["handles"] = np.asarray(curve.handles(), dtype=float)
    return out


def _non_finite(frames: list[float], results: dict[str, dict]) -> str | None:
    """Where the first NaN or infinity of ``results`` is (track and frame), or None.

    Strict JSON has no NaN, and a non-finite value means the document holds
    values so large that the curve overflows: refuse rather than print it.
    """
    import numpy as np

    for target, result in results.items():
        bad = np.flatnonzero(~np.isfinite(result["values"]))
        if bad.size:
            return f"track {target!r} at frame {frames[bad[0]]!r}"
        handles = result["handles"]
        if handles is not None and not np.isfinite(handles).all():
            key = int(np.flatnonzero(~np.isfinite(handles).all(axis=(1, 2)))[0])
            return f"track {target!r}: handles of key {key}"
    return None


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
    where = _non_finite(frames, results)
    if where is not None:
        return error(f"{args.file}: {where}: evaluates to a non-finite number "
                     f"(values too large for the curve to be computed)")
    if args.format == "csv":
        _write_csv(sys.stdout, frames, results)
    else:
        _write_json(sys.stdout, frames, results, args.with_handles)
    return 0
