"""`twr verify` on FMUs not written in Rust: a damped, torque-driven pendulum in C
(tests/verify_c/pendulum.c), compiled here with gcc against the standard's headers (the
copies fmpy ships) twice, as TwrVerifyPendulumRk4 (classical Runge-Kutta 4) and
TwrVerifyPendulumEuler (explicit Euler, which gains energy).

- fmpy validates and simulates both: RK4 keeps the energy to ~1e-13, Euler drifts ~1e-2;
  fmpy drives the FMU state, its serialization and the refusals (guid, NaN, sequence).
- `twr simulate` loads and runs both.
- `twr verify --laws tests/verify_c/pendulum.toml`: RK4 passes every law; Euler fails
  energy-conserved and energy-balance, each with a shrunk case, and passes every generic
  law; the JUnit file counts the failures.
"""

import math
import re
import shutil
import string
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from twr_support import ROOT, twr_binary

SOURCE = ROOT / "tests" / "verify_c"
LAWS = SOURCE / "pendulum.toml"
HEADERS = Path(fmpy.__file__).parent / "c-code"

# modelIdentifier -> (INTEGRATOR, guid, the integrator's name in the description).
FMUS = {
    "TwrVerifyPendulumRk4": ("RK4", "{d581bb9d-e3b9-4eeb-94ef-baa09f68ac08}", "classical Runge-Kutta 4"),
    "TwrVerifyPendulumEuler": ("EULER", "{386ae2af-a717-4304-b3f6-93b1afb39ea8}", "explicit Euler"),
}

GENERIC_LAWS = [
    "determinism", "reset", "fmu-state", "serialized-state", "step-convergence",
    "variable-steps", "outputs-in-bounds", "dependencies", "initial-unknowns",
]
FILE_LAWS = ["energy-conserved", "energy-balance", "rest-hanging-down", "mirror", "energy-nonnegative"]
EULER_FAILS = {"energy-conserved", "energy-balance"}


def build(identifier: str, out: Path) -> Path:
    """Compiles pendulum.c for `identifier` and zips it with its modelDescription.xml."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("no gcc: tools/test installs it")
    integrator, guid, name = FMUS[identifier]
    library = out / f"{identifier}.so"
    command = [gcc, "-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Werror", f"-I{HEADERS}",
               f"-DINTEGRATOR={integrator}", f'-DMODEL_GUID="{guid}"',
               "-o", str(library), str(SOURCE / "pendulum.c"), "-lm"]
    compiled = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert compiled.returncode == 0, f"{' '.join(command)} failed:\n{compiled.stdout}{compiled.stderr}"
    template = string.Template((SOURCE / "modelDescription.xml.in").read_text())
    xml = template.substitute(model_identifier=identifier, guid=guid, integrator=name)
    archive = out / f"{identifier}.fmu"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml)
        z.write(library, f"binaries/linux64/{identifier}.so")
    return archive


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("verify_c")
    return {identifier: build(identifier, out) for identifier in FMUS}


# ------------------------------------------------------------------ fmpy

@pytest.mark.parametrize("identifier", FMUS)
def test_fmpy_finds_no_problem(fmus, identifier):
    assert validate_fmu(str(fmus[identifier])) == []
    md = read_model_description(str(fmus[identifier]))
    assert md.guid == FMUS[identifier][1]
    assert md.coSimulation.modelIdentifier == identifier


def energy_drift(fmu: Path, **start) -> float:
    """max |E(t) - E(0)| / E(0) of the default experiment (2 s, h = 0.01 s, 10 substeps)."""
    result = simulate_fmu(str(fmu), start_values=start, output=["theta", "omega", "E", "P"])
    E = result["E"]
    return float(np.max(np.abs(E - E[0])) / E[0])


def test_fmpy_energy_drift_is_tiny_with_rk4_and_visible_with_euler(fmus):
    rk4 = energy_drift(fmus["TwrVerifyPendulumRk4"])
    euler = energy_drift(fmus["TwrVerifyPendulumEuler"])
    print(f"energy drift over 2 s from theta0 = 0.5 rad: RK4 {rk4:.3e}, Euler {euler:.3e}")
    assert rk4 < 1e-10
    # Forward Euler multiplies the linearized energy by 1 + (g/L) hs^2 per substep:
    # 2000 substeps of 1 ms gain ~2 %.
    assert 5e-3 < euler < 5e-2
    # Ten times the substeps, a tenth of Euler's drift (first order).
    finer = energy_drift(fmus["TwrVerifyPendulumEuler"], n_sub=100)
    assert 0.08 < finer / euler < 0.12


def test_fmpy_damping_dissipates_and_the_pendulum_settles(fmus):
    for identifier, fmu in fmus.items():
        result = simulate_fmu(str(fmu), start_values={"d": 2.0}, stop_time=5.0, output=["theta", "E"])
        assert abs(result["theta"][-1]) < 0.01, identifier
        rises = int(np.sum(np.diff(result["E"]) > 0))
        if identifier.endswith("Rk4"):
            assert rises == 0  # dE/dt = -d m L^2 omega^2 <= 0
        else:
            assert rises > 0  # Euler's gain beats the damping while omega is small


class Fmu:
    """One instance through fmpy's FMU2Slave, with the messages of its logger."""

    def __init__(self, fmu: Path, directory: Path, guid=None, name="pendulum"):
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        fmpy.extract(str(fmu), str(directory))
        self.messages = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.slave = FMU2Slave(guid=guid or self.md.guid, unzipDirectory=str(directory),
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)

    def _log(self, environment, instance, status, category, message):
        # The FMU doubles a '%' of its text (the message is a printf format).
        self.messages.append((status, category.decode(), message.decode().replace("%%", "%")))

    def start(self, **values):
        self.slave.instantiate(callbacks=self.callbacks)
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.set(**values)
        self.slave.exitInitializationMode()

    def set(self, **values):
        for name, value in values.items():
            if name == "n_sub":
                self.slave.setInteger([self.vr[name]], [value])
            else:
                self.slave.setReal([self.vr[name]], [value])

    def get(self, *names):
        return self.slave.getReal([self.vr[n] for n in names])

    def refused(self, call, *words):
        """`call` raises an fmi2Error and logs a message with `words`."""
        self.messages.clear()
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == 3, e.value
        text = " ".join(m for _, _, m in self.messages)
        assert self.messages and all(s == 3 and c == "logStatusError" for s, c, _ in self.messages), self.messages
        for w in words:
            assert w in text, f"{w!r} not in {text!r}"


