# SPDX-License-Identifier: GPL-3.0-or-later
"""Stage 1, analyse: a song file in, a MusicAnalysis out.

In: any audio file (WAV, FLAC, Ogg Vorbis, MP3). Out (``analysis.analyze``): per 2-s unit the
log-mel [1, 96, 200] and rhythm input [2, 200] the music encoder reads, the beat times, the tempo
and the tracker that found them. ``decode`` reads the file in blocks, ``features`` computes the
unit features, ``beats`` tracks the beats, ``analysis`` ties them together and caches the result.
"""

import os

from ..files import user_cache_dir

# librosa compiles parts of itself with numba on first use (seconds to tens of seconds). numba keeps
# the compiled code only where NUMBA_CACHE_DIR points, read when numba is first imported; without it
# the cache goes beside librosa's files, which may not be writable. The add-on sets this to its own
# extension user folder first (register()); a value the user set wins over both.
os.environ.setdefault("NUMBA_CACHE_DIR", str(user_cache_dir("numba")))
