# SPDX-License-Identifier: GPL-3.0-or-later
"""Stages 2 to 5, encode, graph, search, compose: music features and a motion database in, a dance out.

``encoders`` (the ONNX M2D-Align encoders: style and rhythm embeddings), ``graph`` (the motion graph
of eq. 2 and its adaptive subgraph, eq. 10), ``costs`` (the node terms of eq. 17), ``search``
(Viterbi over eq. 17), ``compose`` (units into one motion with smoothed cuts), ``synthesize`` (all
of these for one song, with the anchors) and ``generate`` (a song file to a dance, the CLI's path).
"""
