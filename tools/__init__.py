# SPDX-License-Identifier: GPL-3.0-or-later
"""Development tools, not shipped, by purpose: ``data/`` (the data sets, the split, paired units),
``train/`` (encoders, the style classifier, presets chosen on the validation split), ``eval/`` (``make
eval``), ``checks/`` (checks on real songs and ``make bench``) and ``build/`` (the default database and
the zips). ``demo.py`` (``make demo``) and ``farm.py`` (many dances at once) are the two a user runs."""
