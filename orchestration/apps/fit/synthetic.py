"""Rig-like measured data made by the project: a scenario run on a plant with changed
parameters, through the plant's sensor model (noise and quantisation), written as the CSV
that ``ehss fit`` reads (:mod:`.data`). The tests and the shipped example
``scenarios/rig_example/`` are made this way::

    python -m orchestration.apps.fit.synthetic SCENARIO.toml OUT.csv \\
        --set plant.parameters.beta_e=6e8 --sensor x_noise=2e-6 --sensor x_res=1e-6
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from orchestration.api import FAILED, simulate
from orchestration.errors import UserInputError
from orchestration.scenario import parse_override

#: CSV column -> recorded signal of the run.
COLUMNS = {"u": "controller.u", "x": "plant.x_meas", "p1": "plant.p1_meas",
           "p2": "plant.p2_meas"}


def measured_frame(scenario: Path, overrides: Sequence[str] = (),
                   sensors: Mapping[str, float] | None = None,
                   pressures: bool = True, every: int = 1) -> pd.DataFrame:
    """The measured signals of one run of ``scenario`` (``overrides`` as ``--set``;
    ``sensors``: the plant's sensor parameters x_noise, x_res, p_noise, p_res, seed),
    every ``every``-th grid row."""
    result = simulate(scenario, overrides=[*overrides, "acceptance=[]"],
                      start_values={"plant": dict(sensors or {})},
                      record=list(COLUMNS.values()))
    if result.status == FAILED:
        raise UserInputError(f"{scenario}: the run failed: {result.message}")
    f = result.frame.iloc[::every]
    cols = {"time": f["time"].to_numpy()}
    for name, col in COLUMNS.items():
        if pressures or name in ("u", "x"):
            cols[name] = f[col].to_numpy()
    return pd.DataFrame(cols)


def write_csv(frame: pd.DataFrame, path: Path) -> Path:
    """Write ``frame`` as the fit's CSV (times to the microsecond, values to 9 digits)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = frame.copy()
    out["time"] = np.round(out["time"].to_numpy(), 6)
    out.to_csv(path, index=False, float_format="%.9g")
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: write the measured CSV of one run."""
    p = argparse.ArgumentParser(prog="python -m orchestration.apps.fit.synthetic",
                                description="rig-like measured data from a scenario run")
    p.add_argument("scenario", type=Path)
    p.add_argument("output", type=Path)
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--sensor", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--no-pressures", action="store_true")
    p.add_argument("--every", type=int, default=1, help="keep every N-th grid row")
    args = p.parse_args(argv)
    sensors = dict(parse_override(item) for item in args.sensor)
    frame = measured_frame(args.scenario, args.overrides, sensors, not args.no_pressures,
                           args.every)
    print(f"wrote {write_csv(frame, args.output)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
