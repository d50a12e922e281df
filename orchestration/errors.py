"""Errors that the CLI reports as one line with exit status 2 (bad user input).

Every message is one printable line of at most :data:`MAX_MESSAGE` characters, whatever
the input held: :func:`one_line` turns line breaks and tabs into spaces, writes other
control characters as escapes (a file cannot move the cursor of the terminal that prints
its key), and shortens what is too long. ``UserInputError(label, problems)`` joins many
problems into such a line and says how many did not fit.
"""

from __future__ import annotations

from collections.abc import Sequence

#: The longest message of a :class:`UserInputError`, in characters.
MAX_MESSAGE = 300
#: The longest rendering of one value or key inside a message, in characters.
MAX_SHOWN = 60


def one_line(text: str, limit: int = MAX_MESSAGE) -> str:
    """``text`` as one printable line of at most ``limit`` characters.

    Runs of whitespace become one space; other non-printable characters become their
    backslash escape (``\\x1b``); a longer text is cut and ends in ``...``.
    """
    parts = []
    for ch in str(text):
        if ch.isspace():
            if parts and parts[-1] != " ":
                parts.append(" ")
        elif ch.isprintable():
            parts.append(ch)
        else:
            parts.append(ch.encode("unicode_escape").decode("ascii"))
        if len(parts) > limit:  # no need to look further
            break
    line = "".join(parts).strip()
    return line if len(line) <= limit else line[:limit - 3].rstrip() + "..."


def shown(value: object, limit: int = MAX_SHOWN) -> str:
    """``repr(value)`` for a message, at most ``limit`` characters (long ones end in ...)."""
    if isinstance(value, (str, bytes)) and len(value) > 4 * limit:
        value = value[:4 * limit]  # repr of a huge string would copy all of it
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # an int too long to print, a deep structure
        text = f"<{type(value).__name__}>"
    return one_line(text, limit)


class UserInputError(Exception):
    """Bad input from the user: a scenario file, an FMU path, a parameter.

    The message must name the file and the key, and say what was expected. The CLI prints
    it as one line and exits with status 2, never with a traceback. It is made one line of
    at most :data:`MAX_MESSAGE` characters here (:func:`one_line`).
    """

    def __init__(self, message: object, problems: Sequence[str] | None = None) -> None:
        """``message``; with ``problems``, ``message: problem 1; problem 2; ...`` with as
        many problems as fit in :data:`MAX_MESSAGE` characters, then ``(and N more
        problems)`` (``message`` is then the label: the file they are all in)."""
        super().__init__(one_line(str(message) if problems is None
                                  else _joined(str(message), problems)))

    @classmethod
    def collected(cls, label: str, problems: Sequence[str]) -> UserInputError:
        """The same as ``UserInputError(label, problems)``."""
        return cls(label, problems)


def _joined(label: str, problems: Sequence[str]) -> str:
    """``label: problem 1; problem 2; ...``, at most :data:`MAX_MESSAGE` characters."""
    text = one_line(label, MAX_MESSAGE // 2) + ": "
    for i, problem in enumerate(problems):
        reserve = 0 if i == len(problems) - 1 else len(" (and 9999 more problems)")
        room = MAX_MESSAGE - len(text) - reserve - (0 if i == 0 else 2)
        piece = one_line(problem)
        if i > 0 and len(piece) > room:
            left = len(problems) - i
            text += f" (and {left} more problem{'s' if left > 1 else ''})"
            break
        text += ("" if i == 0 else "; ") + one_line(piece, max(room, 20))
    return text
