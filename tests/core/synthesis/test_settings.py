# SPDX-License-Identifier: GPL-3.0-or-later
"""synthesis/settings.py: every setting's default and bounds defined once, and the check they drive."""

import math
import subprocess
import sys

import pytest

from pcdance_addon.errors import SettingError
from pcdance_addon.synthesis.settings import BOUNDS, SynthesisSettings, default_of, setting_paths, setting_value
from tests.conftest import REPO


def _with(path: str, value) -> SynthesisSettings:
    settings = SynthesisSettings()
    group, _, name = path.rpartition(".")
    setattr(setting_value(settings, group) if group else settings, name, value)
    return settings


@pytest.mark.parametrize("path", sorted(BOUNDS))
def test_each_bound_is_where_the_check_starts_refusing(path):
    """At either limit the settings pass; just beyond one (or a fraction for a whole number) the check
    names the setting. A bound the check did not read would pass beyond it and fail here."""
    bound = BOUNDS[path]
    whole = isinstance(default_of(path), int)
    for inside in (bound.low, bound.high if math.isfinite(bound.high) else bound.low + 1):
        _with(path, int(inside) if whole else inside).check()
    beyond = [bound.low - 1] + ([bound.high + 1] if math.isfinite(bound.high) else []) + [float("nan")]
    if whole:
        beyond.append(bound.low + 0.5)
    name = path.rpartition(".")[2]
    for value in beyond:
        with pytest.raises(SettingError, match=name):
            _with(path, value).check()


def test_every_number_the_synthesis_takes_has_a_bound_and_every_default_is_inside_it():
    numbers = [
        p for p in setting_paths() if isinstance(default_of(p), int | float) and not isinstance(default_of(p), bool)
    ]
    assert sorted(numbers) == sorted(BOUNDS)
    SynthesisSettings().check()


@pytest.mark.parametrize("module", ["pcdance_addon.synthesis.settings", "pcdance_addon.command_line"])
def test_the_settings_and_the_command_line_options_load_without_numpy_numba_or_bpy(module):
    """The panels read the settings at registration and --help needs no core: neither may pull in
    the heavy imports (a module that did would list them here)."""
    code = f"import sys, {module}; print(sorted(m for m in ('numpy', 'numba', 'bpy', 'scipy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
