"""The document's sound in the editor: its waveform in the Timeline (dragged sideways it
moves the sound's offset), playback in step with the play loop, audible scrubbing, and
the Sound pop-up that attaches one.

Decoding is :mod:`app.editor.sound_file` (cached per file and modification time).
Playback is a miniaudio device fed by a generator that reads the decoded samples from a
position the editor sets each frame: while playing the position follows the frame clock
(re-synchronised when they drift apart by more than ``RESYNC_SECONDS``); when the
current frame changes while stopped (scrubbing) a short slice from the new place plays.
Without an audio device, playback is skipped with one status-bar note and the waveform
still draws.
"""

from __future__ import annotations

import os
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from imgui_bundle import imgui

from app.editor import panel_common as pc
from app.editor import sound_file
from app.editor.playback import rgba
from app.editor.state import EditorState

STRIP_HEIGHT = 40.0
SCRUB_SECONDS = 0.08  # how much a scrub step plays (about two frames at 24 fps)
RESYNC_SECONDS = 0.1
POPUP = "##sound"

STRIP_BG = rgba(0.13, 0.17, 0.20)
WAVE = rgba(0.35, 0.75, 0.95)
STRIP_TEXT = rgba(0.75, 0.85, 0.92)
NO_DEVICE_NOTE = "Sound: no audio device, playback is skipped (the waveform still shows)"


@dataclass
class _Cache:
    key: tuple | None = None
    sound: sound_file.DecodedSound | None = None
    error: str | None = None


@dataclass
class SoundUI:
    cache: _Cache = field(default_factory=_Cache)
    reported: str | None = None  # the last load error posted (posted once per error)
    player: Player | None = None
    last_frame: float | None = None
    drag: tuple[float, float] | None = None  # dragging the strip: (mouse x, offset) at start
    device_failed: bool = False  # no audio device: tried once, noted once
    # The Sound pop-up's fields.
    path_text: str = ""
    offset: float = 1.0
    volume: float = 1.0


ui_for = pc.PerEditor(SoundUI)


def base_dir(state: EditorState) -> Path | None:
    return state.path.parent if state.path is not None else None


def current(state: EditorState) -> sound_file.DecodedSound | None:
    """The document's decoded sound (None: none, or it cannot be read: one note says why)."""
    doc_sound = state.doc.sound
    ui = ui_for(state)
    if doc_sound is None:
        return None
    folder = base_dir(state)
    try:
        path = sound_file_path(doc_sound.path, folder)
        st = path.stat()
        key = (str(path), st.st_mtime_ns, st.st_size)
    except (OSError, ValueError) as err:
        key = (doc_sound.path, str(folder), str(err))
    if ui.cache.key != key:
        ui.cache = _Cache(key)
        try:
            ui.cache.sound = sound_file.load(doc_sound.path, folder)
        except sound_file.SoundError as err:
            ui.cache.error = str(err)
    if ui.cache.error and ui.reported != ui.cache.error:
        ui.reported = ui.cache.error
        state.notify(f"Sound: {ui.cache.error}")
    return ui.cache.sound


def sound_file_path(name: str, folder: Path | None) -> Path:
    from app.document import sound_file as resolve

    return resolve(name, folder)


def seconds_at(state: EditorState, frame) -> np.ndarray:
    """Time into the sound (seconds) at document frame(s) ``frame``."""
    return (np.asarray(frame, dtype=float) - float(state.doc.sound.offset)) / float(state.doc.fps)


# -- the waveform -------------------------------------------------------------------------
def draw_waveform(dl, state: EditorState, view, x0: float, y0: float, x1: float, y1: float
                  ) -> None:
    """The sound's peak envelope between x0 and x1, mirrored about the strip's middle."""
    dl.add_rect_filled((x0, y0), (x1, y1), STRIP_BG)
    snd = current(state)
    doc_sound = state.doc.sound
    label = Path(doc_sound.path).name if doc_sound is not None else ""
    if snd is not None and len(snd.envelope):
        cols = np.arange(int(x0), int(np.ceil(x1)), dtype=float)
        t_lo = seconds_at(state, view.x_to_frame(cols))
        t_hi = seconds_at(state, view.x_to_frame(cols + 1.0))
        peaks = sound_file.column_peaks(snd, t_lo, t_hi) * float(doc_sound.volume)
        mid, half = (y0 + y1) / 2, (y1 - y0) / 2 - 2
        for x, p in zip(cols[peaks > 0].tolist(), peaks[peaks > 0].tolist(), strict=True):
            h = max(min(p, 1.0) * half, 0.5)
            dl.add_rect_filled((x, mid - h), (x + 1, mid + h), WAVE)
    elif ui_for(state).cache.error:
        label += "  (cannot be read)"
    dl.add_text((x0 + 4, y0 + 2), STRIP_TEXT, label)


