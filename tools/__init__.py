# SPDX-License-Identifier: GPL-3.0-or-later
"""Development tools: data preparation, database and model builds, benchmarks. Not shipped."""
