"""``inbetween tracks jump FILE --object NAME --from F1 --to F2 (--gravity G | --apex H)``.

The ballistic arc tool (:mod:`spline.ballistic`) on a document: the object's
position at the two contact frames (from its tracks, or its static values)
is where the jump starts and lands; its ``location.x`` / ``location.y`` keys
between the contacts are replaced by the exact parabola (a parabola in time
is a cubic Bézier with handles at 1/3), and ``squash`` keys at take-off and
landing are added as a starting point (``--squash 0`` leaves squash alone).
The result is checked as a whole document before anything is written.
"""

from __future__ import annotations

from app.commands.arguments import finite_number, positive_number

CHANNELS = {"x": "location.x", "y": "location.y", "squash": "squash"}


def add_parser(ops, common) -> None:
    p = ops.add_parser("jump", help="generate a ballistic jump between two contact frames")
    common(p, targets=False)
    p.add_argument("--object", required=True, metavar="NAME", help="the object that jumps")
    p.add_argument("--from", dest="take_off", type=finite_number, required=True,
                   metavar="F1", help="the take-off frame")
    p.add_argument("--to", dest="landing", type=finite_number, required=True,
                   metavar="F2", help="the landing frame")
    height = p.add_mutually_exclusive_group(required=True)
    height.add_argument("--gravity", type=positive_number, metavar="G",
                        help="gravity in scene units per second squared")
    height.add_argument("--apex", type=finite_number, metavar="H",
                        help="the height of the top of the jump (scene units)")
    p.add_argument("--squash", type=finite_number, default=0.25, metavar="AMOUNT",
                   help="squash at the contacts, 0..1 (default 0.25; 0: no squash keys)")


def jump(args, doc):
    """``(new document, summary)``; raises ValueError with the reason."""
    from app.document import Document
    from spline import ballistic
    from spline.fcurve import evaluate

    name = args.object
    if not any(o.name == name for o in doc.objects):
        raise ValueError(f"no object {name!r}")
    if not args.landing > args.take_off:
        raise ValueError(f"--to ({args.landing:g}) must come after --from ({args.take_off:g})")
    if not 0.0 <= args.squash < 1.0:
        raise ValueError(f"--squash must be within 0..1 (got {args.squash:g})")

    def at(prop: str, frame: float) -> float:
        track = doc.track_for(f"{name}/{prop}")
        if track is None:
            return doc.static_value(f"{name}/{prop}")
        return float(evaluate(track.fcurve, [frame])[0])

    start = (args.take_off, at("location.x", args.take_off), at("location.y", args.take_off))
    end = (args.landing, at("location.x", args.landing), at("location.y", args.landing))
    keys = ballistic.ballistic_keys(start, end, gravity=args.gravity, apex=args.apex,
                                    fps=doc.fps, squash=args.squash or None)
    data = doc.to_dict()
    for channel, new_keys in keys.items():
        _splice(data, f"{name}/{CHANNELS[channel]}", new_keys)
    result = Document.from_dict(data, "<document after the jump>")
    written = sum(len(k) for k in keys.values())
    return result, (f"jump of {name!r} from frame {args.take_off:g} to {args.landing:g}: "
                    f"{written} keys on {', '.join(CHANNELS[c] for c in keys)}")


def _splice(data: dict, target: str, new_keys: list[dict]) -> None:
    """Replace the keys of ``target`` within the new keys' frame span by ``new_keys``."""
    first, last = new_keys[0]["frame"], new_keys[-1]["frame"]
    track = next((t for t in data["tracks"] if t["target"] == target), None)
    if track is None:
        data["tracks"].append({"target": target, "keys": list(new_keys)})
        return
    kept = [k for k in track["keys"] if not first <= k["frame"] <= last]
    track["keys"] = sorted(kept + list(new_keys), key=lambda k: k["frame"])
