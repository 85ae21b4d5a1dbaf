# SPDX-License-Identifier: GPL-3.0-or-later
"""BeatNet's beat activation: its spectrogram front end (madmom-infer, BSD-2) and its CRNN
(``models/beat_tracker.onnx``, weights CC BY 4.0, exported by ``tools/train/export_beat_model.py``).

BeatNet: Mojtaba Heydari, Frank Cwitkowitz and Zhiyao Duan, "BeatNet: CRNN and Particle Filtering
for Online Joint Beat Downbeat and Meter Tracking", ISMIR 2021. The front end is BeatNet's own
(``BeatNet/log_spect.py``): 22.05 kHz mono, 64-ms frames every 20 ms (50 fps), a log-filtered
spectrogram of 24 bands per octave from 30 Hz to 17 kHz, log(1 + x), and its positive first
difference stacked beside it: 272 values a frame. madmom-infer reimplements madmom's processors,
which BeatNet calls, and matches them to float32 rounding (checked on a real song: 2.4e-7).
"""

from pathlib import Path

import numpy as np

from .. import MODELS_DIR
from ..errors import InputFileError

SAMPLE_RATE = 22050
FPS = 50
HOP = SAMPLE_RATE // FPS  # 441 samples, 20 ms
FRAME_SIZE = 1411  # int(0.064 * 22050), BeatNet's window
BANDS_PER_OCTAVE = 24
FEATURES = 272
LSTM_LAYERS, LSTM_CELLS = 2, 150
MODEL_PATH = MODELS_DIR / "beat_tracker.onnx"
PIECE_SECONDS = 20  # the network runs on pieces this long, its LSTM state carried across: exact
FRONT_END_SECONDS = 10  # front-end pieces, each with CONTEXT_FRAMES of audio on both sides
CONTEXT_FRAMES = 4  # > half a window (1411 samples = 3.2 hops) plus the one-frame difference

_SESSIONS: dict = {}


def front_end(audio: np.ndarray) -> np.ndarray:
    """BeatNet's input features [T, 272] (float32) of 22.05 kHz mono ``audio``; T = ceil(len / 441),
    frame k centred on sample 441 k."""
    from madmom_infer.audio.signal import FramedSignalProcessor, Signal
    from madmom_infer.audio.spectrogram import (
        FilteredSpectrogramProcessor,
        LogarithmicSpectrogramProcessor,
        SpectrogramDifferenceProcessor,
    )
    from madmom_infer.audio.stft import ShortTimeFourierTransformProcessor

    data = Signal(np.asarray(audio, dtype=np.float32), sample_rate=SAMPLE_RATE, num_channels=1)
    for step in (
        FramedSignalProcessor(frame_size=FRAME_SIZE, hop_size=HOP),
        ShortTimeFourierTransformProcessor(),
        FilteredSpectrogramProcessor(num_bands=BANDS_PER_OCTAVE, fmin=30, fmax=17000, norm_filters=True),
        LogarithmicSpectrogramProcessor(mul=1, add=1),
        SpectrogramDifferenceProcessor(diff_ratio=0.5, positive_diffs=True, stack_diffs=np.hstack),
    ):
        data = step(data)
    return np.ascontiguousarray(data, dtype=np.float32)


def front_end_in_pieces(audio: np.ndarray, progress=None) -> np.ndarray:
    """:func:`front_end` of a long song in FRONT_END_SECONDS pieces (a cancel raised from
    ``progress(fraction)`` acts within one), equal to the whole-song frames (tested): every frame
    sees the same samples, and the difference the same previous frame."""
    total = int(np.ceil(len(audio) / HOP))
    step = FRONT_END_SECONDS * FPS
    out = np.empty((total, FEATURES), dtype=np.float32)
    for first in range(0, total, step):
        last = min(first + step, total)
        lo = max(first - CONTEXT_FRAMES, 0)  # no context before the song: the front end's own start
        piece = front_end(audio[lo * HOP : (last + CONTEXT_FRAMES) * HOP])
        out[first:last] = piece[first - lo : last - lo]
        if progress:
            progress(last / total)
    return out


def session(path: Path = MODEL_PATH):
    """The ONNX session of the beat network, loaded once per process. A missing or corrupt model
    file raises InputFileError naming it."""
    key = str(path)
    if key not in _SESSIONS:
        import onnxruntime as ort

        if not Path(path).is_file():
            raise InputFileError(path, "beat tracking model not found: reinstall the add-on")
        options = ort.SessionOptions()
        options.intra_op_num_threads = 1  # the LSTM is sequential; more threads only cost here
        try:
            sess = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        except Exception as exc:  # onnxruntime raises its own Fail/InvalidProtobuf types
            raise InputFileError(path, f"beat tracking model is corrupt or not an ONNX file ({exc})") from None
        names = [i.name for i in sess.get_inputs()]
        if names != ["features", "h0", "c0"]:
            raise InputFileError(path, f"is not the beat tracking model (its inputs are {names})")
        _SESSIONS[key] = sess
    return _SESSIONS[key]


def run_network(sess, features: np.ndarray, piece_frames: int = PIECE_SECONDS * FPS, progress=None) -> np.ndarray:
    """Class probabilities [T, 3] (beat, downbeat, no beat) of ``features`` [T, 272]. The network is
    causal, so running it piece by piece with its LSTM state carried over is the whole-song pass."""
    h = np.zeros((LSTM_LAYERS, 1, LSTM_CELLS), dtype=np.float32)
    c = np.zeros_like(h)
    out = np.empty((len(features), 3), dtype=np.float32)
    for first in range(0, len(features), max(1, piece_frames)):
        last = min(first + piece_frames, len(features))
        probs, h, c = sess.run(None, {"features": features[None, first:last], "h0": h, "c0": c})
        out[first:last] = probs[0]
        if progress:
            progress(last / len(features))
    return out


def probabilities(audio: np.ndarray, progress=None) -> np.ndarray:
    """Per 20-ms frame of 22.05 kHz mono ``audio``: the probabilities [T, 3] of beat, downbeat and none."""

    def part(lo, share):
        return (lambda f: progress(lo + share * f)) if progress else None

    features = front_end_in_pieces(audio, part(0.0, 0.6))
    return run_network(session(), features, progress=part(0.6, 0.4))
