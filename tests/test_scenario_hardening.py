"""Hostile and careless scenario files: every one a one-line error (exit 2) before the run.

Files that are binary, huge, deeply nested, or hold numbers no float can take; names
that would write outside ``out/``; presets looked up outside their folder; work that
would never end (steps, RK4 substeps, controller samples) or exhaust the memory;
parameter values the FMUs refuse only at initialisation; acceptance rules that can never
be judged. Nothing here instantiates an FMU: every case is refused while the files and
the model descriptions are checked (the committed FMUs' model descriptions are read).
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from orchestration.cli import main
from orchestration.errors import MAX_MESSAGE, UserInputError, one_line
from orchestration.master.limits import Limits
from orchestration.scenario import load_scenario, scenario_inputs
from orchestration.scenario.schema import MAX_DEPTH, MAX_TOML_BYTES, read_toml

BASE = """
name = "hostile"
stop_time = 0.2
[controller]
algorithm = "asmc"
[controller.asmc]
preset = "paper_asmc"
[plant]
parameter_set = "paper"
[trajectory]
type = "sine"
offset = 0.035
amplitude = 0.025
frequency = 0.25
"""


def write(tmp_path: Path, text: str | bytes, name: str = "s.toml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def refused(capsys, *argv: str) -> str:
    """Run ``ehss`` in-process; assert exit 2 with one line of at most MAX_MESSAGE
    characters (plus the ``ehss run: error: `` prefix); return it."""
    code = main(list(argv))
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert len(lines[0]) <= MAX_MESSAGE + 30 and lines[0].isprintable(), lines[0]
    return lines[0]


def run_args(path: Path, tmp_path: Path, *extra: str) -> list[str]:
    return ["run", str(path), "-o", str(tmp_path / "out"), "-q", "--no-plots", *extra]


# -- the file itself ---------------------------------------------------------------------

def test_binary_file(tmp_path, capsys):
    path = write(tmp_path, bytes(range(256)) * 8)
    assert "not a UTF-8 text file" in refused(capsys, *run_args(path, tmp_path))


def test_oversized_file(tmp_path, capsys):
    path = write(tmp_path, BASE + "# " + "x" * MAX_TOML_BYTES + "\n")
    assert "larger than the limit of 1 MiB" in refused(capsys, *run_args(path, tmp_path))


@pytest.mark.parametrize("nested", [
    "x = " + "[" * 5000 + "]" * 5000,                   # RecursionError inside tomllib
    "x = " + "[" * 40 + "]" * 40,                       # parses, nests too deep for us
    "x = " + "{a = " * 40 + "1" + "}" * 40,
    "[" + ".".join(["t"] * 200) + "]\nk = 1",           # dotted keys, no recursion at all
])
def test_deeply_nested_arrays_and_tables(tmp_path, capsys, nested):
    path = write(tmp_path, BASE + nested + "\n")
    assert f"nested more than {MAX_DEPTH} levels" in refused(capsys,
                                                              *run_args(path, tmp_path))


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs a named pipe")
def test_a_named_pipe_is_not_read(tmp_path, capsys):
    path = tmp_path / "pipe.toml"
    os.mkfifo(path)
    assert "not a regular file" in refused(capsys, *run_args(path, tmp_path))


def test_directory_and_missing_file(tmp_path, capsys):
    (tmp_path / "d.toml").mkdir()
    assert "is a directory" in refused(capsys, *run_args(tmp_path / "d.toml", tmp_path))
    assert "file not found" in refused(capsys, *run_args(tmp_path / "no.toml", tmp_path))


def test_many_unknown_keys_give_a_short_message_fast(tmp_path, capsys):
    keys = "\n".join(f"unknown_key_number_{i} = {i}" for i in range(25_000))
    path = write(tmp_path, BASE.replace('name = "hostile"', f'name = "hostile"\n{keys}'))
    start = time.perf_counter()
    line = refused(capsys, *run_args(path, tmp_path))
    assert time.perf_counter() - start < 10.0
    assert "unknown key 'unknown_key_number_0'" in line and "more problems)" in line


def test_control_characters_in_keys_stay_on_one_line(tmp_path, capsys):
    path = write(tmp_path, BASE + '"evil\\nkey\\u001b[2J" = 1\n')
    line = refused(capsys, *run_args(path, tmp_path))
    assert "\\x1b" in line and "\x1b" not in line


def test_one_line_caps_and_escapes():
    assert one_line("a\n\tb  c") == "a b c"
    assert one_line("x" * 1000).endswith("...") and len(one_line("x" * 1000)) == MAX_MESSAGE
    error = UserInputError.collected("f.toml", [f"problem {i} " + "y" * 30
                                                for i in range(10_000)])
    assert len(str(error)) <= MAX_MESSAGE and "more problems)" in str(error)


# -- numbers ------------------------------------------------------------------------------

@pytest.mark.parametrize("override, key", [
    ("stop_time=" + "9" * 400, "key 'stop_time'"),
    ("step=" + "9" * 400, "key 'step'"),
    ("plant.parameters.ps=" + "9" * 400, "key 'plant.parameters.ps'"),
    ("trajectory.amplitude=-" + "9" * 400, "key 'trajectory.amplitude'"),
    ("stop_time=nan", "key 'stop_time'"),
    ("stop_time=1e308", "more than 1e+308 steps"),             # more steps than a float
    ("step=5e-324", "key 'stop_time'"),
    ("stop_time=inf", "key 'stop_time'"),
    ("stop_time=-1.0", "key 'stop_time'"),
    ("sensors.seed=4294967297", "key 'sensors.seed'"),
    ("plant.parameters.seed=4294967297", "parameter plant.seed"),
    ("controller.parameters.estimator=1.5", "parameter controller.estimator"),
    ("controller.parameters.u_max=true", "parameter controller.u_max"),
])
def test_numbers_no_float_or_fmi2_integer_can_hold(tmp_path, capsys, override, key):
    path = write(tmp_path, BASE)
    assert key in refused(capsys, *run_args(path, tmp_path, "--set", override))


# -- limits on the work -------------------------------------------------------------------

def test_steps_limit_before_any_allocation(tmp_path, capsys):
    path = write(tmp_path, BASE)
    line = refused(capsys, *run_args(path, tmp_path, "--set", "stop_time=1e12"))
    assert "key 'stop_time': 1e+15 steps" in line and "--max-steps" in line
    line = refused(capsys, *run_args(path, tmp_path, "--set", "step=1e-12"))
    assert "2e+11 steps" in line
    line = refused(capsys, *run_args(path, tmp_path, "--max-steps", "100"))
    assert "200 steps, more than the limit of 100" in line


def test_inner_steps_of_the_plant_and_the_controller(tmp_path, capsys):
    path = write(tmp_path, BASE)
    line = refused(capsys, *run_args(path, tmp_path, "--set", "plant.parameters.h_max=1e-8"))
    assert "parameter plant.h_max" in line and "at most 10000" in line
    line = refused(capsys, *run_args(path, tmp_path, "--set", "controller.parameters.Ts=1e-7"))
    assert "parameter controller.Ts" in line and "limit of 1000" in line
    line = refused(capsys, *run_args(path, tmp_path, "--set", "controller.parameters.Ts=3e-4"))
    assert "not a whole multiple" in line
    line = refused(capsys, *run_args(path, tmp_path, "--set", "plant.parameters.h_max=1e-7",
                                     "--max-inner-steps", "1e5"))
    assert "2e+06 plant RK4 substeps and controller samples" in line
    assert "--max-inner-steps" in line


def test_record_memory_limit(tmp_path, capsys):
    from orchestration.master.limits import Limits

    with pytest.raises(UserInputError, match=r"needs .* MiB, more than the limit of 1 MiB"):
        Limits(max_record_mib=1.0).check_record(100_000, 30, "s.toml")
    Limits(max_record_mib=1.0).check_record(1000, 30, "s.toml")


def test_frequency_at_or_above_nyquist(tmp_path, capsys):
    path = write(tmp_path, BASE)
    line = refused(capsys, *run_args(path, tmp_path, "--set", "trajectory.frequency=500.0"))
    assert "key 'trajectory.frequency'" in line and "Nyquist frequency 500 Hz" in line
    line = refused(capsys, *run_args(path, tmp_path, "--set", "trajectory.frequency=1e200"))
    assert "Nyquist" in line


def test_profiles_that_overflow_on_the_grid(tmp_path):
    data = {"name": "t", "stop_time": 0.01, "controller": {"algorithm": "pid"},
            "trajectory": {"type": "point_to_point", "positions": [0.0, 0.05],
                           "move_time": 1e-120}}
    scenario = load_scenario(data)
    times = np.linspace(0.0, 0.01, 11)
    with pytest.raises(UserInputError, match="key 'trajectory'"):
        scenario_inputs(scenario, times)
    data["trajectory"] = {"type": "sine", "offset": 0.0, "amplitude": 1e300,
                          "frequency": 400.0}
    with pytest.raises(UserInputError, match="not finite on the grid"):
        scenario_inputs(load_scenario(data), times)


def test_force_table_must_be_increasing(tmp_path):
    table = tmp_path / "F.csv"
    table.write_text("t,F\n0,0\n0.5,10\n0.2,5\n")
    data = {"name": "t", "stop_time": 0.01, "controller": {"algorithm": "pid"},
            "trajectory": {"type": "sine", "offset": 0.0, "amplitude": 0.01, "frequency": 1.0},
            "disturbance": {"force": [{"type": "table", "file": str(table)}]}}
    scenario = load_scenario(data)
    with pytest.raises(UserInputError, match="strictly increasing t"):
        scenario_inputs(scenario, np.linspace(0.0, 0.01, 11))
    table.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(UserInputError, match="F.csv: key 'disturbance.force.file'"):
        scenario_inputs(scenario, np.linspace(0.0, 0.01, 11))


# -- values the FMUs refuse at initialisation ---------------------------------------------

@pytest.mark.parametrize("override, expected", [
    ("controller.parameters.Ts=0.0", "parameter controller.Ts: must be > 0, got 0.0"),
    ("controller.parameters.u_max=-1.0", "parameter controller.u_max"),
    ("controller.parameters.estimator=7", "parameter controller.estimator: must be one of"),
    ("controller.asmc.parameters.phi2_0=5.0", "parameter controller.phi2_0"),
    # a sliding surface with a negative coefficient is not Hurwitz (Eq. 13)
    ("controller.asmc.parameters.c2=-600.0", "parameter controller.c2: expected >= 0.0"),
    ("controller.asmc.parameters.c1=0.0", "parameter controller.c1: must be > 0"),
    ("plant.parameters.beta_e=-1.0", "parameter 'beta_e': must be > 0"),
    ("plant.parameters.x0=0.5", "key 'plant.parameters.x0'"),
    ("plant.parameters.rk4_core=7", "parameter plant.rk4_core: expected one of"),
])
def test_values_the_fmus_refuse_are_refused_at_validation(tmp_path, capsys, override,
                                                          expected):
    path = write(tmp_path, BASE)
    assert expected in refused(capsys, *run_args(path, tmp_path, "--set", override))


def lower_bounds() -> list[tuple[str, str, float | int]]:
    """(FMU half, parameter, the next value below its bound) for every unconditional lower
    bound of both variable tables."""
    from controller_fmu.build import table as controller_table
    from plant_fmu.build import table as plant_table

    out = []
    for kind, table in (("plant", plant_table()), ("controller", controller_table())):
        for var in table.model_parameters:
            lo = var.numeric_bounds()[0]
            if lo is not None:
                value = math.nextafter(lo, -math.inf)
                out.append((kind, var.name, math.floor(value) if var.type == "Integer"
                            else value))
    return out


LOWER_BOUNDS = lower_bounds()
#: The signed parameters whose negative values the FMUs and `ehss run` once accepted.
ONCE_ACCEPTED = {("controller", n) for n in (
    "Kp", "Ki", "Kd", "Tf", "k_s", "eta", "gamma1", "gamma2", "gamma3", "gamma4",
    "est_jerk_psd", "m_nom", "A1_nom", "A2_nom", "B_nom")} | {("plant", "zeta_v")}


def test_the_signed_parameters_are_among_the_bounded_ones():
    assert ONCE_ACCEPTED <= {(kind, name) for kind, name, _ in LOWER_BOUNDS}


@pytest.mark.parametrize("kind, name, value", LOWER_BOUNDS,
                         ids=[f"{k}.{n}" for k, n, _ in LOWER_BOUNDS])
def test_a_value_below_a_lower_bound_is_refused_naming_the_key(tmp_path, capsys, kind,
                                                               name, value):
    path = write(tmp_path, BASE)
    key = f"{kind}.parameters.{name}"
    line = refused(capsys, *run_args(path, tmp_path, "--set", f"{key}={value!r}"))
    assert f"key '{key}'" in line and name in line.split(f"key '{key}'", 1)[1], line


@pytest.mark.parametrize("name, value", [(n, v) for k, n, v in LOWER_BOUNDS
                                         if k == "controller"])
def test_a_value_below_a_lower_bound_in_a_preset_names_the_preset(tmp_path, capsys, name,
                                                                  value):
    from orchestration.resources import PRESETS_DIR

    shipped = (PRESETS_DIR / "paper_asmc.toml").read_text()
    lines = [line for line in shipped.splitlines() if not line.startswith(f"{name} ")]
    (tmp_path / "presets").mkdir()
    preset = tmp_path / "presets" / "mine.toml"
    preset.write_text("\n".join(lines) + f"\n{name} = {value!r}\n")
    path = write(tmp_path, BASE.replace('preset = "paper_asmc"', 'preset = "mine"'))
    line = refused(capsys, *run_args(path, tmp_path))
    assert line.split(": error: ", 1)[1].startswith(f"{preset}: key 'parameters.{name}'"), line


SPRING = BASE + """
[disturbance.spring]
stiffness = 1.0e4
preload = 100.0
"""


@pytest.mark.parametrize("overrides, expected", [
    # a tension spring slack over the whole stroke (a "compressive preload") never acts:
    # the run would be the no-load run, reported as the spring experiment
    (["disturbance.spring.preload=-1e7"],
     "key 'disturbance.spring.preload': the spring never pulls"),
    (["disturbance.spring.stiffness=0.0", "disturbance.spring.preload=-5.0"],
     "key 'disturbance.spring.preload': the spring never pulls"),
    # one parameter given twice: the spring's or the sensors' table would win silently
    (["plant.parameters.k_spring=1e12"], "key 'plant.parameters.k_spring': also given as "
                                         "disturbance.spring.stiffness"),
    (["plant.parameters.seed=5", "sensors.seed=3"],
     "key 'plant.parameters.seed': also given as sensors.seed"),
    (["controller.parameters.algorithm=2"],
     "key 'controller.parameters.algorithm': the law is chosen by controller.algorithm"),
    (["controller.asmc.parameters.algorithm=0"],
     "key 'controller.asmc.parameters.algorithm': the law is chosen by"),
])
def test_values_that_would_be_ignored_are_refused(tmp_path, capsys, overrides, expected):
    path = write(tmp_path, SPRING)
    options = [a for o in overrides for a in ("--set", o)]
    assert expected in refused(capsys, *run_args(path, tmp_path, *options))


def test_a_spring_that_pulls_only_part_of_the_stroke_is_kept(tmp_path):
    """A slack spring that pulls beyond 50 mm, and one switched on during the run, act."""
    s = load_scenario(write(tmp_path, SPRING), ["disturbance.spring.preload=-500.0",
                                                "disturbance.spring.t_on=0.1"])
    assert (s.plant_parameters["F_spring0"], s.plant_parameters["t_spring_on"]) == (-500.0,
                                                                                    0.1)


def test_project_rules_apply_without_a_parameter_set(tmp_path, capsys):
    """The plant's rules come from the FMU check, not only from the named set."""
    path = write(tmp_path, BASE.replace('[plant]\nparameter_set = "paper"\n', ""))
    line = refused(capsys, *run_args(path, tmp_path, "--set", "plant.parameters.p0=10.0",
                                     "--set", "plant.parameters.ps=5.0"))
    assert "parameter plant.ps: must be > p0" in line