def strip_interact(state: EditorState, view, rect, mx: float, my: float) -> bool:
    """Dragging the waveform sideways moves the sound's offset in whole frames (one undo
    step; Esc / right click cancels). True when the strip took the mouse."""
    ui = ui_for(state)
    snd = state.doc.sound
    if ui.drag is not None:
        if snd is None or not state.dragging:
            ui.drag = None
            return False
        x0, offset = ui.drag
        if pc.cancel_pressed():
            snd.offset = offset
            state.touch([])
            state.cancel_drag()
            ui.drag = None
            return True
        new = offset + round((mx - x0) / view.px_per_frame)
        if new != snd.offset:
            snd.offset = float(new)
            state.touch([])
        if not imgui.is_mouse_down(imgui.MouseButton_.left):
            state.end_drag()
            ui.drag = None
        return True
    x0, y0, x1, y1 = rect
    if snd is None or not (x0 <= mx <= x1 and y0 <= my <= y1):
        return False
    if imgui.is_mouse_clicked(imgui.MouseButton_.left):
        state.begin_drag("Move sound")
        ui.drag = (float(mx), float(snd.offset))
        return True
    return False


# -- playback -------------------------------------------------------------------------
def open_device(sample_rate: int):
    """A started-later miniaudio playback device (mono float32); raises if none."""
    import miniaudio

    with _quiet_stderr():
        return miniaudio.PlaybackDevice(output_format=miniaudio.SampleFormat.FLOAT32,
                                        nchannels=1, sample_rate=sample_rate,
                                        app_name="Inbetween")


@contextmanager
def _quiet_stderr():
    """Silence the C libraries' own complaints while a device is looked for (ALSA prints
    dozens of lines on a machine without a sound card); the editor says it in one note."""
    try:
        saved = os.dup(2)
        devnull = os.open(os.devnull, os.O_WRONLY)
    except OSError:  # no file descriptors to spare: let them talk
        yield
        return
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


class Player:
    """Feeds a playback device from the decoded samples, from where ``cue`` says."""

    def __init__(self, sound: sound_file.DecodedSound, device) -> None:
        self.sound = sound
        self.device = device
        self.lock = threading.Lock()
        self.position = 0  # next sample to play
        self.stop_at: int | None = 0  # None: play on; else stop at this sample
        self.volume = 1.0
        stream = self._stream()
        next(stream)
        device.start(stream)

    def _stream(self):
        frames = yield b""
        while True:
            with self.lock:
                start = self.position
                end = start + int(frames)
                if self.stop_at is not None:
                    end = min(end, max(self.stop_at, start))
                chunk = np.zeros(int(frames), dtype=np.float32)
                lo, hi = max(start, 0), min(end, len(self.sound.samples))
                if hi > lo:
                    chunk[lo - start:hi - start] = self.sound.samples[lo:hi] * self.volume
                self.position = start + int(frames)
            frames = yield chunk.tobytes()

    def cue(self, sample: int, until: int | None) -> None:
        with self.lock:
            self.position = int(sample)
            self.stop_at = until

    def drift(self, sample: int) -> int:
        with self.lock:
            return abs(self.position - int(sample))

    def silence(self) -> None:
        with self.lock:
            self.stop_at = self.position

    def close(self) -> None:
        try:
            self.device.close()
        except Exception:  # closing a device that already failed must not stop the editor
            pass


