"""The export layers are general: VanDerPol (fmu/examples/van-der-pol), the Van der Pol
oscillator written from its equations with twr-fmi-core, twr-fmi2 and twr-fmi3 alone, is
built here, packed with `twr pack --library` as FMI 2.0 and 3.0 (Co-Simulation and Model
Exchange), and checked by tools that did not write it:

- fmpy's validation and fmu-manipulation-toolbox's checker (`fmutool -check`) accept both
  archives;
- `twr verify` holds every generic law on both (Co-Simulation and Model Exchange);
- fmpy simulates both standards under both interfaces (its CVode for Model Exchange), and
  each trajectory matches scipy's solve_ivp of the same equations.
"""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from twr_support import ROOT, twr_binary

PACKAGE = "twr-example-van-der-pol"
LIBRARY = "libtwr_example_van_der_pol.so"
MU, X1_0, X2_0, STOP = 1.5, 2.0, 0.0, 10.0


@pytest.fixture(scope="module")
def archives(tmp_path_factory) -> dict:
    """The packed archives {"2.0": path, "3.0": path}, from a release build of the crate."""
    cargo = shutil.which("cargo") or str(Path.home() / ".cargo" / "bin" / "cargo")
    build = subprocess.run([cargo, "build", "--release", "-q", "-p", PACKAGE], cwd=ROOT,
                           capture_output=True, text=True, timeout=1800)
    assert build.returncode == 0, build.stderr
    library = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / LIBRARY
    out = tmp_path_factory.mktemp("example")
    pack = subprocess.run([str(twr_binary()), "pack", "--library", str(library), "-o", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert pack.returncode == 0, pack.stderr
    found = {"2.0": out / "VanDerPol.fmu", "3.0": out / "fmi3" / "VanDerPol.fmu"}
    for path in found.values():
        assert path.is_file(), pack.stdout
    return found


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_fmpy_validates_it(archives, version):
    assert validate_fmu(str(archives[version])) == []


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_fmu_manipulation_toolbox_checks_it(archives, version):
    fmutool = shutil.which("fmutool") or str(Path(os.sys.executable).parent / "fmutool")
    run = subprocess.run([fmutool, "-input", str(archives[version]), "-check"],
                         capture_output=True, text=True, timeout=120)
    text = run.stdout + run.stderr
    assert run.returncode == 0, text
    major = version.split(".")[0]
    assert f"compliant with FMI-{version}" in text, text
    assert f"No semantic error against the FMI-{major} standard" in text, text
    assert "ERROR" not in text, text


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_twr_verify_holds_every_law(archives, version):
    run = subprocess.run([str(twr_binary()), "verify", str(archives[version]), "--cases", "16"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    # Co-Simulation and Model Exchange laws, none failing or skipped.
    assert "PASS me/directional-derivatives" in run.stdout, run.stdout
    assert "0 fail, 0 do not apply" in run.stdout, run.stdout


def reference(times: np.ndarray) -> np.ndarray:
    """x1, x2 of the same equations by scipy (Radau, tight tolerances)."""
    def rhs(_t, x):
        return [x[1], MU * (1.0 - x[0] ** 2) * x[1] - x[0]]
    sol = solve_ivp(rhs, (0.0, STOP), [X1_0, X2_0], method="Radau", t_eval=times, rtol=1e-11, atol=1e-12)
    assert sol.success
    return sol.y


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("interface,tolerance", [("CoSimulation", 1e-6), ("ModelExchange", 1e-4)])
def test_fmpy_simulates_the_equations(archives, version, interface, tolerance):
    result = simulate_fmu(str(archives[version]), fmi_type=interface, stop_time=STOP, output_interval=0.01,
                          start_values={"mu": MU, "x1_0": X1_0, "x2_0": X2_0}, relative_tolerance=1e-9,
                          output=["x1", "x2"])
    x = reference(result["time"])
    error = max(np.max(np.abs(result["x1"] - x[0])), np.max(np.abs(result["x2"] - x[1])))
    assert error < tolerance, f"{interface} FMI {version}: max |error| {error:.3e}"
    # The oscillation reaches its limit cycle (amplitude about 2): the run is not trivial.
    assert np.max(np.abs(result["x1"])) > 1.9
