"""The FMI cross-check files of `twr crosscheck` (rules v4.1) checked with fmpy: every
model's `_ref.csv` is reproduced by `fmpy.simulate_fmu` driven by its `_in.csv` and
`_ref.opt` (`fmpy.util.validate_result` finds no outlier; the values even agree to 1e-9),
and the files respect the rules' limits (<= 1 MB, <= 10 columns, quoted header names of
the model description, time first).

Every FMU of `twr list` (see twr_support.py for where the FMUs and twr come from).
"""

import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv, read_ref_opt_file, validate_result

from twr_support import FMU_DIR, FMU_IDS, fmu, twr_binary

MAX_CSV_BYTES = 1_000_000
MAX_COLUMNS = 10
# fmpy and twr agree far better than validate_result's band: |a - b| <= RTOL (1 + |b|).
RTOL = 1e-9


@pytest.fixture(scope="module")
def crosscheck(tmp_path_factory) -> dict:
    """Runs `twr crosscheck` once; returns {model name: its directory}."""
    for name in FMU_IDS:
        fmu(name)
    out = tmp_path_factory.mktemp("crosscheck")
    command = [str(twr_binary()), "crosscheck", "--fmu-dir", str(FMU_DIR), "--out", str(out)]
    run = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"{' '.join(command)} failed:\n{run.stdout}{run.stderr}"
    platform = out / "fmus" / "2.0" / "cs" / "linux64" / "twr-fmi"
    dirs = {d.name: d for d in sorted(platform.glob("*/*")) if d.is_dir()}
    return dirs


def model_dir(crosscheck: dict, path: Path) -> Path:
    md = read_model_description(str(path))
    assert md.modelName in crosscheck, f"no cross-check directory for {md.modelName}: {sorted(crosscheck)}"
    directory = crosscheck[md.modelName]
    assert directory.parent.name == (md.version or directory.parent.name), "the version directory is the FMU's version"
    return directory


def header_names(path: Path) -> list:
    with open(path) as f:
        header = f.readline().rstrip("\n")
    fields = header.split(",")
    for field in fields:
        assert len(field) >= 2 and field[0] == '"' and field[-1] == '"', f"unquoted header field {field!r} in {path.name}"
    return [field[1:-1] for field in fields]


def test_every_fmu_is_exported(crosscheck):
    expected = sorted(read_model_description(str(fmu(name))).modelName for name in FMU_IDS)
    assert sorted(crosscheck) == expected


@pytest.mark.parametrize("name", FMU_IDS)
def test_files_respect_the_rules(crosscheck, name):
    path = fmu(name)
    directory = model_dir(crosscheck, path)
    model = directory.name
    md = read_model_description(str(path))
    names = {v.name for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]

    assert (directory / f"{model}.fmu").read_bytes() == path.read_bytes()
    assert (directory / f"{model}.fmu").stat().st_size <= 10_000_000
    assert (directory / "ReadMe.md").is_file()

    ref = directory / f"{model}_ref.csv"
    assert ref.stat().st_size <= MAX_CSV_BYTES
    header = header_names(ref)
    assert header[0] == "time"
    assert 2 <= len(header) <= MAX_COLUMNS
    assert set(header[1:]) <= names, f"names not in the model description: {set(header[1:]) - names}"
    reference = read_csv(str(ref))
    assert list(reference.dtype.names) == header
    assert np.all(np.diff(reference["time"]) > 0), "time increases"

    opts = read_ref_opt_file(str(directory / f"{model}_ref.opt"))
    assert reference["time"][0] == opts["StartTime"]
    assert reference["time"][-1] == pytest.approx(opts["StopTime"], rel=0, abs=1e-9 * opts["StepSize"])

    in_csv = directory / f"{model}_in.csv"
    if inputs:
        assert in_csv.stat().st_size <= MAX_CSV_BYTES
        assert header_names(in_csv) == ["time", *inputs]
    else:
        assert not in_csv.exists()

    # Booleans are written as 0/1.
    for v in md.modelVariables:
        if v.name in header and v.type == "Boolean":
            assert set(np.unique(reference[v.name])) <= {0.0, 1.0}


@pytest.mark.parametrize("name", FMU_IDS)
def test_fmpy_reproduces_the_reference(crosscheck, name):
    path = fmu(name)
    directory = model_dir(crosscheck, path)
    model = directory.name
    opts = read_ref_opt_file(str(directory / f"{model}_ref.opt"))
    reference = read_csv(str(directory / f"{model}_ref.csv"))
    in_csv = directory / f"{model}_in.csv"
    signals = read_csv(str(in_csv)) if in_csv.exists() else None
    outputs = list(reference.dtype.names[1:])

    result = simulate_fmu(
        str(directory / f"{model}.fmu"),
        start_time=opts["StartTime"],
        stop_time=opts["StopTime"],
        output_interval=opts["StepSize"],
        relative_tolerance=opts["RelTol"],
        input=signals,
        output=outputs,
    )

    assert list(result.dtype.names) == ["time", *outputs]
    # validate_result returns the largest fraction of samples outside the band around the
    # reference, over all signals (0: none); 1 when the result misses the stop time.
    assert validate_result(result, reference, stop_time=opts["StopTime"] - 1e-9 * opts["StepSize"]) == 0

    assert len(result) == len(reference)
    worst = {}
    for name in reference.dtype.names:
        a = np.asarray(result[name], dtype=np.float64)
        b = np.asarray(reference[name], dtype=np.float64)
        excess = np.abs(a - b) - RTOL * (1.0 + np.abs(b))
        bad = np.flatnonzero(~(excess <= 0.0))
        if bad.size:
            worst[name] = (int(bad[0]), float(a[bad[0]]), float(b[bad[0]]))
    assert not worst, f"fmpy and the reference disagree (column: first row, fmpy, reference): {worst}"


def test_validate_result_catches_a_wrong_reference(crosscheck):
    """The check above is not vacuous: a reference off by 20 % of its range fails."""
    directory = crosscheck["TwrPlant"] if "TwrPlant" in crosscheck else next(iter(crosscheck.values()))
    model = directory.name
    reference = read_csv(str(directory / f"{model}_ref.csv"))
    wrong = reference.copy()
    name = reference.dtype.names[1 + np.argmax([np.ptp(reference[n]) for n in reference.dtype.names[1:]])]
    wrong[name] = reference[name] + 0.2 * np.ptp(reference[name])
    assert validate_result(reference, reference) == 0
    assert validate_result(reference, wrong) > 0.5
