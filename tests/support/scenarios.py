"""Scenario texts the tests share: the paper's sine on the paper plant under ASMC.

:func:`sine_scenario` writes the TOML of a scenario (``orchestration.scenario``) that
tests then change key by key or extend: with ``fmus`` the text ends with the ``[fmus]``
table (and an empty ``[disturbance]`` before it), without it with ``[trajectory]``, so
that appended keys land in the trajectory table.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["sine_scenario"]


def sine_scenario(name: str, stop_time: float, *, step: float | None = None,
                  asmc_preset: str | None = None,
                  fmus: tuple[Path | str, Path | str] | None = None) -> str:
    """TOML of the scenario ``name``: ``stop_time`` s (``step`` s if given), ASMC
    (``asmc_preset`` under ``[controller.asmc]`` if given), parameter set ``paper``, the
    sine x_ref = 0.035 + 0.025 sin(2 pi 0.25 t) m; ``fmus`` = (plant, controller) paths."""
    lines = [f'name = "{name}"', f"stop_time = {stop_time}"]
    if step is not None:
        lines.append(f"step = {step}")
    lines += ["[controller]", 'algorithm = "asmc"']
    if asmc_preset is not None:
        lines += ["[controller.asmc]", f'preset = "{asmc_preset}"']
    lines += ["[plant]", 'parameter_set = "paper"',
              "[trajectory]", 'type = "sine"', "offset = 0.035", "amplitude = 0.025",
              "frequency = 0.25"]
    if fmus is not None:
        plant, controller = fmus
        lines += ["[disturbance]", "force = []",
                  "[fmus]", f'plant = "{plant}"', f'controller = "{controller}"']
    return "\n" + "\n".join(lines) + "\n"
