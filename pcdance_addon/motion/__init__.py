# SPDX-License-Identifier: GPL-3.0-or-later
"""Motion on the canonical skeleton, independent of any file format or rig.

``skeleton`` (the 22 joints, rest offsets, the one forward kinematics), ``rotation`` (6D, slerp,
headings, the blend weight), ``source`` (a motion on its own skeleton, before mapping),
``canonical`` (a motion on the canonical skeleton), ``units`` (2-s units of a motion, the
database's rows), ``features`` (dance rhythm curves, limb stretch, foot skating) and ``beats``
(motion beats and the beat alignment score).
"""
