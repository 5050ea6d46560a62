"""Errors meant for the user: the CLI prints them as one line, without a traceback."""


class UserError(Exception):
    """Bad input or a missing requirement, with a message that names the fix."""


class SceneError(UserError):
    """A scene file that cannot be loaded: the message names the file, the key and the problem."""
