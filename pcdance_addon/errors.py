# SPDX-License-Identifier: GPL-3.0-or-later
"""Errors the core raises for bad input: each names the file or setting and what is wrong."""


class PCDanceError(Exception):
    """Base class of every error the core raises on purpose."""


class InputFileError(PCDanceError):
    """A file the user gave cannot be used; the message names the file and the reason."""

    def __init__(self, path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class OutputFileError(PCDanceError):
    """A file cannot be written where the user asked; the message names the place and the reason."""

    def __init__(self, path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class SettingError(PCDanceError):
    """A setting has a value that cannot work; the message names the setting."""

    def __init__(self, setting: str, reason: str):
        self.setting = setting
        self.reason = reason
        super().__init__(f"setting '{setting}': {reason}")


class Cancelled(PCDanceError):
    """The user cancelled a long job; nothing was written."""

    def __init__(self, stage: str = ""):
        self.stage = stage
        super().__init__(f"cancelled{f' during {stage}' if stage else ''}")
