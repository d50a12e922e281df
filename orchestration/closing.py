"""Objects that own something until ``close()`` and close it when used in ``with``.

:class:`Closing` is the context-manager half of such a class, written once: ``with obj:``
gives ``obj`` and calls ``obj.close()`` on the way out, whatever happened inside. The
class supplies ``close()``, which must be safe to call twice.
"""

from __future__ import annotations

from contextlib import AbstractContextManager

__all__ = ["Closing"]


class Closing(AbstractContextManager):
    """A context manager that is its own resource: ``__enter__`` returns it (from
    :class:`contextlib.AbstractContextManager`), ``__exit__`` calls :meth:`close`."""

    def close(self) -> None:
        """Release what the object owns (a subclass defines it; safe to call twice)."""
        raise NotImplementedError

    def __exit__(self, *exc: object) -> None:
        self.close()
