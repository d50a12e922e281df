"""Errors that the CLI reports as one line with exit status 2 (bad user input)."""

from __future__ import annotations


class UserInputError(Exception):
    """Bad input from the user: a scenario file, an FMU path, a parameter.

    The message must name the file and the key, and say what was expected. The CLI prints
    it as one line and exits with status 2, never with a traceback.
    """
