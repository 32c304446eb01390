"""Our co-simulation master `twr cosim` against an independent one scripted with fmpy
(tests/cosim_fmpy.py, same step order): TwrPlant + TwrBaseline, theta0 = 5 deg, 5 s at
h = 1 ms. Same columns, every value within 1e-9 (scaled).

See twr_support.py for where the FMUs and twr come from.
"""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv

from cosim_fmpy import ordered_outputs
from twr_support import fmu, twr_binary

SCRIPT = Path(__file__).resolve().parent / "cosim_fmpy.py"

THETA0 = math.radians(5.0)  # 0.08726646259971647
STOP = 5.0
STEP = 0.001
# |a - b| <= RTOL (1 + |b|).
RTOL = 1e-9


def scenario_args(out: Path) -> list:
    return [
        "--plant", str(fmu("TwrPlant")),
        "--controller", str(fmu("TwrBaseline")),
        "--set", f"plant.theta0={THETA0!r}",
        "--stop", repr(STOP),
        "--step", repr(STEP),
        "--out", str(out),
    ]


def run(command: list, what: str) -> None:
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{what} failed: {' '.join(command)}\n{done.stdout}{done.stderr}"


@pytest.fixture(scope="module")
def fmpy_result(tmp_path_factory) -> np.ndarray:
    out = tmp_path_factory.mktemp("fmpy") / "fmpy_cosim.csv"
    run([sys.executable, str(SCRIPT), *scenario_args(out)], "the fmpy co-simulation")
    return read_csv(str(out))


def expected_columns() -> list:
    names = ["time"]
    for role, name in (("plant", "TwrPlant"), ("controller", "TwrBaseline")):
        md = read_model_description(str(fmu(name)))
        names += [f"{role}.{v.name}" for v in ordered_outputs(md)]
    return names


def test_the_fmpy_script_balances_the_robot(fmpy_result):
    """The reference run itself: its layout, its time grid and a non-trivial trajectory."""
    assert list(fmpy_result.dtype.names) == expected_columns()
    steps = round(STOP / STEP)
    assert len(fmpy_result) == steps + 1
    assert np.array_equal(fmpy_result["time"], np.arange(steps + 1) * STEP), "t_k = k h"
    assert fmpy_result["time"][-1] == STOP
    assert fmpy_result["plant.theta"][0] == THETA0
    assert not np.any(fmpy_result["plant.fallen"])
    assert abs(fmpy_result["plant.theta"][-1]) < 0.1 * THETA0, "the LQR brings the body up"
    assert np.max(np.abs(fmpy_result["controller.T"])) > 0.1, "the controller acts"
    # Rows are recorded after T is set: the plant's P_motor = T (phi_dot - theta_dot) of
    # row k is that of the controller's T of row k (read before T was set, it would lag).
    r = fmpy_result
    power = r["controller.T"] * (r["plant.phi_dot"] - r["plant.theta_dot"])
    assert np.allclose(r["plant.P_motor"], power, rtol=1e-12, atol=1e-12)


def test_twr_cosim_agrees_with_the_fmpy_script(fmpy_result, tmp_path):
    out = tmp_path / "twr_cosim.csv"
    command = [str(twr_binary()), "cosim", *scenario_args(out)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, (
        f"`twr cosim` failed (is the subcommand built into {command[0]}?): {' '.join(command)}\n"
        f"{done.stdout}{done.stderr}"
    )
    with open(out) as f:
        header = f.readline().rstrip("\n").split(",")
    assert all(len(h) >= 2 and h[0] == '"' and h[-1] == '"' for h in header), f"unquoted header: {header}"
    ours = read_csv(str(out))

    assert list(ours.dtype.names) == list(fmpy_result.dtype.names), "different columns"
    assert len(ours) == len(fmpy_result), f"{len(ours)} rows from twr cosim, {len(fmpy_result)} from fmpy"
    worst = {}
    largest = 0.0
    for name in fmpy_result.dtype.names:
        a = np.asarray(ours[name], dtype=np.float64)
        b = np.asarray(fmpy_result[name], dtype=np.float64)
        scaled = np.abs(a - b) / (1.0 + np.abs(b))
        largest = max(largest, float(np.max(scaled)))
        bad = np.flatnonzero(~(scaled <= RTOL))
        if bad.size:
            worst[name] = (int(bad[0]), float(a[bad[0]]), float(b[bad[0]]))
    assert not worst, f"twr cosim and fmpy disagree (column: first row, twr, fmpy): {worst}"
    print(f"largest scaled difference: {largest:e}")
