"""Model rules: what an FMU refuses beyond its model description, handed to the master.

The generic checks of :mod:`.model_description` (type, the fmi2Integer range, the declared
min and max) know nothing of a model. An FMU may refuse more, at
``fmi2ExitInitializationMode`` or at its first ``fmi2DoStep``. Whoever knows such an FMU
describes what it refuses as :class:`ModelRules` and hands
:func:`~.model_description.check_system` a mapping from model identifier to rules, so
that a refused value is a ``UserInputError`` (exit 2) before anything runs instead of a
failed run. The master itself knows no model: a project's FMUs get their rules in the same
way as any third-party FMU could (the project's own are in
``orchestration/scenario/project_models.py``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

#: What a rule refuses: (the parameter's canonical name, or None when the refusal names
#: none, and the reason, to be read after ``parameter <component>.<name>: ``).
Problem = tuple["str | None", str]


class ModelRules(Protocol):
    """The accept rules of one kind of FMU, on values in canonical names."""

    def value_problems(self, component: str, given: dict[str, Any]) -> list[Problem]:
        """What the FMU refuses among the parameter values ``given`` (canonical name ->
        value, as the master sets them) over its defaults."""

    def inner_steps(self, component: str, given: dict[str, Any], step: float,
                    problems: list[Problem]) -> int:
        """The work of one communication step of ``step`` [s] with the values ``given``
        (inner steps the FMU takes, for the limits of a run); a step the FMU refuses
        appends to ``problems``. Called only with values :meth:`value_problems` accepts."""


#: No model rules: the generic checks only.
NO_RULES: Mapping[str, ModelRules] = {}
