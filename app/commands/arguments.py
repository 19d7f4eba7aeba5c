"""Argument types shared by the subcommands: one parser per kind of value, one wording.

Each raises ``argparse.ArgumentTypeError`` so argparse reports
``inbetween: error: argument --x: <reason>`` with exit status 2.

Arguments are as hostile as files: a frame number is refused beyond
±:data:`app.limits.MAX_MAGNITUDE` (``--frame 1e308`` would evaluate to NaN), an
integer with more digits than any real value is refused before ``int()`` sees it
(Python gives up at 4,300 digits), and a refused value is quoted shortened so the
error stays one readable line.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable

from app.limits import MAX_INT_DIGITS, MAX_MAGNITUDE
from app.messages import quoted

_NUMBER = r"-?(?:\d+(?:\.\d*)?|\.\d+)"
# "A-B", "A:B", "A..B" or a single "A"; both ends inclusive, as animators count frames
_RANGE = re.compile(rf"^\s*({_NUMBER})\s*(?:(?:-|:|\.\.)\s*({_NUMBER}))?\s*$")
# Six digits a side is far beyond any image size limit and keeps int() cheap.
_SIZE = re.compile(r"^\s*(\d{1,6})\s*[xX×]\s*(\d{1,6})\s*$")


def finite_number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {quoted(text)}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number: {quoted(text)}")
    return value


def frame_number(text: str) -> float:
    """A frame number within ±MAX_MAGNITUDE (the document's own bound); a number too
    long for a double (``1`` and 400 zeros reads as infinity) is refused as too large."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {quoted(text)}") from None
    if math.isnan(value):
        raise argparse.ArgumentTypeError(f"must be a finite number: {quoted(text)}")
    if not abs(value) <= MAX_MAGNITUDE:
        raise argparse.ArgumentTypeError(
            f"must be within ±{MAX_MAGNITUDE:g}: {quoted(text)}")
    return value


def positive_number(text: str) -> float:
    value = finite_number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0: {quoted(text)}")
    return value


def non_negative_int(text: str) -> int:
    digits = text.strip().lstrip("+-")
    if len(digits) > MAX_INT_DIGITS:
        raise argparse.ArgumentTypeError(
            f"has more than {MAX_INT_DIGITS} digits: {quoted(text)}")
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {quoted(text)}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0: {quoted(text)}")
    return value


def frame_range(text: str) -> tuple[float, float]:
    """``"A-B"`` (also ``A:B``, ``A..B``) or ``"A"`` → the inclusive range (A, B).

    Both ends must lie within ±MAX_MAGNITUDE; how many frames the range holds
    is up to the command (it knows its step), see :func:`app.limits.frame_count`.
    """
    match = _RANGE.match(text)
    if not match:
        raise argparse.ArgumentTypeError(f"expected A-B (e.g. 1-48), got {quoted(text)}")
    first = float(match.group(1))
    last = float(match.group(2)) if match.group(2) is not None else first
    if not (abs(first) <= MAX_MAGNITUDE and abs(last) <= MAX_MAGNITUDE):
        raise argparse.ArgumentTypeError(
            f"frames must be within ±{MAX_MAGNITUDE:g}: {quoted(text)}")
    if last < first:
        raise argparse.ArgumentTypeError(f"range ends before it starts: {quoted(text)}")
    return first, last


def whole_frame_range(text: str) -> tuple[int, int]:
    """:func:`frame_range` for commands that work frame by frame (whole numbers only)."""
    first, last = frame_range(text)
    if not (first.is_integer() and last.is_integer()):
        raise argparse.ArgumentTypeError(
            f"expected A-B with whole frame numbers, got {quoted(text)}")
    return int(first), int(last)


def image_size(min_side: int, max_side: int) -> Callable[[str], tuple[int, int]]:
    """A parser of ``WxH`` with both sides in ``min_side..max_side`` pixels."""

    def parse(text: str) -> tuple[int, int]:
        match = _SIZE.match(text)
        if not match:
            raise argparse.ArgumentTypeError(
                f"expected WxH such as 1280x720, got {quoted(text)}")
        width, height = int(match.group(1)), int(match.group(2))
        if not (min_side <= width <= max_side and min_side <= height <= max_side):
            raise argparse.ArgumentTypeError(
                f"width and height must be {min_side}..{max_side}: {quoted(text)}")
        return width, height

    return parse
