"""Reading the document's sound: WAV, FLAC, Ogg Vorbis or MP3, decoded by miniaudio to
mono float32 samples, and its peak envelope for drawing a waveform.

The file is named by the document (so it may be hostile): it is found only inside the
document's folder (:func:`app.document.sound_file`), read as a bounded regular file
(:data:`app.limits.MAX_SOUND_BYTES`) and its duration is checked from its header before
anything is decoded (:data:`app.limits.MAX_SOUND_SECONDS`). Every failure is a
:class:`SoundError` whose text is one line naming the file and the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.limits import MAX_SOUND_BYTES, MAX_SOUND_SECONDS

ENVELOPE_BLOCK = 64  # samples per envelope bucket (a pixel column never needs finer)


class SoundError(ValueError):
    """A sound that cannot be used; ``str()`` is the one-line message."""


@dataclass(frozen=True)
class DecodedSound:
    samples: np.ndarray  # mono float32, -1..1
    sample_rate: int
    envelope: np.ndarray  # peak |sample| per ENVELOPE_BLOCK samples, float32

    @property
    def duration(self) -> float:
        return len(self.samples) / float(self.sample_rate)


def _info(data: bytes, name: str):
    """The header of a sound file (sample rate, frames, duration), by its magic bytes."""
    import miniaudio

    probes = []
    if data[:4] in (b"RIFF", b"RIFX", b"RF64"):
        probes = [miniaudio.wav_get_info]
    elif data[:4] == b"fLaC":
        probes = [miniaudio.flac_get_info]
    elif data[:4] == b"OggS":
        probes = [miniaudio.vorbis_get_info]
    elif data[:3] == b"ID3" or (len(data) > 1 and data[0] == 0xFF and data[1] & 0xE0 == 0xE0):
        probes = [miniaudio.mp3_get_info]
    if not probes:
        raise SoundError(f"{name}: not a WAV, FLAC, Ogg Vorbis or MP3 file")
    try:
        return probes[0](data)
    except miniaudio.MiniaudioError as err:
        raise SoundError(f"{name}: cannot read the sound's header ({err})") from None


def decode(data: bytes, name: str) -> DecodedSound:
    """Decode a sound file's bytes (mono, its own sample rate)."""
    import miniaudio

    info = _info(data, name)
    rate = int(info.sample_rate)
    if not 1000 <= rate <= 384000:
        raise SoundError(f"{name}: sample rate {rate} Hz is outside 1,000..384,000")
    if info.duration > MAX_SOUND_SECONDS:
        raise SoundError(f"{name}: {info.duration:.0f} s long, more than the limit of "
                         f"{MAX_SOUND_SECONDS} s for a sound")
    try:
        decoded = miniaudio.decode(data, output_format=miniaudio.SampleFormat.FLOAT32,
                                   nchannels=1, sample_rate=rate)
    except miniaudio.MiniaudioError as err:
        raise SoundError(f"{name}: cannot decode the sound ({err})") from None
    samples = np.frombuffer(decoded.samples, dtype=np.float32).copy()
    if len(samples) > MAX_SOUND_SECONDS * rate:  # a header that lied about its length
        raise SoundError(f"{name}: longer than the limit of {MAX_SOUND_SECONDS} s for a sound")
    return DecodedSound(samples, rate, peak_envelope(samples))


def peak_envelope(samples: np.ndarray, block: int = ENVELOPE_BLOCK) -> np.ndarray:
    """Peak |sample| of each block of ``block`` samples (the last block may be short)."""
    if not len(samples):
        return np.zeros(0, dtype=np.float32)
    starts = np.arange(0, len(samples), block)
    return np.maximum.reduceat(np.abs(samples), starts).astype(np.float32)


def load(name: str, base_dir: Path | None) -> DecodedSound:
    """Find, read and decode the document's sound ``name`` (relative to ``base_dir``)."""
    from app.document import sound_file
    from app.safe_io import UnsafePathError, read_regular_file

    try:
        path = sound_file(name, base_dir)
        data = read_regular_file(path, MAX_SOUND_BYTES, "sound file")
    except UnsafePathError as err:
        raise SoundError(f"{name}: {err}") from None
    except OSError as err:
        raise SoundError(f"{name}: cannot read: {err.strerror or err}") from None
    return decode(data, name)


def column_peaks(sound: DecodedSound, seconds_lo: np.ndarray, seconds_hi: np.ndarray
                 ) -> np.ndarray:
    """The peak of the sound between two times, per pixel column (0 outside the sound)."""
    env = sound.envelope
    per_block = ENVELOPE_BLOCK / float(sound.sample_rate)
    lo = np.floor(np.asarray(seconds_lo) / per_block).astype(np.int64)
    hi = np.ceil(np.asarray(seconds_hi) / per_block).astype(np.int64)
    lo = np.clip(lo, 0, len(env))
    hi = np.clip(np.maximum(hi, lo + 1), 0, len(env))
    out = np.zeros(len(lo), dtype=np.float32)
    inside = np.flatnonzero(hi > lo)
    if len(inside):
        # Columns are left to right, so each one's blocks run up to the next one's first:
        # one reduceat over the blocks the screen shows (the last column ends at its hi).
        starts = lo[inside]
        out[inside] = np.maximum.reduceat(env[:hi[inside[-1]]], starts)
    return out
