"""Exceptions that ngrve raises on purpose.

Every error that a user can cause by bad input derives from :class:`NgrveError`, so the CLI can
turn it into a one-line message and a non-zero exit status instead of a traceback.
"""


class NgrveError(Exception):
    """Base class of all errors that ngrve raises on purpose."""


class ConfigError(NgrveError, ValueError):
    """An invalid configuration.

    ``key`` names what is wrong: a dotted config key such as ``geometry.pillar_radius``, a table
    name, a config file path, or ``--set`` for a malformed command-line override. ``message`` is a
    single line that states the allowed values or range. ``str(error)`` is ``"key: message"``.
    """

    def __init__(self, key: str, message: str) -> None:
        # Both parts go to Exception.args so that the error pickles (e.g. from sweep workers).
        super().__init__(key, message)
        self.key = key
        self.message = message

    def __str__(self) -> str:
        return f"{self.key}: {self.message}"
