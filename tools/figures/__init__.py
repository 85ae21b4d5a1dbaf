# SPDX-License-Identifier: GPL-3.0-or-later
"""`make figures`: the README's and the model cards' marked figures, written by the tools that
measured them (``write_figures``), from the measurements they recorded (``measured/``)."""
