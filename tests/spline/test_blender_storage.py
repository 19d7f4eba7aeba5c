"""Blender stores keys in float32 with RNA limits: the engine follows what it stores."""

import numpy as np

from spline import FCurve, Key


def _track(keys, **kw):
    return {"keys": keys, "extrapolation": kw.get("extrapolation", "constant"),
            "auto_smoothing": "none", "cycles": None}


def test_negative_amplitude_acts_as_zero():
    # amplitude has an RNA minimum of 0 in Blender: a negative value behaves as 0
    frames = np.linspace(7, 10, 31)

    def elastic(amplitude):
        keys = [{"frame": 7, "value": 7, "interpolation": "elastic", "easing": "ease_out",
                 "amplitude": amplitude}, {"frame": 10, "value": 10}]
        return FCurve.from_dict(_track(keys)).evaluate(frames)

    np.testing.assert_array_equal(elastic(-1.83), elastic(0.0))
    assert not np.array_equal(elastic(0.5), elastic(0.0))  # amplitude does matter


def test_select_left_handle_is_read_from_a_track_dict():
    key = {"frame": 4, "value": 1, "handle_left_type": "aligned", "handle_right_type": "aligned",
           "handle_left": [3, 2], "handle_right": [5.5, 0]}
    for selected in (False, True):
        from_dict = FCurve.from_dict(_track([dict(key, select_left_handle=selected),
                                             {"frame": 9, "value": -2}]))
        direct = FCurve([Key(4, 1, handle_left_type="aligned", handle_right_type="aligned",
                             handle_left=(3, 2), handle_right=(5.5, 0),
                             select_left_handle=selected), Key(9, -2)])
        direct.update()
        np.testing.assert_array_equal(from_dict.handles(), direct.handles())
        # the selected side wins: it keeps its place, the other one turns to oppose it
        kept = (3, 2) if selected else (5.5, 0)
        side = 0 if selected else 1
        np.testing.assert_allclose(from_dict.handles()[0][side], kept, atol=1e-6)  # float32


def test_frames_equal_in_float32_keep_input_order_and_the_later_key_wins():
    # 1.00000001 and 1.0 are the same float32 frame: a tie, so the input order stays and
    # the merge of keys closer than 0.01 frames keeps the later one (value 2)
    fc = FCurve.from_dict(_track([{"frame": 1.00000001, "value": 5}, {"frame": 1.0, "value": 2},
                                  {"frame": 3, "value": 0}]))
    assert len(fc.keys) == 2
    assert fc.keys[0].value == 2


def test_handles_equal_to_the_key_in_float32_are_not_swapped():
    # both handles sit on the key once rounded to float32: neither is on the wrong side
    keys = [{"frame": 1.0, "value": 0.0, "handle_left_type": "free", "handle_right_type": "free",
             "handle_left": [1.00000001, 2.0], "handle_right": [0.99999999, -1.0]},
            {"frame": 3.0, "value": 1.0}]
    fc = FCurve.from_dict(_track(keys, extrapolation="linear"))
    left, right = fc.handles()[0]
    assert left[1] == 2.0 and right[1] == -1.0  # the values stay on their own sides