def test_declared_min_of_a_third_party_variable(tmp_path):
    """The generic check reads the FMU's declared min and max (any FMU)."""
    from orchestration.master.model_description import value_problem

    class Var:
        type, min, max, declaredType = "Real", "0.5", "2.0", None

    assert value_problem(Var, 1.0) is None
    assert "declared min" in value_problem(Var, 0.1)
    assert "declared max" in value_problem(Var, 3)
    assert "finite" in value_problem(Var, math.nan)
    Var.type = "Integer"
    assert "fmi2Integer" in value_problem(Var, 2 ** 40)


def test_declared_integer_bounds_are_shown_as_integers():
    """An Integer's or Enumeration's declared bounds read "<= 2", a Real's "<= 2.0"."""
    from orchestration.master.model_description import value_problem

    class Var:
        type, min, max, declaredType = "Integer", "0", "2", None

    assert value_problem(Var, 3) == "expected <= 2 (the FMU's declared max), got 3"
    assert value_problem(Var, -1) == "expected >= 0 (the FMU's declared min), got -1"
    Var.type = "Enumeration"
    assert value_problem(Var, 5) == "expected <= 2 (the FMU's declared max), got 5"
    Var.type, Var.max = "Real", "2"
    assert value_problem(Var, 3.5) == "expected <= 2.0 (the FMU's declared max), got 3.5"


