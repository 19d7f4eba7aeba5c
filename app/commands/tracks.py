"""``inbetween tracks OPERATION FILE [--target GLOB] [options] [-o OUT]``: clean-up and
retiming of a document's tracks from the command line.

Operations: ``smooth`` (Gaussian or Butterworth), ``decimate`` (by ratio or allowed
error), ``clean`` (Clean Channels), ``bake`` (a key every N frames), ``filter-angles``
(unwrap rotation jumps), ``scale`` (keys about a pivot frame), ``insert-time`` (or
remove time with a negative amount) and ``retime`` (a new frame rate).  The curve
work is done by the pure functions of :mod:`spline.smooth`, :mod:`spline.decimate`,
:mod:`spline.clean`, :mod:`spline.bake`, :mod:`spline.angle_filter`,
:mod:`spline.retime` and :mod:`app.document_time`; this module only picks the tracks
and writes the result atomically (in place, or to ``-o``).  On any error nothing is
written and the one-line message names the file.
"""

from __future__ import annotations

import argparse
import fnmatch

from app.commands import tracks_jump
from app.commands.arguments import finite_number, frame_number, frame_range, positive_number

OPERATIONS = ("smooth", "decimate", "clean", "bake", "filter-angles", "scale", "insert-time",
              "retime")


def _int_in(low: int, high: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be within {low}..{high}, got {value}")
        return value
    return parse


def _common(parser, targets: bool = True) -> None:
    parser.add_argument("file", metavar="FILE", help="the document (.json)")
    if targets:
        parser.add_argument("--target", action="append", metavar="GLOB",
                            help="only tracks whose target matches (shell-style, e.g. "
                                 "'ball/*' or '*/rotation'); may be repeated; default all")
    parser.add_argument("-o", "--output", metavar="OUT",
                        help="write the result here (default: FILE itself, replaced "
                             "atomically; - prints it)")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "tracks", help="smooth, decimate, clean, bake, filter or retime tracks; generate a jump",
        description="Clean-up and retiming tools on a document's tracks (Blender's Graph "
                    "Editor tools). The document is rewritten atomically, or written to -o.")
    ops = parser.add_subparsers(dest="operation", metavar="OPERATION", title="operations")
    ops.required = True

    p = ops.add_parser("smooth", help="Gaussian or Butterworth smoothing of the keys")
    _common(p)
    p.add_argument("--method", choices=("gaussian", "butterworth"), default="gaussian")
    p.add_argument("--factor", type=finite_number, default=1.0,
                   help="gaussian: how far keys move toward the filtered curve, 0..1 (1)")
    p.add_argument("--sigma", type=positive_number, default=0.33,
                   help="gaussian: kernel sigma relative to the width (0.33)")
    p.add_argument("--width", type=_int_in(1, 64), default=6,
                   help="gaussian: filter half width in frames, 1..64 (6)")
    p.add_argument("--cutoff", type=positive_number, default=3.0,
                   help="butterworth: cutoff frequency in Hz, below fps*spf/2 (3)")
    p.add_argument("--order", type=_int_in(1, 32), default=4,
                   help="butterworth: filter order (biquad sections), 1..32 (4)")
    p.add_argument("--samples-per-frame", type=_int_in(1, 64), default=1)
    p.add_argument("--blend", type=finite_number, default=1.0,
                   help="butterworth: blend with the original, 0..1 (1)")
    p.add_argument("--blend-in-out", type=_int_in(0, 10**6), default=1,
                   help="butterworth: keys at the ends that fade to the original (1)")
    p.set_defaults(func=run)

    p = ops.add_parser("decimate", help="remove the keys each curve needs least")
    _common(p)
    how = p.add_mutually_exclusive_group(required=True)
    how.add_argument("--ratio", type=finite_number,
                     help="share of the keys to remove, 0..1 (Blender's default 1/3)")
    how.add_argument("--error", type=finite_number,
                     help="largest allowed change of value (sampled 10 times per frame)")
    p.add_argument("--exact", action="store_true",
                   help="remove keys in exactly the order of Blender's one-at-a-time heap "
                        "(slower on long tracks)")
    p.set_defaults(func=run)

    p = ops.add_parser("clean", help="Clean Channels: delete keys that repeat their "
                                     "neighbours, and tracks left at their default")
    _common(p)
    p.add_argument("--threshold", type=finite_number, default=0.001,
                   help="key points closer than this are equal (0.001)")
    p.set_defaults(func=run)

    p = ops.add_parser("bake", help="a key on every frame (or every --step) of a range")
    _common(p)
    p.add_argument("--frames", type=frame_range, metavar="A-B",
                   help="the range to bake (default: the document's frame range)")
    p.add_argument("--step", type=positive_number, default=1.0, help="frames between keys")
    p.add_argument("--interpolation", choices=("bezier", "linear", "constant"),
                   default="bezier")
    p.add_argument("--remove-outside", action="store_true",
                   help="also delete the keys outside the range")
    p.set_defaults(func=run)

    p = ops.add_parser("filter-angles",
                       help="unwrap rotation jumps of more than half a turn")
    _common(p)
    p.add_argument("--period", type=positive_number, default=360.0,
                   help="one turn in the tracks' unit (360: degrees, the document's)")
    p.set_defaults(func=run)

    p = ops.add_parser("scale", help="scale key frames about a pivot frame")
    _common(p)
    p.add_argument("--factor", type=finite_number, required=True,
                   help="time scale factor (> 0; 2 = twice as slow)")
    p.add_argument("--pivot", type=frame_number,
                   help="the frame that stays (default: the document's start frame)")
    p.add_argument("--handles", choices=("scale", "translate"), default="scale",
                   help="scale handles with their keys (Graph Editor) or move them with "
                        "their keys (Dope Sheet)")
    p.set_defaults(func=run)

    p = ops.add_parser("insert-time", help="insert (or, negative, remove) frames at a frame")
    _common(p)
    p.add_argument("--frame", type=frame_number, required=True)
    p.add_argument("--amount", type=frame_number, required=True,
                   help="frames to insert; negative removes that many frames from --frame")
    p.set_defaults(func=run)

    p = ops.add_parser("retime", help="change the frame rate")
    _common(p, targets=False)
    p.add_argument("--fps", type=positive_number, required=True)
    p.add_argument("--keep", choices=("seconds", "frames"), default="seconds",
                   help="keep the timing in seconds (rescale every key) or the frame numbers")
    p.set_defaults(func=run)

    tracks_jump.add_parser(ops, _common)
    ops.choices["jump"].set_defaults(func=run)


