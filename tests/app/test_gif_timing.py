"""GIF delays (1/100 s units) add up to the document's time, as encoders do it."""

import io

import pytest
from PIL import Image

from app.render.output import FrameWriter, gif_durations


@pytest.mark.parametrize("fps", [24, 25, 30, 12, 23.976])
def test_delays_end_each_frame_at_its_exact_time_rounded_to_a_centisecond(fps):
    delays = gif_durations(97, fps)
    elapsed = 0
    for i, delay in enumerate(delays):
        assert delay % 10 == 0 and delay >= 20
        elapsed += delay
        assert abs(elapsed - (i + 1) * 1000.0 / fps) <= 5.0  # never drifts past half a unit


def test_a_24_fps_gif_alternates_40_and_50_ms_and_lasts_one_second(tmp_path):
    size = (4, 2)
    writer = FrameWriter(None, size, 24, gif=tmp_path / "a.gif")
    for frame in range(24):
        writer.add(frame, bytes([frame * 10 % 256]) * (size[0] * size[1] * 3))
    writer.close()
    with Image.open(io.BytesIO((tmp_path / "a.gif").read_bytes())) as gif:
        delays = []
        for index in range(gif.n_frames):
            gif.seek(index)
            delays.append(gif.info["duration"])
    assert set(delays) == {40, 50} and sum(delays) == 1000