def test_fmpy_drives_the_fmu_state_and_its_serialization(fmus, tmp_path):
    f = Fmu(fmus["TwrVerifyPendulumRk4"], tmp_path)
    f.start(theta0=1.0, d=0.1)
    s = f.slave
    h = 0.01
    for k in range(20):
        f.set(tau=0.3 * math.sin(k))
        s.doStep(k * h, h)
    state = s.getFMUstate()
    data = s.serializeFMUstate(state)
    assert len(data) == 148  # magic 8, guid 40, size 4, two int32, ten doubles, hash 8

    def run(start):
        out = []
        for k in range(start, start + 30):
            f.set(tau=0.3 * math.cos(k))
            s.doStep(k * h, h)
            out.append(f.get("theta", "omega", "E", "P"))
        return out

    first = run(20)
    s.setFMUstate(state)
    assert run(20) == first
    s.setFMUstate(s.deSerializeFMUstate(data))
    assert run(20) == first
    # Bytes of the wrong size, not ours or corrupted are refused.
    f.refused(lambda: s.deSerializeFMUstate(data[:-1]), "bytes")
    f.refused(lambda: s.deSerializeFMUstate(b"x" * len(data)), "magic")
    flipped = bytearray(data)
    flipped[60] ^= 1  # the last bit of the time
    f.refused(lambda: s.deSerializeFMUstate(bytes(flipped)), "checksum")
    s.freeFMUstate(state)
    s.terminate()
    s.freeInstance()


def test_fmpy_sees_the_refusals(fmus, tmp_path):
    identifier = "TwrVerifyPendulumEuler"
    wrong = Fmu(fmus[identifier], tmp_path / "wrong", guid=FMUS["TwrVerifyPendulumRk4"][1])
    with pytest.raises(Exception, match="Failed to instantiate"):
        wrong.slave.instantiate(callbacks=wrong.callbacks)
    assert any("guid" in m for _, _, m in wrong.messages), wrong.messages
    wrong.slave.freeLibrary()

    f = Fmu(fmus[identifier], tmp_path / "ok")
    s = f.slave
    s.instantiate(callbacks=f.callbacks)
    f.refused(lambda: s.doStep(0.0, 0.01), "fmi2DoStep", "not allowed in state Instantiated")
    f.refused(lambda: f.set(tau=float("nan")), "tau", "not finite")
    f.refused(lambda: f.set(m=0.0), "m = 0 is outside [0.01, 100]")
    f.refused(lambda: f.set(n_sub=0), "n_sub = 0 is outside [1, 1000]")
    f.refused(lambda: s.setReal([f.vr["E"]], [1.0]), "E is an output")
    f.refused(lambda: s.getReal([99]), "not allowed in state Instantiated")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    f.set(theta0=0.25, omega0=-1.0)
    # Outputs are readable in initialization mode: the start values.
    assert f.get("theta", "omega") == [0.25, -1.0]
    s.exitInitializationMode()
    f.refused(lambda: s.getReal([99]), "value reference 99 is not a Real")
    f.refused(lambda: f.set(theta0=0.1), "theta0 is a fixed parameter")
    f.refused(lambda: s.doStep(0.5, 0.01), "does not continue")
    f.refused(lambda: s.doStep(0.0, 0.0), "not positive")
    f.refused(lambda: s.fmi2GetDirectionalDerivative(s.component, None, 0, None, 0, None, None),
              "providesDirectionalDerivative")
    s.doStep(0.0, 0.01)
    # fmi2Reset: the start values again.
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    assert f.get("theta", "omega", "m", "theta0") == [0.5, 0.0, 1.0, 0.5]
    s.exitInitializationMode()
    s.terminate()
    s.freeInstance()


