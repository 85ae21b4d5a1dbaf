# SPDX-License-Identifier: GPL-3.0-or-later
"""Decode a song once, in blocks, into the two rates the analysis needs: 16 kHz mono for the
paper's features and the beat tracker's own rate (22.05 kHz for BeatNet, 44.1 kHz for madmom's
networks: each was trained at its rate).

Streaming keeps memory proportional to the output, not to the decoded file: a one-hour 44.1 kHz
stereo song would be 1.3 GB as float32 at once; here it passes through in 10-s blocks.
soundfile (libsndfile 1.2) reads WAV, FLAC, Ogg Vorbis and MP3; other containers go through
audioread when a backend for them is installed.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputFileError

FEATURE_SR = 16000
BEAT_SR = 44100  # madmom's networks
BLOCK_SECONDS = 10.0
SILENCE_PEAK = 10 ** (-80 / 20)  # -80 dBFS: quieter than this is taken as no sound at all
READABLE = "WAV, FLAC, Ogg Vorbis or MP3"


@dataclass
class DecodedSong:
    """Mono float32 samples at 16 kHz (``audio``) and at ``beat_rate`` (``beat_audio``, None if not asked)."""

    path: str
    audio: np.ndarray
    beat_audio: np.ndarray | None
    beat_rate: int | None
    source_rate: int
    channels: int
    duration: float
    warnings: list[str] = field(default_factory=list)


def decode(path, beat_rate: int | None = None, progress=None) -> DecodedSong:
    """Decode ``path`` to mono 16 kHz and, unless ``beat_rate`` is None, mono at ``beat_rate`` for
    the beat tracker; ``progress(seconds_done, seconds_total)`` per block."""
    path = Path(path)
    if not path.exists():
        raise InputFileError(path, "audio file not found")
    if path.is_dir():
        raise InputFileError(path, "is a folder, not an audio file")
    if path.stat().st_size == 0:
        raise InputFileError(path, "empty file (0 bytes)")
    import soundfile

    try:
        handle = soundfile.SoundFile(str(path))
    except (soundfile.LibsndfileError, RuntimeError, TypeError):
        return _decode_with_audioread(path, beat_rate)
    with handle:
        return _decode_blocks(path, handle, beat_rate, progress)


def _decode_blocks(path, handle, beat_rate, progress) -> DecodedSong:
    import soxr

    rate, channels, declared = int(handle.samplerate), int(handle.channels), int(handle.frames)
    to_feature = soxr.ResampleStream(rate, FEATURE_SR, 1, dtype="float32")
    to_beat = soxr.ResampleStream(rate, beat_rate, 1, dtype="float32") if beat_rate else None
    feature_out = _Growing(declared * FEATURE_SR / rate)
    beat_out = _Growing(declared * beat_rate / rate) if beat_rate else None
    block = max(1, int(BLOCK_SECONDS * rate))
    done = 0
    total_seconds = declared / rate if declared > 0 else float("nan")
    while True:
        try:
            data = handle.read(block, dtype="float32", always_2d=True)
        except (RuntimeError, ValueError) as exc:
            raise InputFileError(path, f"corrupt audio after {done / rate:.1f} s ({exc})") from None
        last = len(data) < block
        mono = data.mean(axis=1) if channels > 1 else data[:, 0]
        if not np.isfinite(mono).all():
            raise InputFileError(path, f"holds NaN or infinite samples near {done / rate:.1f} s")
        feature_out.append(to_feature.resample_chunk(mono, last=last))
        if beat_out is not None:
            beat_out.append(mono if rate == beat_rate else to_beat.resample_chunk(mono, last=last))
        done += len(data)
        if progress:
            progress(done / rate, total_seconds)
        if last:
            break
    if declared > 0 and done < 0.98 * declared:
        raise InputFileError(
            path, f"truncated: its header says {declared / rate:.1f} s but only {done / rate:.1f} s decode"
        )
    audio = feature_out.result()
    beat_audio = beat_out.result() if beat_out is not None else None
    return _checked(DecodedSong(str(path), audio, beat_audio, beat_rate, rate, channels, done / rate))


class _Growing:
    """A float32 buffer filled block by block, allocated once at the expected size (the header's),
    so decoding does not hold a list of blocks and their concatenation at the same time."""

    def __init__(self, expected: float):
        self.data = np.empty(max(int(expected * 1.01) + 4096, 4096), dtype=np.float32)
        self.size = 0

    def append(self, block: np.ndarray) -> None:
        end = self.size + len(block)
        if end > len(self.data):
            self.data = np.concatenate([self.data[: self.size], np.empty(max(end, 2 * self.size), np.float32)])
        self.data[self.size : end] = block
        self.size = end

    def result(self) -> np.ndarray:
        return self.data[: self.size]


def _decode_with_audioread(path, beat_rate) -> DecodedSong:
    """Fallback for containers libsndfile does not read (needs an audioread backend such as FFmpeg)."""
    import warnings

    import audioread
    import librosa

    try:
        with warnings.catch_warnings():
            # librosa warns that soundfile failed (we know: that is why we are here) and that its
            # audioread path is deprecated; neither is news to the user.
            warnings.simplefilter("ignore", (UserWarning, FutureWarning, DeprecationWarning))
            audio, _ = librosa.load(str(path), sr=FEATURE_SR, mono=True)
            beat = librosa.load(str(path), sr=beat_rate, mono=True)[0] if beat_rate else None
    except (audioread.exceptions.NoBackendError, audioread.exceptions.DecodeError, EOFError, RuntimeError):
        raise InputFileError(path, f"not an audio file this add-on can read ({READABLE})") from None
    song = DecodedSong(str(path), audio.astype(np.float32), beat, beat_rate, FEATURE_SR, 1, len(audio) / FEATURE_SR)
    return _checked(song)


def _checked(song: DecodedSong) -> DecodedSong:
    if song.audio.size == 0:
        raise InputFileError(song.path, "holds no audio samples")
    if float(np.abs(song.audio).max()) < SILENCE_PEAK:
        raise InputFileError(song.path, "is silent (no sample above -80 dBFS): there is no music to dance to")
    return song