# -- names, presets and output folders -----------------------------------------------------

@pytest.mark.parametrize("name", ["../escape", "/tmp/abs", "a/b", "..", "nul", "a\\b",
                                  "x" * 101, " padded"])
def test_names_that_would_leave_the_output_folder(tmp_path, capsys, name):
    path = write(tmp_path, BASE.replace('name = "hostile"', f"name = {name!r}".replace(
        "'", '"').replace("\\", "\\\\")))
    assert "key 'name'" in refused(capsys, "run", str(path), "-q", "--no-plots")


def test_preset_names_stay_in_the_preset_folders(tmp_path, capsys):
    path = write(tmp_path, BASE)
    line = refused(capsys, *run_args(path, tmp_path, "--set",
                                     'controller.asmc.preset="../paper_no_load"'))
    assert "key 'controller.asmc.preset'" in line
    from orchestration.scenario.presets import find_preset, preset_folders

    assert find_preset("../paper_no_load", preset_folders(tmp_path)) is None


@pytest.mark.parametrize("change, key, expected", [
    ("c3 = 1.0\n", "parameters.c3", "has no variable 'c3'"),
    ("c2 = -600.0\n", "parameters.c2", "expected >= 0.0"),
    ("phi2_0 = 5.0\n", "parameters.phi2_0", "initial estimate 5.0 outside"),
    ("Ts = 0.0007\n", "parameters.Ts", "Ts"),
])
def test_a_bad_gain_of_a_preset_names_the_preset_file_and_key(tmp_path, capsys, change,
                                                              key, expected):
    """A value the FMUs refuse is reported at the file it is written in: the preset's
    own file and key, not the scenario that names the preset."""
    from orchestration.resources import PRESETS_DIR

    shipped = (PRESETS_DIR / "paper_asmc.toml").read_text()
    name = change.split(" ")[0]
    lines = [line for line in shipped.splitlines() if not line.startswith(f"{name} ")]
    (tmp_path / "presets").mkdir()
    preset = tmp_path / "presets" / "mine.toml"
    preset.write_text("\n".join(lines) + "\n" + change)
    path = write(tmp_path, BASE.replace('preset = "paper_asmc"', 'preset = "mine"'))
    line = refused(capsys, *run_args(path, tmp_path))
    assert line.split(": error: ", 1)[1].startswith(f"{preset}: key '{key}'"), line
    assert expected in line and str(path) not in line