def follow(state: EditorState) -> None:
    """Once per UI frame, after the frame clock: keep the sound where the editor is."""
    ui = ui_for(state)
    frame, last = float(state.frame), ui.last_frame
    ui.last_frame = frame
    if state.doc.sound is None:
        release(state)
        return
    snd = current(state)
    if snd is None:
        return
    scrubbed = last is not None and frame != last and not state.playing
    if not state.playing and not scrubbed:
        if ui.player is not None:
            ui.player.silence()
        return
    player = _player(state, snd)
    if player is None:
        return
    player.volume = float(state.doc.sound.volume)
    sample = int(round(float(seconds_at(state, frame)) * snd.sample_rate))
    if state.playing:
        if player.stop_at is not None or player.drift(sample) > RESYNC_SECONDS * snd.sample_rate:
            player.cue(sample, None)
    else:
        player.cue(sample, sample + int(SCRUB_SECONDS * snd.sample_rate))


def _player(state: EditorState, snd: sound_file.DecodedSound) -> Player | None:
    ui = ui_for(state)
    if ui.player is not None and ui.player.sound is snd:
        return ui.player
    release(state)
    if ui.device_failed:
        return None
    try:
        ui.player = Player(snd, open_device(snd.sample_rate))
    except Exception:  # no device, no backend, a busy device: the editor works on, silent
        ui.device_failed = True
        state.notify(NO_DEVICE_NOTE)
        return None
    return ui.player


def release(state: EditorState) -> None:
    """Close the playback device (the document's sound went, or the editor closes)."""
    ui = ui_for(state)
    if ui.player is not None:
        ui.player.close()
        ui.player = None


# -- attaching a sound (the Timeline's Sound pop-up) --------------------------------------
def attach(state: EditorState, path: str, offset: float, volume: float = 1.0) -> bool:
    """Make ``path`` (relative to the document's folder) the document's sound, one undo
    step. A file that cannot be read or decoded is one status-bar line and nothing
    changes."""
    from app.document import Sound

    path = path.strip()
    if state.path is None:
        state.notify("Sound: save the document first (the sound's path is relative to "
                     "its folder); nothing changed")
        return False
    if not path:
        state.notify("Sound: give the file's path, relative to the document's folder")
        return False
    if not 0.0 <= volume <= 1.0:
        state.notify(f"Sound: volume must be within 0..1 (got {volume:g}); nothing changed")
        return False
    try:
        decoded = sound_file.load(path, base_dir(state))
    except sound_file.SoundError as err:
        state.notify(f"Sound: {err}; nothing changed")
        return False
    with state.edit("Attach sound"):
        state.doc.sound = Sound(path, float(offset), float(volume))
        state.touch([])
    ui = ui_for(state)
    ui.cache = _Cache(None, decoded)  # re-keyed on the next look
    return True


def detach(state: EditorState) -> None:
    if state.doc.sound is None:
        return
    with state.edit("Remove sound"):
        state.doc.sound = None
        state.touch([])
    release(state)


def open_popup(state: EditorState) -> None:
    ui = ui_for(state)
    snd = state.doc.sound
    ui.path_text = snd.path if snd is not None else ""
    ui.offset = float(snd.offset) if snd is not None else float(state.doc.frame_start)
    ui.volume = float(snd.volume) if snd is not None else 1.0
    imgui.open_popup(POPUP)


def popup(state: EditorState) -> None:
    """The Sound pop-up: file (relative to the document), offset in frames, volume."""
    if not imgui.begin_popup(POPUP):
        return
    ui = ui_for(state)
    imgui.text("Sound (WAV, FLAC, Ogg Vorbis, MP3)")
    if state.path is None:
        imgui.text_disabled("Save the document first: the sound's path is relative to it")
    imgui.set_next_item_width(260)
    _, ui.path_text = imgui.input_text("File", ui.path_text)
    state.record_item("sound:path")
    imgui.set_next_item_width(120)
    _, ui.offset = imgui.input_float("Offset (frame)", ui.offset, 1.0, 10.0, "%g")
    state.record_item("sound:offset")
    imgui.set_next_item_width(120)
    _, ui.volume = imgui.slider_float("Volume", ui.volume, 0.0, 1.0)
    state.record_item("sound:volume")
    if imgui.button("Attach"):
        if attach(state, ui.path_text, ui.offset, ui.volume):
            imgui.close_current_popup()
    state.record_item("sound:attach")
    imgui.same_line()
    imgui.begin_disabled(state.doc.sound is None)
    if imgui.button("Remove"):
        detach(state)
        imgui.close_current_popup()
    imgui.end_disabled()
    state.record_item("sound:remove")
    imgui.end_popup()
