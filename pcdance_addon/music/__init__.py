# SPDX-License-Identifier: GPL-3.0-or-later
"""Stage 1, analyse: a song file in, a MusicAnalysis out.

In: any audio file (WAV, FLAC, Ogg Vorbis, MP3). Out (``analysis.analyze``): per 2-s unit the
log-mel [1, 96, 200] and rhythm input [2, 200] the music encoder reads, the beat times, the tempo
and the tracker that found them. ``decode`` reads the file in blocks, ``features`` computes the
unit features, ``beats`` tracks the beats, ``analysis`` ties them together and caches the result.
"""