def test_bad_values_from_the_scenario_and_its_preset_name_both_files(tmp_path, capsys):
    from orchestration.resources import PRESETS_DIR

    (tmp_path / "presets").mkdir()
    preset = tmp_path / "presets" / "mine.toml"
    preset.write_text((PRESETS_DIR / "paper_asmc.toml").read_text() + "c3 = 1.0\n")
    path = write(tmp_path, BASE.replace('preset = "paper_asmc"', 'preset = "mine"').replace(
        "[controller.asmc]", "[controller.parameters]\nTs = -1\n[controller.asmc]"))
    line = refused(capsys, *run_args(path, tmp_path))
    message = line.split(": error: ", 1)[1]
    assert message.startswith(f"{path}: key 'controller.parameters.Ts': parameter "
                              f"controller.Ts: expected >= 0.0"), message
    # the preset's problem follows, named by its file (cut here: the paths are long)
    assert (f"; {preset}: key 'parameters.c3'" in message
            or message.endswith("(and 1 more problem)")), message
    # a plant value is named by the key it is written at, here a [disturbance.spring] key
    line = refused(capsys, *run_args(path, tmp_path, "--set", "disturbance.spring.stiffness=-5.0",
                                     "--set", "disturbance.spring.preload=1000.0"))
    assert "key 'disturbance.spring.stiffness': parameter 'k_spring': must be >= 0" in line
    # a value given on the command line is named by its --set item, not by the file
    path = write(tmp_path, BASE.replace('preset = "paper_asmc"', 'preset = "mine"'))
    line = refused(capsys, *run_args(path, tmp_path, "--set", "controller.parameters.c1=-1"))
    message = line.split(": error: ", 1)[1]
    assert message.startswith(f"{path}: --set controller.parameters.c1=-1: key "
                              f"'controller.parameters.c1': parameter controller.c1: expected "
                              f">= 0.0"), message
    assert (f"; {preset}: key 'parameters.c3'" in message
            or message.endswith("(and 1 more problem)")), message


