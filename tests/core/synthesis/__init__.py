# SPDX-License-Identifier: GPL-3.0-or-later
"""Tests of pcdance_addon/synthesis/."""
