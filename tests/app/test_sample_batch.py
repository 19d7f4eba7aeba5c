"""``sample`` evaluates many tracks in batches: the values equal each curve's own."""

import numpy as np
import pytest

import app.commands.sample as sample
from app.document import load


@pytest.mark.parametrize("demo", ["ball", "lamp", "pendulum"])
def test_batched_values_equal_each_curve_evaluated_alone(demo, monkeypatch):
    doc = load(f"assets/{demo}.json")
    frames = np.linspace(-50.0, 200.0, 501)
    monkeypatch.setattr(sample, "_BATCH_VALUES", 3 * frames.size)  # several batches
    targets = [track.target for track in doc.tracks]
    results = sample._sample(doc, targets, frames, with_handles=True)
    for track in doc.tracks:
        alone = np.asarray(track.fcurve.evaluate(frames), dtype=float)
        assert np.array_equal(results[track.target]["values"], alone)
        assert np.array_equal(results[track.target]["handles"], track.fcurve.handles())