def test_output_folder_below_a_file_or_unwritable(tmp_path, capsys):
    path = write(tmp_path, BASE)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    line = refused(capsys, "run", str(path), "-o", str(blocker / "sub"), "-q")
    assert "cannot create the folder" in line
    assert "exists and is not a directory" in refused(capsys, "run", str(path), "-o",
                                                      str(blocker), "-q")
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        assert "not writable" in refused(capsys, "run", str(path), "-o", str(locked), "-q")


# -- acceptance rules ---------------------------------------------------------------------

RULE = '\n[[acceptance]]\nname = "r"\n{body}\n'


@pytest.mark.parametrize("body, expected", [
    ('signal = "plant.nope"\nmax_abs = 1.0', "key 'acceptance[0].signal': no recorded signal"),
    ('signal = "plant.xx"\nmax_abs = 1.0', "did you mean 'plant.x'"),
    ('metric = "rms"\nmax = 1.0', "key 'acceptance[0].metric': no metric 'rms'"),
    ('signal = "plant.x"\nafter = 0.15\nbefore = 0.1\nmax_abs = 1.0',
     "key 'acceptance[0].before'"),
    ('signal = "plant.x"\nafter = 1.0\nmax_abs = 1.0',
     "the window starts at 1.0 s, after the run ends (stop_time = 0.2 s)"),
    ('metric = "final_phi1_hat"\nmax = 1.0\n[record]\nvariables = ["plant.v"]',
     "no metric 'final_phi1_hat'"),
])
def test_acceptance_rules_that_cannot_be_judged(tmp_path, capsys, body, expected):
    path = write(tmp_path, BASE + RULE.format(body=body))
    assert expected in refused(capsys, *run_args(path, tmp_path))


