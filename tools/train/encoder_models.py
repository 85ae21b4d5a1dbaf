# SPDX-License-Identifier: GPL-3.0-or-later
"""M2D-Align's networks in PyTorch (training only; Blender runs the exported ONNX files).

Sizes are kept small for a 2-core CPU: the music style encoder is a convolutional recurrent tagger
in the spirit of Choi et al. 2017 (three conv blocks over the log-mel, a GRU over time); the dance
style encoder is two temporal convolutions over the 132 rotation channels and a GRU; the rhythm
encoders are 1-D convolutions. Every encoder ends in a k = 32 embedding.
"""

import torch
from torch import nn

K = 32
N_STYLES = 4
N_RHYTHM = 13


def _conv2d(cin, cout, pool):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, padding=1), nn.BatchNorm2d(cout), nn.ReLU(), nn.MaxPool2d(pool))


def _conv1d(cin, cout, pool=2):
    return nn.Sequential(nn.Conv1d(cin, cout, 5, padding=2), nn.BatchNorm1d(cout), nn.ReLU(), nn.MaxPool1d(pool))


class MusicStyle(nn.Module):
    def __init__(self):
        super().__init__()
        # Halve both axes first: 48 bands x 100 frames are plenty for style, and 4x cheaper.
        self.conv = nn.Sequential(
            nn.AvgPool2d(2), _conv2d(1, 16, (2, 2)), _conv2d(16, 24, (2, 2)), _conv2d(24, 32, (3, 2))
        )
        self.gru = nn.GRU(32, K, batch_first=True)
        self.out = nn.Linear(K, K)

    def forward(self, logmel):  # [N, 1, 96, 200]
        x = self.conv(logmel).mean(dim=2)  # [N, 32, 12]
        _, h = self.gru(x.transpose(1, 2))
        return self.out(h[-1])


class DanceStyle(nn.Module):
    def __init__(self):
        super().__init__()
        self.conv = nn.Sequential(_conv1d(132, 64), _conv1d(64, 64))
        self.gru = nn.GRU(64, K, batch_first=True)
        self.out = nn.Linear(K, K)

    def forward(self, rot6d):  # [N, 6, 22, 60]
        x = self.conv(rot6d.reshape(rot6d.shape[0], 132, rot6d.shape[-1]))
        _, h = self.gru(x.transpose(1, 2))
        return self.out(h[-1])


class Rhythm(nn.Module):
    def __init__(self, channels):
        super().__init__()
        self.conv = nn.Sequential(_conv1d(channels, 32), _conv1d(32, 64))
        self.out = nn.Linear(64, K)

    def forward(self, x):
        return self.out(self.conv(x).mean(dim=-1))


class MusicEncoder(nn.Module):
    """What ships for music: (log-mel, rhythm input) -> (style embedding, rhythm embedding)."""

    def __init__(self):
        super().__init__()
        self.style, self.rhythm = MusicStyle(), Rhythm(2)

    def forward(self, logmel, rhythm):
        return self.style(logmel), self.rhythm(rhythm)


class DanceEncoder(nn.Module):
    """What ships for dance: (rot6d, rhythm curves) -> (style embedding, rhythm embedding)."""

    def __init__(self):
        super().__init__()
        self.style, self.rhythm = DanceStyle(), Rhythm(5)

    def forward(self, rot6d, rhythm):
        return self.style(rot6d), self.rhythm(rhythm)


class Heads(nn.Module):
    """Training-only heads: the shared style classifier (eq. 4) and the rhythm fusion encoder (eq. 9)."""

    def __init__(self):
        super().__init__()
        self.style = nn.Linear(K, N_STYLES)
        self.fusion = nn.Sequential(nn.Linear(2 * K, 64), nn.ReLU(), nn.Linear(64, N_RHYTHM))

    def forward(self, music_rhythm, dance_rhythm):
        return self.fusion(torch.cat([music_rhythm, dance_rhythm], dim=1))
