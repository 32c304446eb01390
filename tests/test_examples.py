"""The examples a user starts from (tools/examples): the fmpy closed-loop script runs,
balances the robot from 5 degrees and writes its figure and CSV; the notebook is stored
without outputs and runs top to bottom under nbclient (the ipykernel of this interpreter),
drawing its figures and a region map of which a share strictly between 0 and 1 converges.
The Dask study scripts (study_region_4d.py, study_robustness.py) run at --size small on a
LocalCluster of 2 worker processes and write their figure and a netCDF file of every point.

FMUs and twr as in twr_support.py ($TWR_FMU_DIR, $TWR_BIN).
"""

import base64
import os
import re
import struct
import subprocess
import sys

import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient

from twr_support import FMU_DIR, ROOT, fmu, twr_binary

EXAMPLES = ROOT / "tools" / "examples"
SCRIPT = EXAMPLES / "closed_loop_fmpy.py"
NOTEBOOK = EXAMPLES / "closed_loop_and_region.ipynb"
# The study scripts at --size small: their netCDF file, their figure, the dims of the
# dataset (sizes) and the summary lines they print (patterns).
STUDIES = {
    "study_region_4d.py": (
        "region_4d.nc", "region_4d_marginals.png",
        {"controller": 2, "theta0_deg": 4, "theta_dot0": 4, "x_dot0": 3, "slope_deg": 3},
        [r"^baseline \(incline-baseline-chapter-4-10deg, TwrBaseline\): converged share (\S+) ",
         r"^lfbc \(incline-lfbc-chapter-4-10deg, TwrLfbc\): converged share (\S+) "]),
    "study_robustness.py": (
        "robustness.nc", "robustness.png", {"theta0_deg": 5, "theta_dot0": 5, "robot": 8},
        [r"^converged share (\S+) "]),
}


