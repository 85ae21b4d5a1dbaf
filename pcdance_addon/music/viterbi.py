# SPDX-License-Identifier: GPL-3.0-or-later
"""A faster Viterbi for madmom-infer's beat and bar HMMs, with the same result as its own.

madmom-infer's ``HiddenMarkovModel.viterbi`` is a faithful numpy port of madmom's Cython loop: per
frame it scores every transition and takes a segment maximum per destination state, and it builds
the whole [frames, states] density matrix first. On BeatNet's bar HMMs (3 and 4 beats per bar,
about 10 000 states) that took 3.8 s and 390 MB for a 161-s song here, over the analysis budget.

The structure of these state spaces makes most of that work unnecessary: inside a beat a state has
exactly one predecessor (the previous position at the same tempo); only the first state of a beat
has several (the last states of every tempo, the tempo change). So each frame is one gather for the
single-predecessor states and one small dense maximum ([first states, tempi]) for the others, and
the densities are gathered frame by frame. Ties go to the first predecessor in the transition
model's order, as in madmom (``np.argmax`` keeps the first); the tests compare the two paths.
"""

import numpy as np

TICK_FRAMES = 250  # frames between calls of ``tick``: a few ms of work, so a cancel raised there acts at once


class FastViterbi:
    """Viterbi decoding of a madmom-infer ``HiddenMarkovModel`` (CSR transitions by destination)."""

    def __init__(self, hmm):
        tm = hmm.transition_model
        self.hmm = hmm
        states = np.asarray(tm.states, dtype=np.int64)
        pointers = np.asarray(tm.pointers, dtype=np.int64)
        log_p = np.asarray(tm.log_probabilities, dtype=np.float64)
        lengths = np.diff(pointers)
        self.num_states = int(tm.num_states)
        self.single = np.flatnonzero(lengths == 1)
        self.single_src = states[pointers[self.single]]
        self.single_logp = log_p[pointers[self.single]]
        self.multi = np.flatnonzero(lengths > 1)
        width = int(lengths[self.multi].max()) if len(self.multi) else 0
        # Predecessors of the multi-predecessor states, padded to one width with an impossible edge.
        self.multi_src = np.zeros((len(self.multi), width), dtype=np.int64)
        self.multi_logp = np.full((len(self.multi), width), -np.inf)
        for row, dst in enumerate(self.multi):
            lo, hi = pointers[dst], pointers[dst + 1]
            self.multi_src[row, : hi - lo] = states[lo:hi]
            self.multi_logp[row, : hi - lo] = log_p[lo:hi]
        self.om_pointers = np.asarray(hmm.observation_model.pointers, dtype=np.int64)
        self.initial = np.log(np.asarray(hmm.initial_distribution, dtype=np.float64))
        self.back_dtype = np.uint16 if self.num_states < 2**16 else np.uint32
        # Called with the fraction of frames done every TICK_FRAMES frames; may raise to stop.
        self.tick = None

    def __call__(self, observations):
        """(path of states, its log probability), as ``HiddenMarkovModel.viterbi`` returns them."""
        densities = np.asarray(self.hmm.observation_model.log_densities(observations), dtype=np.float64)
        n = len(densities)
        back = np.zeros((n, self.num_states), dtype=self.back_dtype)
        prev = self.initial
        rows = np.arange(len(self.multi))
        with np.errstate(invalid="ignore"):
            for frame in range(n):
                if self.tick is not None and frame % TICK_FRAMES == 0:
                    self.tick(frame / n)
                cur = np.full(self.num_states, -np.inf)
                cur[self.single] = prev[self.single_src] + self.single_logp
                back[frame, self.single] = self.single_src
                if len(self.multi):
                    cand = prev[self.multi_src] + self.multi_logp
                    best = np.argmax(cand, axis=1)
                    cur[self.multi] = cand[rows, best]
                    back[frame, self.multi] = self.multi_src[rows, best]
                cur += densities[frame, self.om_pointers]
                cur[np.isnan(cur)] = -np.inf
                prev = cur
        state = int(np.argmax(prev))
        log_probability = float(prev[state])
        if not np.isfinite(log_probability):
            return np.empty(0, dtype=np.uint32), log_probability
        path = np.empty(n, dtype=np.uint32)
        for frame in range(n - 1, -1, -1):
            path[frame] = state
            state = int(back[frame, state])
        return path, log_probability
