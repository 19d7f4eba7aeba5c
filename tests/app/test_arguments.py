"""The argument types shared by the subcommands."""

import argparse

import pytest

from app.commands.arguments import (
    finite_number,
    frame_range,
    image_size,
    non_negative_int,
    positive_number,
    whole_frame_range,
)


def test_frame_ranges_are_inclusive_in_every_spelling():
    assert frame_range("1-48") == (1.0, 48.0)
    assert frame_range("7") == (7.0, 7.0)
    assert frame_range("-5--1") == (-5.0, -1.0)
    assert frame_range("10:20") == (10.0, 20.0)
    assert frame_range("2.5..4") == (2.5, 4.0)
    assert whole_frame_range("-12-12") == (-12, 12)
    for bad in ("5-1", "a-b", "1-", ""):
        with pytest.raises(argparse.ArgumentTypeError):
            frame_range(bad)
    with pytest.raises(argparse.ArgumentTypeError, match="whole frame"):
        whole_frame_range("1.5-3")


def test_sizes_are_checked_against_their_limits():
    parse = image_size(1, 16384)
    assert parse("1280x720") == (1280, 720)
    assert parse(" 64 × 32 ") == (64, 32)
    for bad in ("0x10", "1280", "20000x10", "axb"):
        with pytest.raises(argparse.ArgumentTypeError):
            parse(bad)
    with pytest.raises(argparse.ArgumentTypeError, match="64..8192"):
        image_size(64, 8192)("32x32")


def test_numbers():
    assert finite_number("-2.5") == -2.5
    assert positive_number("0.25") == 0.25
    assert non_negative_int("0") == 0
    for parse, bad in ((finite_number, "inf"), (finite_number, "x"), (positive_number, "0"),
                       (positive_number, "nan"), (non_negative_int, "-1"),
                       (non_negative_int, "1.5")):
        with pytest.raises(argparse.ArgumentTypeError):
            parse(bad)
