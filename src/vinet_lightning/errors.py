"""The one exception type for mistakes a user can make (bad file, field, time or option)."""

from __future__ import annotations


class UserError(Exception):
    """A user-caused problem, reported as one clear message: what, where, and what to do.

    CLIs catch it at the top, print ``error: <message>`` and exit with status 2; no traceback.
    """


class ConfigError(UserError, ValueError):
    """A configuration file or value is wrong (names the file, the field and the valid choices)."""


class LogError(UserError):
    """A log (MCAP file or rosbag2 directory) is missing, unreadable or inconsistent."""
