"""The schema of a scenario's ``[trajectory]`` and ``[[disturbance.force]]`` tables, built
from the master's registries of profiles (:mod:`orchestration.master.actions.registry`).

Each registered profile is one variant, selected by ``type``; its keys are the profile
function's keyword-only parameters, in their order, with their bounds and defaults.
"""

from __future__ import annotations

from orchestration.master.actions import FORCES, TRAJECTORIES
from orchestration.master.actions.registry import NUMBER, TEXT, Parameter, Registry
from orchestration.scenario import schema as sch

#: The most numbers a profile's list may hold (multisine components, positions): each is
#: evaluated on every grid time, so their count multiplies the sampling work.
MAX_ITEMS = 1000


def parameter_node(parameter: Parameter) -> sch.Node:
    """The schema node of one profile parameter."""
    bound, required, default = parameter.bound, parameter.required, parameter.default
    if parameter.kind == TEXT:
        return sch.String(required=required, default=default)
    if parameter.kind == NUMBER:
        return sch.Number(lo=bound.lo, lo_open=bound.lo_open, required=required,
                          default=default)
    return sch.Array(item=sch.Number(lo=bound.lo, lo_open=bound.lo_open),
                     min_len=bound.min_items, max_len=MAX_ITEMS, required=required,
                     default=default)


def profile_node(registry: Registry, required: bool = False) -> sch.Tagged:
    """A table whose ``type`` selects one of the registry's profiles."""
    return sch.Tagged(required=required, variants={
        profile.name: sch.Table(fields={p.name: parameter_node(p) for p in profile.parameters})
        for profile in registry})


def trajectory_node() -> sch.Tagged:
    """The scenario's ``[trajectory]`` table (required)."""
    return profile_node(TRAJECTORIES, required=True)


def force_node() -> sch.Tagged:
    """One ``[[disturbance.force]]`` table."""
    return profile_node(FORCES)
