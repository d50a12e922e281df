"""Tiny pythonfmu FMUs that exercise the master: a double-integrator plant and a PD law.

They follow the project's interface names (``docs/interfaces.md``) so the default
system wires them like the real FMUs, with an optional renaming to imitate a vendor FMU
whose variables have other names, and optional quirks (:data:`PLANT_QUIRKS`) to imitate
one that resets or changes its parameters. Each FMU gets a unique script name (pythonfmu shares one
interpreter between FMUs, see docs/ARCHITECTURE.md).

Tiny plant (model identifier ``TinyPlant<suffix>``), exact zero-order-hold integration of
``m a = gain u - F_ext`` over each step::

    a = (gain u - F_ext) / m;  x += v h + a h^2 / 2;  v += a h

Tiny controller (``TinyPD<suffix>``), sampled PD law acting on the samples taken at the
start of ``doStep``: ``e = x_meas - x_ref``, ``u = -Kp e - Kd (v_meas - dx_ref) + Kff ddx_ref``.
"""

from __future__ import annotations

from pathlib import Path

#: The start of both slave scripts: pythonfmu's names, the registration of Real
#: attributes, and the slave class up to the first line of its ``__init__`` (``{cls}`` is
#: the model identifier, ``{summary}`` and ``{description}`` the class's texts).
SLAVE_HEAD = '''
from pythonfmu import (Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability,
                       Integer, Real)
from pythonfmu.enums import Fmi2Status


def register_reals(slave, starts, **attributes):
    """Set each Real attribute of ``starts`` (name -> start value) on ``slave``, register
    it, described by its name, in that order."""
    for name, start in starts.items():
        setattr(slave, name, start)
        slave.register_variable(Real(name, description=name, **attributes))


class {cls}(Fmi2Slave):
    """{summary}"""

    author = "ehss-cosim tests"
    description = "{description}"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
'''


def _slave_template(summary: str, description: str, body: str) -> str:
    """A slave script's template: :data:`SLAVE_HEAD` with the class's texts, then ``body``
    (the rest of ``__init__`` and the methods; ``{cls}`` and the body's fields left to fill)."""
    return SLAVE_HEAD.replace("{summary}", summary).replace("{description}", description) + body


PLANT_TEMPLATE = _slave_template(
    "Double integrator m a = gain u - F_ext (exact ZOH step).",
    "tiny double-integrator plant for master tests", '''\
        register_reals(self, dict(m=2.0, gain=1.0, x0=0.0, fail_at=-1.0, nan_at=-1.0),
                       causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        register_reals(self, dict({u}=0.0, F_ext=0.0), causality=Fmi2Causality.input)
        register_reals(self, dict({x}=0.0, v=0.0, a=0.0, {x_meas}=0.0, p1_meas=1.0e6,
                                  p2_meas=0.5e6),
                       causality=Fmi2Causality.output, initial=Fmi2Initial.exact)
        self.steps = 0
        self.register_variable(Integer("steps", causality=Fmi2Causality.output,
                                       variability=Fmi2Variability.discrete,
                                       initial=Fmi2Initial.exact, description="doStep calls"))

{setup}
    def exit_initialization_mode(self):{exit_quirk}
        self.{x} = self.x0
        self.{x_meas} = self.x0

    def do_step(self, current_time, step_size):
        if 0.0 <= self.fail_at <= current_time:
            self.log(f"failure requested by fail_at = {{self.fail_at}}", Fmi2Status.error)
            return False
        h = step_size
        self.a = (self.gain * self.{u} - self.F_ext) / self.m
        self.{x} += self.v * h + 0.5 * self.a * h * h
        self.v += self.a * h
        self.{x_meas} = self.{x}
        if 0.0 <= self.nan_at <= current_time:
            self.{x} = float("nan")
        self.steps += 1
        return True
''')

