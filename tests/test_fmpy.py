"""Cross-checks of the packed FMUs with fmpy: static validation, and `fmpy.simulate_fmu`
against `twr simulate` on the same experiments (same columns, values within 1e-9 scaled).

Every FMU of `twr list` (see twr_support.py for where the FMUs and twr come from).
"""

import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from twr_support import FMU_IDS, fmu, twr_binary

# Agreement required between fmpy and twr: |a - b| <= RTOL * (1 + |b|).
RTOL = 1e-9

# The bump scenario: rolling onto the bump, leaning, no stop at a fall.
BUMP_START = {"x0": 0.5, "x_dot0": 1.0, "theta0": 0.05, "stop_on_fall": False}


def plant_fmu() -> Path:
    return fmu("TwrPlant")


def twr_simulate(fmu: Path, out: Path, *args: str) -> np.ndarray:
    command = [str(twr_binary()), "simulate", str(fmu), "--out", str(out), *args]
    run = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"{' '.join(command)} failed:\n{run.stdout}{run.stderr}"
    return read_csv(str(out))


def enumeration_value(fmu: Path, variable: str, item: str) -> int:
    """The integer of an enumeration item (fmpy takes Enumeration start values as int)."""
    md = read_model_description(str(fmu))
    declared = next(v for v in md.modelVariables if v.name == variable).declaredType
    return int(next(i.value for i in declared.items if i.name == item))


def assert_same_results(fmpy_result: np.ndarray, twr_result: np.ndarray) -> None:
    assert fmpy_result.dtype.names == twr_result.dtype.names, "different columns"
    assert len(fmpy_result) == len(twr_result), f"{len(fmpy_result)} rows from fmpy, {len(twr_result)} from twr"
    worst = {}
    for name in fmpy_result.dtype.names:
        a = np.asarray(fmpy_result[name], dtype=np.float64)
        b = np.asarray(twr_result[name], dtype=np.float64)
        excess = np.abs(a - b) - RTOL * (1.0 + np.abs(b))
        bad = np.flatnonzero(~(excess <= 0.0) & ~(np.isnan(a) & np.isnan(b)))
        if bad.size:
            worst[name] = (int(bad[0]), float(a[bad[0]]), float(b[bad[0]]))
    assert not worst, f"fmpy and twr disagree (column: first row, fmpy, twr): {worst}"


@pytest.mark.parametrize("name", FMU_IDS)
def test_validate_fmu_finds_no_problem(name):
    assert validate_fmu(str(fmu(name))) == []


def test_default_experiment_matches_fmpy(tmp_path):
    plant = plant_fmu()
    reference = simulate_fmu(str(plant))
    result = twr_simulate(plant, tmp_path / "twr.csv")
    assert_same_results(reference, result)


def test_a_fall_ends_both_runs_at_the_same_time(tmp_path):
    plant = plant_fmu()
    reference = simulate_fmu(str(plant), start_values={"theta0": 0.05})
    result = twr_simulate(plant, tmp_path / "twr.csv", "--set", "theta0=0.05")
    assert_same_results(reference, result)
    assert reference["time"][-1] < float(read_model_description(str(plant)).defaultExperiment.stopTime)
    assert reference["fallen"][-1]


def test_bump_with_a_torque_input_matches_fmpy(tmp_path):
    plant = plant_fmu()
    # T = 2 sin(3 t) N.m sampled on the communication grid; the CSV holds the exact
    # doubles (repr round-trips) that fmpy gets as a structured array.
    t = np.arange(301) * 0.01
    torque = 2.0 * np.sin(3.0 * t)
    signals = np.array(list(zip(t, torque)), dtype=[("time", np.float64), ("T", np.float64)])
    input_csv = tmp_path / "input.csv"
    with open(input_csv, "w") as f:
        f.write("time,T\n")
        for a, b in zip(t, torque):
            f.write(f"{float(a)!r},{float(b)!r}\n")

    start_values = dict(BUMP_START, terrain=enumeration_value(plant, "terrain", "bump"))
    reference = simulate_fmu(str(plant), stop_time=3.0, output_interval=0.01, start_values=start_values, input=signals)

    sets = [f"--set={name}={str(value).lower()}" for name, value in BUMP_START.items()]
    result = twr_simulate(
        plant, tmp_path / "twr.csv", "--stop", "3", "--step", "0.01", "--set", "terrain=bump", *sets,
        "--input", str(input_csv),
    )
    assert_same_results(reference, result)
    assert reference["time"][-1] == 3.0
    assert np.ptp(reference["z"]) > 0.01, "the run reaches the bump"


def test_start_values_in_degrees(tmp_path):
    """The angles' DisplayUnit deg (factor 180/pi): fmpy converts (5, 'deg') to rad, and
    the run is the one started from that number of radians."""
    plant = plant_fmu()
    md = read_model_description(str(plant))
    rad = next(u for u in md.unitDefinitions if u.name == "rad")
    deg = next(d for d in rad.displayUnits if d.name == "deg")
    assert deg.factor == 180.0 / np.pi
    theta0 = next(v for v in md.modelVariables if v.name == "theta0")
    assert theta0.declaredType is None and theta0.unit == "rad" and theta0.displayUnit == "deg"
    in_degrees = simulate_fmu(str(plant), stop_time=0.5, start_values={"theta0": (5.0, "deg")})
    in_radians = simulate_fmu(str(plant), stop_time=0.5, start_values={"theta0": 5.0 / deg.factor})
    assert np.array_equal(in_degrees["theta"], in_radians["theta"])
    assert abs(in_degrees["theta"][0] - np.deg2rad(5.0)) < 1e-15