def test_window_rules_of_other_controllers_are_not_judged(tmp_path):
    body = 'signal = "plant.x"\nafter = 1.0\nmax_abs = 1.0\ncontrollers = ["pid"]'
    assert load_scenario(write(tmp_path, BASE + RULE.format(body=body))).acceptance == []


def test_limits_object_is_used_by_load_scenario(tmp_path):
    with pytest.raises(UserInputError, match="limit of 10 "):
        load_scenario(write(tmp_path, BASE), limits=Limits(max_steps=10))


def test_read_toml_of_a_good_file(tmp_path):
    assert read_toml(write(tmp_path, BASE))["name"] == "hostile"
    assert sys.getrecursionlimit() > MAX_DEPTH


SWEEP = """
[sweep]
scenario = "s.toml"
{body}
"""


@pytest.mark.parametrize("body, expected", [
    ('samples = 1000000000\n[parameters."plant.parameters.m"]\ndistribution = "uniform"\n'
     'low = 3.0\nhigh = 5.0', "key 'sweep.samples': expected an integer in [1, 1000000]"),
    ('[parameters."plant.parameters.m"]\nstart = 3.0\nstop = 5.0\nnum = 1000000000',
     "num': expected an integer in [2, 1000000]"),
    ("".join(f'[parameters."plant.parameters.{p}"]\nstart = 1.0\nstop = 2.0\nnum = 200\n'
             for p in ("m", "A1", "A2")), "8e+06 runs"),
])
def test_sweep_files_that_ask_for_too_many_runs(tmp_path, capsys, body, expected):
    """A billion runs would be generated (and kept in memory) before the first one."""
    write(tmp_path, BASE)
    path = write(tmp_path, SWEEP.format(body=body), "sweep.toml")
    assert expected in refused(capsys, "sweep", str(path), "-o", str(tmp_path / "o"))