def assert_png(data: bytes, what: str) -> None:
    """A PNG: the signature, an IHDR of nonzero size first, IEND last."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{what} is not a PNG"
    assert data[12:16] == b"IHDR", f"{what}: no IHDR chunk first"
    width, height = struct.unpack(">II", data[16:24])
    assert width > 0 and height > 0, f"{what}: {width} x {height} pixels"
    assert data[-8:-4] == b"IEND", f"{what}: truncated (no IEND chunk at the end)"


def run_script(tmp_path, *args):
    fmu("TwrPlant"), fmu("TwrLfbc")  # fails with the build hint if missing
    command = [sys.executable, str(SCRIPT), "--fmu-dir", str(FMU_DIR.resolve()), *args]
    return subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)


def test_script_balances_from_5_degrees(tmp_path):
    png, csv = tmp_path / "figs" / "loop.png", tmp_path / "loop.csv"
    run = run_script(tmp_path, "--theta0-deg", "5", "--stop", "2", "--out", str(png), "--csv", str(csv))
    assert run.returncode == 0, f"the script failed:\n{run.stdout}{run.stderr}"

    lines = run.stdout.splitlines()
    assert len(lines) == 1, f"expected one summary line, got:\n{run.stdout}"
    match = re.fullmatch(r"t = (\S+) s: final pitch (\S+) deg, max \|pitch\| (\S+) deg, balanced: (yes|no) .*", lines[0])
    assert match, f"unexpected summary line: {lines[0]}"
    end, final, peak, balanced = float(match[1]), float(match[2]), float(match[3]), match[4]
    assert end == 2.0 and balanced == "yes" and abs(final) < 1.0, lines[0]
    assert abs(peak - 5.0) < 1e-3, "the start is the largest pitch: 5 deg, converted to rad by fmpy"

    assert png.is_file() and png.stat().st_size > 0
    assert_png(png.read_bytes(), str(png))

    result = np.genfromtxt(csv, delimiter=",", names=True)
    assert {"time", "theta", "x", "T"} <= set(result.dtype.names)
    assert len(result) == 2001 and result["time"][-1] == 2.0
    assert result["time"][1000] == 1.0, "times are k h, not accumulated"
    assert abs(result["theta"][0] - np.deg2rad(5.0)) < 1e-15
    assert abs(result["theta"][-1]) < np.deg2rad(1.0)


def test_script_reports_a_start_the_plant_refuses(tmp_path):
    run = run_script(tmp_path, "--theta0-deg", "90", "--stop", "0.1", "--out", str(tmp_path / "x.png"))
    assert run.returncode != 0
    assert "theta0" in run.stdout + run.stderr, "the plant's reason is shown"
    assert "Traceback" not in run.stderr
    assert not (tmp_path / "x.png").exists()


def test_notebook_is_stored_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and any(c.cell_type == "markdown" for c in nb.cells)
    dirty = [i for i, c in enumerate(code) if c.outputs or c.execution_count is not None]
    assert not dirty, f"code cells {dirty} have outputs: clear them before committing"


def test_notebook_runs_top_to_bottom(tmp_path, monkeypatch):
    fmu("TwrPlant"), fmu("TwrLfbc")
    # The kernel inherits this environment; absolute paths, as its working dir is tmp_path.
    monkeypatch.setenv("TWR_ROOT", str(ROOT))
    monkeypatch.setenv("TWR_FMU_DIR", str(FMU_DIR.resolve()))
    monkeypatch.setenv("TWR_BIN", str(twr_binary().resolve()))
    monkeypatch.setenv("TWR_EXAMPLES_OUT", str(tmp_path / "out"))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    # One more cell: the kernel is the ipykernel of this very interpreter (jupyter_client
    # runs the kernelspec's `python` as sys.executable), not one installed elsewhere.
    nb.cells.append(nbformat.v4.new_code_cell("import sys; print('kernel prefix:', sys.prefix)"))
    client = NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError, with the traceback, at a failing cell

    outputs = {}
    for cell in nb.cells:
        if cell.cell_type == "code":
            errors = [o for o in cell.outputs if o.output_type == "error"]
            assert not errors, f"cell failed: {cell.source[:200]}\n{errors}"
            for tag in cell.metadata.get("tags", []):
                outputs[tag] = cell.outputs
    assert set(outputs) == {"closed-loop", "region", "region-map"}

    def text(tag):
        return "".join(o.get("text", "") for o in outputs[tag] if o.output_type == "stream")

    def images(tag):
        return [base64.b64decode(o.data["image/png"]) for o in outputs[tag] if "image/png" in o.get("data", {})]

    assert "balanced: yes" in text("closed-loop")
    for tag in ("closed-loop", "region-map"):
        assert len(images(tag)) == 1, f"cell {tag}: expected one figure"
        assert_png(images(tag)[0], f"the figure of cell {tag}")

    share = re.search(r"converged share: (\S+) \((\d+) of (\d+) points", text("region"))
    assert share, f"no converged share printed:\n{text('region')}"
    assert 0.0 < float(share[1]) < 1.0, "the grid has converged and unconverged points"
    assert int(share[3]) == 64, "an 8 x 8 grid"
    assert (tmp_path / "out" / "region" / "region.csv").is_file()

    prefix = "".join(o.get("text", "") for o in nb.cells[-1].outputs).strip()
    assert prefix == f"kernel prefix: {sys.prefix}"


@pytest.mark.parametrize("script", sorted(STUDIES))
def test_study_script_at_small_size(tmp_path, script):
    """The study at --size small on 2 worker processes: exit 0, a PNG, a netCDF file of the
    expected dims with every point computed, and a converged share strictly between 0 and 1."""
    pytest.importorskip("distributed")
    xr = pytest.importorskip("xarray")
    nc_name, png_name, dims, patterns = STUDIES[script]
    out = tmp_path / "out"
    command = [sys.executable, str(EXAMPLES / script), "--size", "small", "--workers", "2",
               "--out", str(out)]
    run = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, f"{script} failed:\n{run.stdout}{run.stderr}"
    for pattern in patterns:
        match = re.search(pattern, run.stdout, re.MULTILINE)
        assert match, f"no line {pattern!r} in:\n{run.stdout}"
        assert 0.0 < float(match[1]) < 1.0, match[0]
    assert "runs/s" in run.stdout

    assert_png((out / png_name).read_bytes(), png_name)
    with xr.open_dataset(out / nc_name) as ds:
        assert dict(ds["verdict"].sizes) == dims
        verdict = ds["verdict"].values
        assert np.issubdtype(verdict.dtype, np.integer)
        assert (verdict != 255).all(), "points not computed (NOT_COMPUTED = 255)"
        meanings = ds["verdict"].attrs["flag_meanings"].split()
        assert verdict.min() >= 0 and verdict.max() < len(meanings)
        assert ds["t_end"].sizes == ds["verdict"].sizes and np.isfinite(ds["t_end"].values).all()
        if "robot" in dims:
            share = ds["share"]
            assert dict(share.sizes) == {"theta0_deg": 5, "theta_dot0": 5}
            ok = np.isin(verdict, [meanings.index("converged"), meanings.index("certified")])
            assert np.allclose(share.values, ok.mean(axis=ds["verdict"].dims.index("robot")))
            assert {"M", "I_p", "l"} <= set(ds.coords)