def _chosen(doc, patterns) -> list:
    if not patterns:
        return list(doc.tracks)
    return [t for t in doc.tracks if any(fnmatch.fnmatchcase(t.target, p) for p in patterns)]


def _tool(args, doc, tracks):
    """The operation as ``tool(curve, target) -> new curve or None`` and its summary."""
    from spline import angle_filter, bake, clean, decimate, retime, smooth

    op = args.operation
    if op == "smooth" and args.method == "gaussian":
        return (lambda c, t: smooth.smooth_gaussian(c, factor=args.factor, sigma=args.sigma,
                                                    filter_width=args.width),
                f"smoothed {len(tracks)} track(s) (gaussian)")
    if op == "smooth":
        return (lambda c, t: smooth.smooth_butterworth(
            c, fps=doc.fps, cutoff=args.cutoff, order=args.order,
            samples_per_frame=args.samples_per_frame, blend=args.blend,
            blend_in_out=args.blend_in_out), f"smoothed {len(tracks)} track(s) (butterworth)")
    if op == "decimate":
        return (lambda c, t: decimate.decimate(c, ratio=args.ratio, error=args.error,
                                               exact=args.exact),
                f"decimated {len(tracks)} track(s)")
    if op == "clean":
        return (lambda c, t: clean.clean_channel(
            c, args.threshold, None if t is None else doc.static_value(t)),
            f"cleaned {len(tracks)} track(s)")
    if op == "bake":
        from app.limits import MAX_FRAMES_PER_COMMAND

        start, end = args.frames if args.frames else (doc.frame_start, doc.frame_end)
        count = len(bake.bake_frames(start, end, args.step)) * len(tracks)
        if count > MAX_FRAMES_PER_COMMAND:
            raise ValueError(f"baking would make {count:,} keys (at most "
                             f"{MAX_FRAMES_PER_COMMAND:,} per command)")
        return (lambda c, t: bake.bake_channel(c, start, end, args.step,
                                               interpolation=args.interpolation,
                                               remove_outside=args.remove_outside),
                f"baked {len(tracks)} track(s) on frames {start:g}-{end:g} every "
                f"{args.step:g}")
    if op == "filter-angles":
        return (lambda c, t: angle_filter.filter_angles(c, args.period),
                f"filtered {len(tracks)} rotation track(s)")
    if op == "scale":
        pivot = doc.frame_start if args.pivot is None else args.pivot
        return (lambda c, t: retime.scale_time(c, args.factor, pivot, handles=args.handles),
                f"scaled {len(tracks)} track(s) by {args.factor:g} about frame {pivot:g}")
    raise AssertionError(op)