def test_lists_that_multiply_the_work_are_capped(tmp_path, capsys):
    amplitudes = ", ".join(["0.001"] * 2000)
    path = write(tmp_path, BASE.replace('type = "sine"', 'type = "multisine"').replace(
        "amplitude = 0.025\nfrequency = 0.25", f"amplitudes = [{amplitudes}]\n"
                                               f"frequencies = [{amplitudes}]"))
    assert "at most 1000 items, got 2000 items" in refused(capsys, *run_args(path, tmp_path))
    rules = "".join('[[acceptance]]\nsignal = "plant.x"\nmax_abs = 1.0\n' for _ in range(101))
    path = write(tmp_path, BASE + rules)
    assert "key 'acceptance'" in refused(capsys, *run_args(path, tmp_path))


def test_export_below_a_file(tmp_path, capsys):
    blocker = write(tmp_path, "x", "file")
    path = write(tmp_path, BASE)
    assert "exists and is not a directory" in refused(capsys, "export-ssp", str(path), "-o",
                                                      str(blocker / "x.ssp"))


def test_build_below_a_file(tmp_path, capsys):
    """ehss build -o below a file: exit 2 before anything is compiled (was exit 1 with the
    operating system's error)."""
    blocker = write(tmp_path, "x", "file")
    line = refused(capsys, "build", "-o", str(blocker / "x"))
    assert f"-o {blocker / 'x'}: cannot create the folder" in line


def test_a_name_that_cannot_be_a_folder_names_the_file(tmp_path):
    """The default output folder of a run whose name is no folder name (an SSP package's
    system, a name that the _compare suffix makes too long): the message names the file."""
    from orchestration.cli.commands.common import default_output

    assert default_output("paper", "_compare", source="s.toml") == Path("out/paper_compare")
    with pytest.raises(UserInputError, match=r"^p\.ssp: name '\.\./\.\./x' cannot be a "
                                             r"folder name below out/"):
        default_output("../../x", source="p.ssp")
    with pytest.raises(UserInputError, match="^s.toml: name 'aaa"):
        default_output("a" * 100, "_compare", source="s.toml")


@pytest.mark.parametrize("name", ["$x$", "$\\frac{a}{b}$", "a$b", "$x^{$", "$$"])
def test_plot_titles_with_dollars(tmp_path, name):
    """A scenario name with ``$`` (mathtext to matplotlib) is drawn as it is: every plot is
    written."""
    import pandas as pd

    from orchestration.results.plots import save_run_plots

    t = np.linspace(0.0, 0.1, 11)
    frame = pd.DataFrame({"time": t, "controller.x_ref": t, "plant.x": t, "controller.e": t,
                          "controller.u": t, "plant.p1": t, "plant.p2": t})
    paths = save_run_plots(frame, tmp_path, title=name)
    assert paths and all(p.stat().st_size > 0 for p in paths)


def test_tune_never_overwrites_a_preset_silently(tmp_path, capsys):
    """A preset stays as it is unless --force is given (checked before any tuning run):
    the default name of a seed's preset, a --name among the shipped presets, and a name
    that is no file name."""
    from orchestration.apps.study import preset_name
    from orchestration.resources import PRESETS_DIR, SCENARIOS_DIR

    scenario = str(SCENARIOS_DIR / "paper_no_load.toml")
    shipped = {p.name: p.read_bytes() for p in PRESETS_DIR.iterdir()}
    own = tmp_path / "presets"
    own.mkdir()
    existing = own / f"{preset_name('paper', 'pid', 1)}.toml"
    existing.write_text("# an earlier tuning\n")
    line = refused(capsys, "tune", scenario, "--controller", "pid", "--seeds", "1",
                   "--preset-dir", str(own))
    assert f"{existing.name}: exists" in line and "--force" in line
    assert "exists" in refused(capsys, "tune", scenario, "--controller", "pid", "--name",
                               "paper_pid")
    assert "--name '../escape'" in refused(capsys, "tune", scenario, "--controller", "pid",
                                           "--name", "../escape")
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert "--preset-dir" in refused(capsys, "tune", scenario, "--controller", "pid",
                                     "--preset-dir", str(blocker / "presets"))
    assert existing.read_text() == "# an earlier tuning\n"
    assert {p.name: p.read_bytes() for p in PRESETS_DIR.iterdir()} == shipped
