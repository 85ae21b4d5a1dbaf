# SPDX-License-Identifier: GPL-3.0-or-later
"""The Dance Style setting's choices: the style the music sounds like, or one of the four the
classifier knows (song_style.py), and the check. No numpy, so the settings and panels read it freely."""

from ..errors import SettingError

# The training data's four ballroom styles, by the letter Dance with Melody's folders carry.
STYLE_NAMES = {"C": "cha-cha", "R": "rumba", "T": "tango", "W": "waltz"}
# The Style setting: the style the music sounds like (the default, the paper's), or one the user chooses.
FROM_MUSIC = "music"
STYLE_CHOICES = (FROM_MUSIC, *STYLE_NAMES.values())


def check_style_choice(style: str) -> None:
    """Raise SettingError unless ``style`` is one of STYLE_CHOICES."""
    if style not in STYLE_CHOICES:
        raise SettingError(
            "style", f"'{style}' is not one of {', '.join(STYLE_CHOICES)} ('{FROM_MUSIC}': as the music sounds)"
        )