def _probe_curve():
    """A small curve on which a refusal can only be about the arguments."""
    from spline.fcurve import FCurve, Key

    curve = FCurve([Key(1.0, 0.0), Key(2.0, 1.0), Key(3.0, 0.0)])
    curve.update()
    return curve


def _apply(args, doc, tracks) -> str:
    """Run the operation on ``tracks``, all or nothing; returns the summary line.

    Raises ValueError: about the arguments (the tool refuses even a small curve), or
    naming the track (its JSON path and target) that the tool refused.
    """
    if args.operation == "filter-angles":
        from app.vocabulary import parse_target

        tracks[:] = [t for t in tracks if parse_target(t.target)[2] == "rotation"]
        if not tracks:
            raise ValueError("no rotation track to filter")
    tool, done = _tool(args, doc, tracks)
    tool(_probe_curve(), None)  # bad arguments are refused here, before any track
    index = {id(t): i for i, t in enumerate(doc.tracks)}
    new = []
    for track in tracks:
        try:
            new.append(tool(track.fcurve, track.target))
        except ValueError as err:
            raise ValueError(f"tracks[{index[id(track)]}] ({track.target}): {err}") from None
    if args.operation == "decimate":
        before = sum(len(t.fcurve.keys) for t in tracks)
        done += f": {before} keys -> {sum(len(c.keys) for c in new)}"
    if args.operation == "clean":
        done += f", {sum(c is None for c in new)} removed"
    for track, curve in zip(tracks, new, strict=True):
        if curve is None:  # Clean Channels emptied it: the property is at its default
            doc.tracks.remove(track)
        else:
            track.fcurve = curve
    return done


def _document_op(args, doc, tracks) -> str:
    from app.document_time import (
        change_document_fps,
        insert_document_time,
        remove_document_time,
    )

    if args.operation == "retime":
        old = doc.fps
        change_document_fps(doc, args.fps, keep=args.keep)
        return f"retimed from {old:g} to {args.fps:g} fps (kept {args.keep})"
    subset = None if not args.target else tracks
    if args.amount > 0:
        insert_document_time(doc, args.frame, args.amount, subset)
        return f"inserted {args.amount:g} frame(s) at frame {args.frame:g}"
    if args.amount < 0:
        remove_document_time(doc, args.frame, -args.amount, subset)
        return f"removed {-args.amount:g} frame(s) from frame {args.frame:g}"
    raise ValueError("--amount must not be 0")


def run(args) -> int:
    from app.atomic import STDOUT, UnsafeDestinationError
    from app.cli import error
    from app.document import load, save

    doc = load(args.file)  # a DocumentError is printed by app.cli.main
    tracks = _chosen(doc, getattr(args, "target", None))
    if getattr(args, "target", None) and not tracks:
        return error(f"{args.file}: no track matches --target "
                     f"{', '.join(repr(p) for p in args.target)}")
    try:
        if args.operation == "jump":
            doc, done = tracks_jump.jump(args, doc)
        elif args.operation in ("retime", "insert-time"):
            done = _document_op(args, doc, tracks)
        else:
            done = _apply(args, doc, tracks)
    except ValueError as err:
        return error(f"{args.file}: {args.operation}: {err}")
    out = args.output or args.file
    try:
        save(doc, out)
    except UnsafeDestinationError as err:
        return error(str(err))
    except ValueError as err:
        return error(f"{out}: cannot save the result: {err}")
    except OSError as err:
        return error(f"{out}: cannot write: {err.strerror or err}")
    if out != STDOUT:
        print(f"{done}; wrote {out}")
    return 0