# ------------------------------------------------------------------ twr simulate

@pytest.mark.parametrize("identifier", FMUS)
def test_twr_simulate_runs_the_c_fmus(fmus, identifier, tmp_path):
    out = tmp_path / "r.csv"
    command = [str(twr_binary()), "simulate", str(fmus[identifier]), "--set", "tau=0.2", "--out", str(out)]
    run = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, f"{' '.join(command)} failed:\n{run.stdout}{run.stderr}"
    ours = read_csv(str(out))
    theirs = simulate_fmu(str(fmus[identifier]), start_values={"tau": 0.2})
    assert len(ours) == len(theirs) == 201
    for name in ("theta", "omega", "E", "P"):
        assert np.array_equal(ours[name], theirs[name]), name


# ------------------------------------------------------------------ twr verify

LINE = re.compile(r"^(PASS|FAIL|SKIP)\s+(\S+)\s*(.*)$")


def verify(fmu: Path, junit: Path):
    """Runs twr verify with the law file; returns the run, its text, {law: (verdict,
    detail)} and {law: the indented lines after its verdict}."""
    command = [str(twr_binary()), "verify", str(fmu), "--laws", str(LAWS), "--cases", "8", "--seed", "1",
               "--junit", str(junit)]
    run = subprocess.run(command, capture_output=True, text=True, timeout=120)
    print(run.stdout)
    verdicts, blocks, current = {}, {}, None
    for line in run.stdout.splitlines():
        m = LINE.match(line.strip())
        if m:
            current = m.group(2)
            verdicts[current] = (m.group(1), m.group(3))
            blocks[current] = []
        elif current and line.startswith("    "):
            blocks[current].append(line.strip())
    return run, run.stdout + run.stderr, verdicts, blocks


def observed_order(verdicts) -> float:
    detail = verdicts["step-convergence"][1]
    m = re.search(r"order ([0-9.]+)", detail)
    assert m, f"no observed order in: {detail!r}"
    return float(m.group(1))


def junit_failures(junit: Path) -> set:
    """The laws that fail in the JUnit file, checked against its counts."""
    root = ET.parse(junit).getroot()
    cases = list(root.iter("testcase"))
    names = {c.get("name") for c in cases}
    missing = [law for law in GENERIC_LAWS + FILE_LAWS + ["directional-derivatives"] if law not in names]
    assert not missing, f"{missing} not in {sorted(names)}"
    failed = {c.get("name") for c in cases if c.find("failure") is not None or c.find("error") is not None}
    suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
    assert sum(int(s.get("failures", 0)) + int(s.get("errors", 0)) for s in suites) == len(failed)
    assert sum(int(s.get("tests", 0)) for s in suites) == len(cases)
    return failed


def test_twr_verify_passes_the_rk4_pendulum(fmus, tmp_path):
    junit = tmp_path / "out.xml"
    run, text, verdicts, _ = verify(fmus["TwrVerifyPendulumRk4"], junit)
    assert run.returncode == 0, text
    for law in GENERIC_LAWS + FILE_LAWS:
        assert verdicts.get(law, ("missing",))[0] == "PASS", f"{law}: {verdicts.get(law)}\n{text}"
    assert verdicts["directional-derivatives"][0] == "SKIP", text
    assert 3.7 <= observed_order(verdicts) <= 4.3, verdicts["step-convergence"]
    assert junit_failures(junit) == set()


def test_twr_verify_catches_the_euler_pendulum(fmus, tmp_path):
    junit = tmp_path / "out.xml"
    run, text, verdicts, blocks = verify(fmus["TwrVerifyPendulumEuler"], junit)
    assert run.returncode == 1, text
    assert "twr: error" not in text, text
    for law in GENERIC_LAWS + FILE_LAWS:
        expected = "FAIL" if law in EULER_FAILS else "PASS"
        assert verdicts.get(law, ("missing",))[0] == expected, f"{law}: {verdicts.get(law)}\n{text}"
    assert verdicts["directional-derivatives"][0] == "SKIP", text
    for law in EULER_FAILS:
        block = "\n".join(blocks[law])
        for word in ("shrunk case", "parameters:", "inputs:", "horizon:", "residual", "reproduce: twr verify"):
            assert word in block, f"{word!r} not in the block of {law}:\n{block}"
        assert "--seed 1" in block, block
    assert 0.9 <= observed_order(verdicts) <= 1.1, verdicts["step-convergence"]
    assert junit_failures(junit) == EULER_FAILS
