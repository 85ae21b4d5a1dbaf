# SPDX-License-Identifier: GPL-3.0-or-later
"""The paper's per-unit music features (section 5.1), from 16 kHz mono audio, with librosa.

A unit is 2 s = 32000 samples = 200 frames of hop 160 (100 frames per second, the same grid as
madmom's beat activation). Frames are centred (frame k at sample 160 k), so unit u holds frames
200 u .. 200 u + 199. The song is zero-padded to whole units; the last unit is flagged partial.

One normalisation for all three curves: levels are relative to the song's own loudest frame, so a
quiet master and a loud one give the same features:
- log-mel [1, 96, 200]: 96 mel bands (n_fft 512, up to 8 kHz) in dB below the song's loudest
  band-frame, floored at -80 dB, mapped linearly to [-1, 1];
- rhythm [2, 200]: row 0 the onset strength with SuperFlux vibrato suppression (Böck and Widmer
  2013: a maximum filter of 3 mel bands across frequency, difference at lag 2), divided by the
  song's 99th percentile and clipped to [0, 2]; row 1 the RMS energy in dB below the song's loudest
  frame, floored at -80 dB, mapped to [-1, 1].
"""

import numpy as np

from .audio import FEATURE_SR

HOP = 160
N_FFT = 512
N_MELS = 96
FRAMES_PER_UNIT = 200
UNIT_SAMPLES = HOP * FRAMES_PER_UNIT  # 32000 = 2 s
FRAME_RATE = FEATURE_SR / HOP  # 100 frames per second
DB_RANGE = 80.0


def pad_to_units(audio: np.ndarray) -> tuple[np.ndarray, int, bool]:
    """Zero-pad to whole units: (padded audio, unit count, whether the last unit is partial)."""
    n_units = max(1, int(np.ceil(len(audio) / UNIT_SAMPLES)))
    padded = np.zeros(n_units * UNIT_SAMPLES, dtype=np.float32)
    padded[: len(audio)] = audio
    return padded, n_units, len(audio) % UNIT_SAMPLES != 0


def _level(power_db: np.ndarray) -> np.ndarray:
    return np.maximum(power_db, -DB_RANGE) / (DB_RANGE / 2) + 1.0


def song_frames(padded: np.ndarray) -> dict[str, np.ndarray]:
    """Frame-level curves of the whole (padded) song: 'logmel' [96, F], 'onset' [F], 'rms' [F]."""
    import librosa

    n_frames = len(padded) // HOP
    mel = librosa.feature.melspectrogram(
        y=padded, sr=FEATURE_SR, n_fft=N_FFT, hop_length=HOP, n_mels=N_MELS, fmax=FEATURE_SR / 2, center=True
    )[:, :n_frames]
    logmel = _level(librosa.power_to_db(mel, ref=np.max, top_db=None))
    onset = librosa.onset.onset_strength(
        y=padded, sr=FEATURE_SR, hop_length=HOP, n_fft=1024, lag=2, max_size=3, n_mels=138, fmin=27.5, fmax=8000
    )[:n_frames]
    scale = np.percentile(onset, 99)
    onset = np.clip(onset / scale, 0.0, 2.0) if scale > 0 else np.zeros_like(onset)
    rms = librosa.feature.rms(y=padded, frame_length=N_FFT, hop_length=HOP, center=True)[0, :n_frames]
    rms_level = _level(librosa.amplitude_to_db(rms, ref=np.max, top_db=None))
    return {"logmel": logmel.astype(np.float32), "onset": onset.astype(np.float32), "rms": rms_level.astype(np.float32)}


def unit_features(frames: dict[str, np.ndarray], n_units: int) -> tuple[np.ndarray, np.ndarray]:
    """Cut frame curves into units: log-mel [N, 1, 96, 200] and rhythm [N, 2, 200]."""
    f = FRAMES_PER_UNIT
    logmel = frames["logmel"][:, : n_units * f].reshape(N_MELS, n_units, f).transpose(1, 0, 2)[:, None]
    rhythm = np.stack([frames["onset"], frames["rms"]])[:, : n_units * f].reshape(2, n_units, f).transpose(1, 0, 2)
    return np.ascontiguousarray(logmel), np.ascontiguousarray(rhythm)
