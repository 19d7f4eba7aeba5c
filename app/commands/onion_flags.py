"""``inbetween render`` flags for the onion skins (the document's ``onion`` settings,
overridden for one render): --onion-before N, --onion-after N, --onion-step N,
--onion-mode frames|keyframes, --onion-opacity X, --onion-before-color R,G,B,
--onion-after-color R,G,B, --onion-falloff / --no-onion-falloff. They apply when the
``onion`` overlay is drawn (``--overlays onion``)."""

from __future__ import annotations

import argparse

from app.messages import quoted
from app.vocabulary import MAX_ONION_GHOSTS, ONION_MODES


def _int_within(lo: int, hi: int):
    def parse(text: str) -> int:
        t = text.strip()
        if not (t.isdigit() and len(t) <= 6):
            raise argparse.ArgumentTypeError(f"not a whole number: {quoted(text)}")
        value = int(t)
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be within {lo}..{hi}: {quoted(text)}")
        return value
    return parse


def _unit(text: str) -> float:
    from app.commands.arguments import finite_number

    value = finite_number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be within 0..1: {quoted(text)}")
    return value


def _color(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"must be R,G,B (each 0..1): {quoted(text)}")
    try:
        return tuple(_unit(p) for p in parts)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            f"must be R,G,B (each 0..1): {quoted(text)}") from None


def add_onion_flags(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group(
        "onion skins", "Override the document's onion-skin settings for --overlays onion.")
    ghosts = _int_within(0, MAX_ONION_GHOSTS)
    group.add_argument("--onion-before", type=ghosts, metavar="N",
                       help=f"ghosts before the frame (0..{MAX_ONION_GHOSTS})")
    group.add_argument("--onion-after", type=ghosts, metavar="N",
                       help=f"ghosts after the frame (0..{MAX_ONION_GHOSTS})")
    group.add_argument("--onion-step", type=_int_within(1, 100_000), metavar="N",
                       help="frames between ghosts (frames mode)")
    group.add_argument("--onion-mode", choices=ONION_MODES,
                       help="ghosts every step frames, or at the neighbouring keyframes")
    group.add_argument("--onion-opacity", type=_unit, metavar="X",
                       help="opacity of the nearest ghost (0..1)")
    group.add_argument("--onion-before-color", type=_color, metavar="R,G,B")
    group.add_argument("--onion-after-color", type=_color, metavar="R,G,B")
    group.add_argument("--onion-falloff", action=argparse.BooleanOptionalAction, default=None,
                       help="further ghosts fade (opacity / k); --no-onion-falloff: all alike")


def apply_onion_flags(args: argparse.Namespace, doc) -> None:
    """Put the flags given into ``doc.onion`` (the others keep the document's values)."""
    for name in ("before", "after", "step", "mode", "opacity", "before_color", "after_color",
                 "falloff"):
        value = getattr(args, f"onion_{name}", None)
        if value is not None:
            setattr(doc.onion, name, value)
