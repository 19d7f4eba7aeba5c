"""The current-frame badge on a ruler never leaves a frame number half hidden."""

from __future__ import annotations

import math

import pytest

from app.editor import dope_sheet as ds
from app.editor import graph_editor as ge

BADGE_HALF = 12.0    # the badge of a two-digit frame is 24 pixels wide
LABEL_HALF = 7.0     # about half the width of a two-digit ruler number
TEXT_ROWS = (3, 12)  # rows of the ruler (from its top) that only numbers draw on


def _text_brightness(ui, ruler: str, x_from: float, x_to: float) -> int:
    """The brightest channel in the ruler's number rows between two columns."""
    _, y0, _, _ = ui.rect(ruler)
    rgb = ui.runner.read_rgb()
    rows = slice(int(y0) + TEXT_ROWS[0], int(y0) + TEXT_ROWS[1])
    cols = slice(math.ceil(x_from), math.floor(x_to))
    return int(rgb[rows, cols].max())


@pytest.mark.parametrize("ruler, view_for", [("graph:ruler", ge.view_for),
                                             ("timeline:ruler", ds.view_for)])
def test_no_number_half_hidden_under_the_badge(open_editor, panel_doc, ruler, view_for):
    ui = open_editor(panel_doc)
    view = view_for(ui.state)
    step, ticks = view.frame_grid(min_px=56.0)
    doc = ui.state.doc
    # A numbered frame inside the range, away from the range marks and the ruler's ends.
    label = next(f for f in ticks.tolist() if doc.frame_start + 2 < f < doc.frame_end - step)
    x_label = float(view.frame_to_x(label))
    left_of_number = (x_label - LABEL_HALF - 2, x_label)

    # Control: with the badge far away the number is drawn where we look.
    ui.state.set_frame(label + step / 2)
    ui.frames(2)
    assert _text_brightness(ui, ruler, *left_of_number) > 120

    # The badge over the right part of the number: none of it may peek out on the left.
    shift = max(1, round(BADGE_HALF / view.px_per_frame))
    x_badge = float(view.frame_to_x(label + shift))
    assert LABEL_HALF - BADGE_HALF < x_badge - BADGE_HALF - x_label < LABEL_HALF  # partly
    ui.state.set_frame(label + shift)
    ui.frames(2)
    peek = (left_of_number[0], min(left_of_number[1], x_badge - BADGE_HALF - 1))
    assert _text_brightness(ui, ruler, *peek) < 90      # only the ruler's background

