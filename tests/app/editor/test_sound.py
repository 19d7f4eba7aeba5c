"""The soundtrack: decoding (WAV written here with the wave module), its waveform in the
Timeline's pixels, attaching it, bad files refused, playback following the frame clock
and scrubbing (through a stand-in device), and no audio device = one note."""

from __future__ import annotations

import wave

import numpy as np
import pytest

from app.document import Sound, save
from app.editor import dope_sheet as ds
from app.editor import sound, sound_file
from app.limits import MAX_SOUND_SECONDS

RATE = 8000


def write_wav(path, seconds, tone_from=0.0, rate=RATE, amplitude=0.8):
    """A mono 16-bit WAV: silence, then a 440 Hz tone from ``tone_from`` seconds."""
    t = np.arange(int(seconds * rate)) / rate
    sig = np.where(t >= tone_from, amplitude * np.sin(2 * np.pi * 440 * t), 0.0)
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes((sig * 32767).astype("<i2").tobytes())
    return sig


@pytest.fixture
def saved(tmp_path, panel_doc):
    path = tmp_path / "shot.json"
    save(panel_doc, path)
    return path


def test_decoding_a_wav_gives_its_samples(tmp_path):
    sig = write_wav(tmp_path / "a.wav", 0.5, 0.1)
    snd = sound_file.load("a.wav", tmp_path)
    assert snd.sample_rate == RATE and len(snd.samples) == len(sig)
    assert np.abs(snd.samples - sig).max() < 1e-3
    env = snd.envelope
    assert len(env) == -(-len(sig) // sound_file.ENVELOPE_BLOCK)
    last = (len(env) - 1) * sound_file.ENVELOPE_BLOCK
    assert env[0] == 0 and env[-1] == pytest.approx(np.abs(sig[last:]).max(), abs=1e-3)


@pytest.mark.parametrize("content,reason", [
    (b"not a sound at all", "not a WAV, FLAC"),
    (b"RIFF\x10\x00\x00\x00WAVEjunk", "cannot read the sound's header"),
])
def test_unreadable_sound_files_are_one_line(tmp_path, content, reason):
    (tmp_path / "bad.wav").write_bytes(content)
    with pytest.raises(sound_file.SoundError) as err:
        sound_file.load("bad.wav", tmp_path)
    assert reason in str(err.value) and "\n" not in str(err.value)


def test_a_file_over_the_size_limit_is_refused_before_reading(tmp_path, monkeypatch):
    write_wav(tmp_path / "big.wav", 0.5)
    monkeypatch.setattr(sound_file, "MAX_SOUND_BYTES", 1000)
    with pytest.raises(sound_file.SoundError, match="more than the limit of 1,000"):
        sound_file.load("big.wav", tmp_path)


def test_too_long_and_outside_files_are_refused(tmp_path, monkeypatch):
    write_wav(tmp_path / "long.wav", 0.5)
    monkeypatch.setattr(sound_file, "MAX_SOUND_SECONDS", 0.25)
    with pytest.raises(sound_file.SoundError, match="more than the limit"):
        sound_file.load("long.wav", tmp_path)
    with pytest.raises(sound_file.SoundError):
        sound_file.load("../elsewhere.wav", tmp_path)
    assert MAX_SOUND_SECONDS >= 60


def test_attach_in_the_popup_then_the_waveform_is_in_the_screenshot(open_editor, saved,
                                                                     tmp_path):
    # Silence for the first second, then a tone: the strip is dark left of the tone's
    # start and shows the waveform after it.
    write_wav(tmp_path / "beat.wav", 3.0, tone_from=1.0)
    ui = open_editor(saved, size=(1280, 1080))
    state = ui.state
    ui.click("timeline:sound_button")
    ui.frames(2)
    ui.click("sound:path")
    ui.type_text("beat.wav")
    ui.click("sound:attach")
    assert state.doc.sound == Sound("beat.wav", 1.0, 1.0)
    ui.frames(2)
    ui.screenshot(tmp_path / "timeline.png")
    rgb = ui.runner.read_rgb().astype(int)
    x0, y0, x1, y1 = ui.rect("timeline:sound")
    view = ds.view_for(state)
    mid = int((y0 + y1) / 2)
    tone_x = float(view.frame_to_x(1 + state.doc.fps * 1.0))  # offset 1: tone at frame 25
    wave_rgb = np.array([sound.WAVE & 255, (sound.WAVE >> 8) & 255, (sound.WAVE >> 16) & 255])

    def is_wave(x):
        return np.abs(rgb[mid, int(x)] - wave_rgb).max() <= 8

    assert all(is_wave(x) for x in np.linspace(tone_x + 6, tone_x + 60, 8))
    assert not any(is_wave(x) for x in np.linspace(float(view.frame_to_x(3)), tone_x - 6, 8))
    state.undo()
    assert state.doc.sound is None


def test_attaching_a_bad_file_changes_nothing(open_editor, saved, tmp_path):
    (tmp_path / "noise.wav").write_bytes(b"\x00" * 100)
    ui = open_editor(saved, size=(1280, 1080))
    state = ui.state
    before = state.text()
    assert not sound.attach(state, "noise.wav", 1.0)
    assert not sound.attach(state, "missing.wav", 1.0)
    assert state.text() == before and not state.history.can_undo
    assert sum("nothing changed" in m for m in state.message_log) == 2


class FakeDevice:
    """Stands in for miniaudio's PlaybackDevice: keeps the stream to pull from."""

    def __init__(self):
        self.stream = None

    def start(self, stream):
        self.stream = stream

    def pull(self, frames):
        return np.frombuffer(self.stream.send(frames), dtype=np.float32)

    def close(self):
        pass


def test_playback_follows_the_frame_clock_and_scrubbing_plays_a_slice(open_editor, saved,
                                                                      tmp_path, monkeypatch):
    sig = write_wav(tmp_path / "beat.wav", 3.0, tone_from=0.0).astype(np.float32)
    device = FakeDevice()
    monkeypatch.setattr(sound, "open_device", lambda rate: device)
    ui = open_editor(saved, size=(1280, 1080))
    state = ui.state
    assert sound.attach(state, "beat.wav", offset=5.0, volume=0.5)
    state.set_frame(17)  # 12 frames after the offset: 0.5 s into the sound
    ui.frames(1)
    got = device.pull(1000)  # a scrub: the slice at 0.5 s, at half volume, then silence
    start = int(0.5 * RATE)
    n = int(sound.SCRUB_SECONDS * RATE)
    assert np.allclose(got[:n], 0.5 * sig[start:start + n], atol=2e-3)
    assert np.all(got[n:] == 0)
    state.playing = True
    ui.frames(1)
    frame = state.frame
    got = device.pull(200)
    at = int(round((frame - 5.0) / state.doc.fps * RATE))
    assert np.allclose(got, 0.5 * sig[at:at + 200], atol=2e-3)


def test_without_an_audio_device_playback_is_skipped_with_one_note(open_editor, saved,
                                                                   tmp_path, monkeypatch):
    write_wav(tmp_path / "beat.wav", 1.0)

    def no_device(rate):
        raise RuntimeError("no backend")

    monkeypatch.setattr(sound, "open_device", no_device)
    ui = open_editor(saved, size=(1280, 1080))
    state = ui.state
    assert sound.attach(state, "beat.wav", 1.0)
    state.playing = True
    ui.frames(5)
    state.playing = False
    for f in (3, 4, 5):
        state.set_frame(f)
        ui.frames(1)
    assert state.message_log.count(sound.NO_DEVICE_NOTE) == 1
    assert "timeline:sound" in state.ui_rects  # the waveform's strip is still drawn


def test_an_unsaved_document_cannot_take_a_sound(open_editor, panel_doc, tmp_path):
    ui = open_editor(panel_doc)  # no file: a relative path would have nothing to be
    assert not sound.attach(ui.state, "beat.wav", 1.0)
    assert ui.state.doc.sound is None and not ui.state.history.can_undo
    assert any("save the document first" in m for m in ui.state.message_log)


def test_dragging_the_waveform_moves_the_offset_in_whole_frames(open_editor, saved, tmp_path):
    write_wav(tmp_path / "beat.wav", 1.0)
    ui = open_editor(saved, size=(1280, 1080))
    state = ui.state
    assert sound.attach(state, "beat.wav", offset=1.0)
    ui.frames(2)
    view = ds.view_for(state)
    x0, y0, x1, y1 = ui.rect("timeline:sound")
    a = (float(round(view.frame_to_x(10))), float(round((y0 + y1) / 2)))
    b = (float(round(a[0] + 6.3 * view.px_per_frame)), a[1])
    ui.drag(a, b)
    assert state.doc.sound.offset == 1 + round((b[0] - a[0]) / view.px_per_frame) == 7
    assert state.history.labels[-1] == "Move sound"
    state.undo()
    assert state.doc.sound.offset == 1.0
