# SPDX-License-Identifier: GPL-3.0-or-later
"""Tests of tools/ (not shipped)."""