CONTROLLER_TEMPLATE = _slave_template(
    "Sampled PD law with acceleration feed-forward.",
    "tiny PD controller for master tests", '''\
        register_reals(self, dict.fromkeys(("x_ref", "dx_ref", "ddx_ref", "dddx_ref", "x_meas",
                                            "v_meas", "a_meas", "p1_meas", "p2_meas"), 0.0),
                       causality=Fmi2Causality.input)
        register_reals(self, dict(Kp=40.0, Kd=12.0, Kff=2.0), causality=Fmi2Causality.parameter,
                       variability=Fmi2Variability.tunable)
        self.algorithm = 1
        self.register_variable(Integer("algorithm", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed,
                                       description="unused selector"))
        register_reals(self, dict(u=0.0, e=0.0), causality=Fmi2Causality.output,
                       initial=Fmi2Initial.exact)

    def do_step(self, current_time, step_size):
        self.e = self.x_meas - self.x_ref
        self.u = (-self.Kp * self.e - self.Kd * (self.v_meas - self.dx_ref)
                  + self.Kff * self.ddx_ref)
        return True
''')

#: Default names of the plant variables that a vendor-style build renames.
PLANT_NAMES = {"u": "u", "x": "x", "x_meas": "x_meas"}

#: Behaviours of vendor FMUs that a tiny plant imitates: quirk -> (a method of the
#: slave, lines at the start of exit_initialization_mode).
PLANT_QUIRKS = {
    # 20-sim's FMUs: fmi2SetupExperiment puts the parameters back to their start values
    "resets_parameters_in_setup": ("""
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.m = 2.0
        self.gain = 1.0
        self.x0 = 0.0
""", ""),
    # an FMU that fixes its structure at fmi2EnterInitializationMode: values set later
    # are dropped when it leaves initialisation
    "fixes_parameters_at_enter": ("""
    def enter_initialization_mode(self):
        self._fixed = (self.m, self.gain, self.x0)
""", """
        self.m, self.gain, self.x0 = self._fixed"""),
    # an FMU that silently clamps a parameter it was given when it initialises
    "clamps_gain": ("", """
        self.gain = min(self.gain, 1.5)"""),
}


def _build(source: str, script_name: str, dest: Path) -> Path:
    from fmu_common.build import pythonfmu_builder

    work = dest / f"_{script_name}_src"
    work.mkdir(parents=True, exist_ok=True)
    script = work / f"{script_name}.py"
    script.write_text(source)
    with pythonfmu_builder() as builder:
        return Path(builder.build_FMU(script, dest=dest))


def plant_source(cls: str, names: dict[str, str] | None = None,
                 quirk: str | None = None) -> str:
    """The slave script of the tiny plant class ``cls``; ``names`` renames u, x, x_meas;
    ``quirk`` (a key of :data:`PLANT_QUIRKS`) gives it a vendor FMU's behaviour."""
    setup, exit_quirk = PLANT_QUIRKS[quirk] if quirk else ("", "")
    return PLANT_TEMPLATE.format(cls=cls, setup=setup, exit_quirk=exit_quirk,
                                 **{**PLANT_NAMES, **(names or {})})


def build_tiny_plant(dest: Path, suffix: str = "", names: dict[str, str] | None = None,
                     quirk: str | None = None) -> Path:
    """Build ``TinyPlant<suffix>.fmu`` into ``dest`` (:func:`plant_source`)."""
    return _build(plant_source(f"TinyPlant{suffix}", names, quirk),
                  f"ehss_test_tiny_plant{suffix.lower()}", dest)


def build_tiny_controller(dest: Path, suffix: str = "") -> Path:
    """Build ``TinyPD<suffix>.fmu`` into ``dest``."""
    cls = f"TinyPD{suffix}"
    return _build(CONTROLLER_TEMPLATE.format(cls=cls), f"ehss_test_tiny_pd{suffix.lower()}",
                  dest)


def build_tiny_pair(dest: Path, suffix: str = "") -> tuple[Path, Path]:
    """Build ``TinyPlant<suffix>.fmu`` and ``TinyPD<suffix>.fmu`` into ``dest``; their
    paths."""
    return build_tiny_plant(dest, suffix), build_tiny_controller(dest, suffix)
