"""Argument types shared by the subcommands: one parser per kind of value, one wording.

Each raises ``argparse.ArgumentTypeError`` so argparse reports
``inbetween COMMAND: error: argument --x: <reason>`` with exit status 2.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable

_NUMBER = r"-?(?:\d+(?:\.\d*)?|\.\d+)"
# "A-B", "A:B", "A..B" or a single "A"; both ends inclusive, as animators count frames
_RANGE = re.compile(rf"^\s*({_NUMBER})\s*(?:(?:-|:|\.\.)\s*({_NUMBER}))?\s*$")
_SIZE = re.compile(r"^\s*(\d+)\s*[xX×]\s*(\d+)\s*$")


def finite_number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number: {text!r}")
    return value


def positive_number(text: str) -> float:
    value = finite_number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0: {text!r}")
    return value


def non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0: {text!r}")
    return value


def frame_range(text: str) -> tuple[float, float]:
    """``"A-B"`` (also ``A:B``, ``A..B``) or ``"A"`` → the inclusive range (A, B)."""
    match = _RANGE.match(text)
    if not match:
        raise argparse.ArgumentTypeError(f"expected A-B (e.g. 1-48), got {text!r}")
    first = float(match.group(1))
    last = float(match.group(2)) if match.group(2) is not None else first
    if last < first:
        raise argparse.ArgumentTypeError(f"range ends before it starts: {text!r}")
    return first, last


def whole_frame_range(text: str) -> tuple[int, int]:
    """:func:`frame_range` for commands that work frame by frame (whole numbers only)."""
    first, last = frame_range(text)
    if not (first.is_integer() and last.is_integer()):
        raise argparse.ArgumentTypeError(f"expected A-B with whole frame numbers, got {text!r}")
    return int(first), int(last)


def image_size(min_side: int, max_side: int) -> Callable[[str], tuple[int, int]]:
    """A parser of ``WxH`` with both sides in ``min_side..max_side`` pixels."""

    def parse(text: str) -> tuple[int, int]:
        match = _SIZE.match(text)
        if not match:
            raise argparse.ArgumentTypeError(f"expected WxH such as 1280x720, got {text!r}")
        width, height = int(match.group(1)), int(match.group(2))
        if not (min_side <= width <= max_side and min_side <= height <= max_side):
            raise argparse.ArgumentTypeError(
                f"width and height must be {min_side}..{max_side}: {text!r}")
        return width, height

    return parse
