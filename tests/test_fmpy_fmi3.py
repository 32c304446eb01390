"""The FMI 3.0 archives (<out>/fmi3/<id>.fmu: the same binary as the 2.0 archive, which
exports both the fmi2* and the fmi3* functions) through fmpy, against their 2.0 twins.

What is checked, and why:
- fmpy's static validation finds no problem, and the archive is a 3.0 one with its binary
  under the 3.0 platform tuple (binaries/x86_64-linux);
- `simulate_fmu` (Co-Simulation; the plant also as Model Exchange, CVode and Euler) gives
  bit-identical results through both interfaces: the 3.0 layer is a thin C layer over the
  same instance, so any difference at all (not merely a large one) is a bug of that layer;
- closed loops plant + controller (tests/cosim_fmpy.py, which picks FMU2Slave or FMU3Slave
  by the archive's fmiVersion), all 2.0, mixed and all 3.0, give bit-identical rows;
- FMU states through FMU3Slave continue the same trajectory, and the serialized bytes are
  those of the 2.0 interface, readable by either;
- what the 3.0 layer refuses (a foreign instantiationToken, eventModeUsed: hasEventMode is
  false, a type no variable has) fails with a logged reason, and `time` reads the time.

See twr_support.py for where the FMUs and twr come from (`twr pack` writes both versions).
"""

import math
import shutil
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu, supported_platforms
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from cosim_fmpy import Component, cosimulate, real_inputs
from twr_support import CONTROLLER_IDS, FMU_IDS, fmu, fmu3

PLANT = "TwrPlant"
CONTROLLERS = CONTROLLER_IDS
STATES = ["x", "x_dot", "theta", "theta_dot", "phi"]
FMI3_ERROR = 3


# ------------------------------------------------------------------ helpers

def both(name):
    """(2.0 archive, 3.0 archive) of FMU `name`, as strings for fmpy."""
    return str(fmu(name)), str(fmu3(name))


def enumeration_value(path, variable, item):
    md = read_model_description(str(path))
    declared = next(v for v in md.modelVariables if v.name == variable).declaredType
    return int(next(i.value for i in declared.items if i.name == item))


def inputs_at(n, t):
    """The test signal of the i-th Real input at t: small sines, distinct per input."""
    return [0.05 * math.sin((i + 2.0) * t + i) for i in range(n)]


def input_signals(path, stop, interval):
    """`inputs_at` on the output grid as fmpy's structured input array (every input of
    our FMUs is a Float64); None for an FMU without inputs."""
    names = [v.name for v in read_model_description(str(path)).modelVariables if v.causality == "input"]
    if not names:
        return None
    times = np.arange(round(stop / interval) + 1) * interval
    rows = [(t, *inputs_at(len(names), t)) for t in times]
    return np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in names])


def largest_differences(three, two, rows=None):
    """Max |3.0 - 2.0| per column over the first `rows` rows (all by default)."""
    assert three.dtype.names == two.dtype.names, "different columns"
    rows = len(two) if rows is None else rows
    column = lambda result, name: np.asarray(result[name][:rows], np.float64)
    return {name: float(np.max(np.abs(column(three, name) - column(two, name)))) for name in two.dtype.names}


def assert_bit_identical(three, two, *, except_last_time=False):
    """Same rows, every column equal bit for bit (time: but the last row, if asked)."""
    assert len(three) == len(two), f"{len(three)} rows through 3.0, {len(two)} through 2.0"
    worst = {k: d for k, d in largest_differences(three, two).items() if d != 0.0 and k != "time"}
    time_rows = len(two) - 1 if except_last_time else len(two)
    worst.update({k: d for k, d in largest_differences(three, two, time_rows).items() if k == "time" and d != 0.0})
    assert not worst, f"3.0 and 2.0 differ (column: max |delta|): {worst}"
    print(f"{len(two)} rows, max |delta| over every column: 0.0")


class Log:
    """An fmi3LogMessageCallback collecting (status, category, message)."""

    def __init__(self):
        self.messages = []

    def __call__(self, _environment, status, category, message):
        self.messages.append((status, (category or b"").decode(), (message or b"").decode()))

    def text(self):
        return "\n".join(m for _, _, m in self.messages)


def started(path, start_values=None, stop=1.0, log=None):
    """A Component (cosim_fmpy: FMU2Slave or FMU3Slave by fmiVersion) instantiated with
    `start_values` (name -> text) and initialized for [0, stop]. Close it."""
    c = Component("fmu", str(path))
    if c.fmi3:
        c.fmu.instantiate(logMessage=log)
    else:
        c.fmu.instantiate()
    c.setup_experiment(0.0, stop)
    for name, text in (start_values or {}).items():
        c.set_start_value(name, text)
    c.enter_initialization_mode()
    c.fmu.exitInitializationMode()
    return c


def drive(c, first, last, h):
    """Steps k = first..last-1 with t_k = k h: inputs `inputs_at(t_k)`, doStep(t_k, h),
    outputs. Rows [t_k + h, outputs...] as an array."""
    vrs = real_inputs(c, [v.name for v in c.inputs])
    rows = []
    for k in range(first, last):
        t = k * h
        if vrs:
            c.set_reals(vrs, inputs_at(len(vrs), t))
        c.do_step(t, h)
        rows.append([t + h, *c.read_outputs()])
    return np.array(rows)


def time_vr(path):
    md = read_model_description(str(path))
    return next(v.valueReference for v in md.modelVariables if v.causality == "independent")


# ------------------------------------------------------------------ 1. static

@pytest.mark.parametrize("name", FMU_IDS)
def test_validate_fmu_finds_no_problem(name):
    path = fmu3(name)
    problems = validate_fmu(str(path))
    assert problems == [], "fmpy's validate_fmu:\n" + "\n".join(problems)
    md = read_model_description(str(path))
    two = read_model_description(str(fmu(name)))
    assert md.fmiVersion == "3.0" and two.fmiVersion == "2.0"
    assert md.coSimulation.modelIdentifier == name
    assert (md.modelExchange is None) == (two.modelExchange is None)
    # The 3.0 platform tuple. fmpy reports it by its 2.0 name: supported_platforms maps
    # binaries/x86_64-linux/*.so (and binaries/linux64) to 'linux64'.
    assert fmpy.platform_tuple == "x86_64-linux"
    assert supported_platforms(str(path)) == ["linux64"]
    binaries = [n for n in zipfile.ZipFile(path).namelist() if n.startswith("binaries/")]
    assert binaries == [f"binaries/x86_64-linux/{name}.so"]


# ------------------------------------------------------------------ 2. simulate_fmu, CS

@pytest.mark.parametrize("name", CONTROLLERS)
def test_controller_co_simulation_equals_the_fmi2_twin(name):
    two_path, three_path = both(name)
    signals = input_signals(three_path, 1.0, 0.01)
    runs = [simulate_fmu(p, stop_time=1.0, output_interval=0.01, input=signals) for p in (two_path, three_path)]
    two, three = runs
    assert_bit_identical(three, two)
    assert np.ptp(two["T"]) > 0.0, "the inputs move the torque"


def test_plant_on_the_bump_with_a_torque_input_equals_the_fmi2_twin():
    """Leaning 1 deg, rolling onto the bump (an enumeration start value: fmpy writes it
    with fmi3SetInt64), a torque input, no stop at a fall."""
    two_path, three_path = both(PLANT)
    start_values = {
        "theta0": math.radians(1.0), "x0": 0.8, "x_dot0": 0.5, "stop_on_fall": False,
        "terrain": enumeration_value(three_path, "terrain", "bump"),
    }
    assert start_values["terrain"] == enumeration_value(two_path, "terrain", "bump")
    signals = input_signals(three_path, 1.0, 0.01)
    two, three = (simulate_fmu(p, stop_time=1.0, output_interval=0.01, start_values=start_values, input=signals)
                  for p in (two_path, three_path))
    assert_bit_identical(three, two)
    assert two["time"][-1] == 1.0
    assert np.ptp(two["z"]) > 0.01, "the run reaches the bump"


def test_plant_fall_equals_the_fmi2_twin():
    """Leaning 3 deg with the default stop_on_fall (true): the run ends at the fall inside
    a step. The values agree row by row, the last row too (both the state at the fall).
    The last time differs by how fmpy records it: for 2.0 (fmi2Discard) it records
    fmi2LastSuccessfulTime, the fall; for 3.0 (fmi3OK, terminateSimulation) it records the
    communication point the step was asked to reach, ignoring lastSuccessfulTime."""
    two_path, three_path = both(PLANT)
    md = {v.name: v for v in read_model_description(three_path).modelVariables}
    assert md["stop_on_fall"].start in ("true", True)
    start_values = {"theta0": math.radians(3.0)}
    two, three = (simulate_fmu(p, stop_time=1.5, output_interval=0.01, start_values=start_values)
                  for p in (two_path, three_path))
    assert_bit_identical(three, two, except_last_time=True)
    assert two["fallen"][-1] and three["fallen"][-1]
    fall = two["time"][-1]
    assert two["time"][-2] < fall < three["time"][-1] < 1.5
    assert three["time"][-1] == (len(three) - 1) * 0.01, "3.0: the next communication point"
    print(f"fall at t = {fall!r} s; fmpy's last 3.0 row at t = {three['time'][-1]!r} s")


def test_fmi3_do_step_reports_the_fall_as_last_successful_time():
    """The same fall through FMU3Slave directly: the step containing it returns
    terminateSimulation with lastSuccessfulTime the 2.0 fall time, and `time` reads it.
    The steps are fmpy's: from t_k = k h to t_{k+1}, of size t_{k+1} - t_k (not always h
    to the last bit, and the fall time shows it: ~1e-15 s apart with a constant h)."""
    two_path, three_path = both(PLANT)
    two = simulate_fmu(two_path, stop_time=1.5, output_interval=0.01, start_values={"theta0": math.radians(3.0)})
    fall = two["time"][-1]
    c = started(three_path, {"theta0": repr(math.radians(3.0))}, stop=1.5)
    try:
        vr = time_vr(three_path)
        for k in range(150):
            t, t_next = k * 0.01, (k + 1) * 0.01
            event, terminate, early, last = c.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=t_next - t)
            assert not event and not early
            if terminate:
                break
        assert terminate, "no fall within 1.5 s"
        assert t < last < t_next
        assert last == fall
        assert c.fmu.getFloat64([vr]) == [fall]
        assert c.fmu.getBoolean([c.variables["fallen"].valueReference]) == [True]
    finally:
        c.close()


# ------------------------------------------------------------------ 3. Model Exchange

ME_CASES = {
    # CVode with event location: the fall ends the run at the event (terminateSimulation).
    "cvode-fall": dict(solver="CVode", stop_time=1.5, output_interval=0.01, relative_tolerance=1e-8,
                       start_values={"theta0": math.radians(3.0)}),
    # Fixed-step Euler on the bump, no stop at a fall.
    "euler-bump": dict(solver="Euler", step_size=1e-3, stop_time=1.0, output_interval=0.01,
                       start_values={"theta0": math.radians(1.0), "x0": 0.8, "x_dot0": 0.5, "stop_on_fall": False}),
}


@pytest.mark.parametrize("case", ME_CASES)
def test_plant_model_exchange_equals_the_fmi2_twin(case):
    two_path, three_path = both(PLANT)
    args = dict(ME_CASES[case], fmi_type="ModelExchange", output=STATES + ["alpha", "z"])
    if case == "euler-bump":
        args["start_values"] = dict(args["start_values"], terrain=enumeration_value(three_path, "terrain", "bump"))
    two, three = (simulate_fmu(p, **args) for p in (two_path, three_path))
    # Model Exchange: fmpy records the event time for both versions; times equal too.
    assert_bit_identical(three, two)
    if case == "cvode-fall":
        # Ended at the event: the body on the ground, |theta + alpha| = pi/2.
        assert two["time"][-1] < 1.5
        assert abs(abs(two["theta"][-1] + two["alpha"][-1]) - math.pi / 2) < 1e-6
    else:
        assert two["time"][-1] == 1.0 and np.ptp(two["z"]) > 0.01


# ------------------------------------------------------------------ 4. closed loops

LOOP = dict(start_values={"plant.theta0": repr(math.radians(5.0))}, stop=2.0, step=2e-3)
_loops = {}


def loop(controller, plant_version, controller_version):
    """The rows of cosim_fmpy's loop (cached: the all-2.0 reference serves three tests)."""
    key = (controller, plant_version, controller_version)
    if key not in _loops:
        pick = lambda name, version: str(fmu3(name) if version == 3 else fmu(name))
        header, rows = cosimulate(pick(PLANT, plant_version), pick(controller, controller_version), **LOOP)
        _loops[key] = (header, np.array(rows))
    return _loops[key]


@pytest.mark.parametrize("versions", [(3, 2), (2, 3), (3, 3)], ids=["plant3-controller2", "plant2-controller3", "all3"])
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_closed_loop_equals_the_all_fmi2_loop(controller, versions):
    header2, two = loop(controller, 2, 2)
    header, three = loop(controller, *versions)
    assert header == header2
    assert three.shape == two.shape == (round(LOOP["stop"] / LOOP["step"]) + 1, len(header))
    delta = np.max(np.abs(three - two), axis=0)
    assert not np.any(delta), f"differ from the all-2.0 loop: {dict((h, d) for h, d in zip(header, delta) if d)}"
    print(f"{controller} {versions}: {len(two)} rows, max |delta| {float(np.max(delta))}")
    # Not a trivial trajectory: the controller acts and keeps the robot up.
    column = {h: i for i, h in enumerate(header)}
    assert np.max(np.abs(two[:, column["controller.T"]])) > 0.1
    assert not np.any(two[:, column["plant.fallen"]])


# ------------------------------------------------------------------ 5. FMU state

# The plant leaning 1 deg, no stop at a fall; 100 steps of 10 ms, the state taken after 50.
STATE_START = {PLANT: {"theta0": repr(math.radians(1.0)), "stop_on_fall": "false"}}
H, TAKEN, STEPS = 0.01, 50, 100


@pytest.mark.parametrize("name", FMU_IDS)
def test_fmu_state_continues_the_same_trajectory(name):
    two_path, three_path = both(name)
    start = STATE_START.get(name, {})
    a = started(three_path, start)
    b = started(three_path, start)
    two = started(two_path, start)
    try:
        assert a.fmi3 and not two.fmi3
        drive(a, 0, TAKEN, H)
        state = a.fmu.getFMUState()
        serialized3 = a.fmu.serializeFMUState(state)
        reference = drive(a, TAKEN, STEPS, H)
        # Back to the state in the same instance: the same continuation.
        a.fmu.setFMUState(state)
        again = drive(a, TAKEN, STEPS, H)
        assert np.array_equal(again, reference), float(np.max(np.abs(again - reference)))
        a.fmu.freeFMUState(state)

        # The bytes in another (initialized, not stepped) 3.0 instance.
        restored = b.fmu.deserializeFMUState(serialized3)
        b.fmu.setFMUState(restored)
        b.fmu.freeFMUState(restored)
        from_bytes = drive(b, TAKEN, STEPS, H)
        assert np.array_equal(from_bytes, reference), float(np.max(np.abs(from_bytes - reference)))

        # The 2.0 interface: the same run to the same state gives the same bytes, and they
        # continue the same trajectory in a 3.0 instance (and the 3.0 bytes in 2.0).
        drive(two, 0, TAKEN, H)
        state2 = two.fmu.getFMUState()
        serialized2 = two.fmu.serializeFMUState(state2)
        two.fmu.freeFMUState(state2)
        assert serialized2 == serialized3, "the FMU-state bytes differ between 2.0 and 3.0"
        restored = b.fmu.deserializeFMUState(serialized2)
        b.fmu.setFMUState(restored)
        b.fmu.freeFMUState(restored)
        assert np.array_equal(drive(b, TAKEN, STEPS, H), reference)
        restored = two.fmu.deserializeFMUState(serialized3)
        two.fmu.setFMUState(restored)
        two.fmu.freeFMUState(restored)
        assert np.array_equal(drive(two, TAKEN, STEPS, H), reference)
        print(f"{name}: {len(serialized3)} bytes; continuation of {len(reference)} rows max |delta| 0.0")
    finally:
        for c in (a, b, two):
            c.close()


# ------------------------------------------------------------------ 6. refusals, time

def refused_instantiation(name, **instantiate_args):
    """Instantiates the 3.0 FMU (fmu.guid = the token to pass, if given); returns the
    logged messages. The instantiation must fail."""
    token = instantiate_args.pop("token", None)
    c = Component("fmu", str(fmu3(name)))
    log = Log()
    try:
        if token is not None:
            c.fmu.guid = token
        with pytest.raises(Exception, match="Failed to instantiate"):
            c.fmu.instantiate(logMessage=log, **instantiate_args)
    finally:
        c.fmu.freeLibrary()
        shutil.rmtree(c.unzipdir, ignore_errors=True)
    assert log.messages, "refused without a logged reason"
    assert all(status == FMI3_ERROR for status, _, _ in log.messages), log.messages
    return log.text()


@pytest.mark.parametrize("name", FMU_IDS)
def test_a_foreign_instantiation_token_is_refused(name):
    md2 = read_model_description(str(fmu(name)))
    md3 = read_model_description(str(fmu3(name)))
    # The 2.0 guid (the likeliest mix-up) and a token of no build.
    for token in (md2.guid, "{00000000-0000-0000-0000-000000000000}"):
        assert token != md3.instantiationToken
        text = refused_instantiation(name, token=token)
        assert "instantiationToken" in text and token in text, text


@pytest.mark.parametrize("name", FMU_IDS)
def test_event_mode_is_refused(name):
    text = refused_instantiation(name, eventModeUsed=True)
    assert "eventModeUsed" in text and "hasEventMode" in text, text


@pytest.mark.parametrize("name", FMU_IDS)
def test_a_type_no_variable_has_is_an_error_naming_the_variable(name):
    path = fmu3(name)
    log = Log()
    c = started(path, log=log)
    try:
        output = c.outputs[0]
        assert output.type == "Float64"
        with pytest.raises(FMICallException) as raised:
            c.fmu.getFloat32([output.valueReference])
        assert raised.value.status == FMI3_ERROR
        text = log.text()
        assert "fmi3GetFloat32" in text and output.name in text, text
        # The instance is still usable: the right type reads the variable.
        c.fmu.getFloat64([output.valueReference])
    finally:
        c.close()


@pytest.mark.parametrize("name", FMU_IDS)
def test_time_reads_the_time(name):
    path = fmu3(name)
    vr = time_vr(path)
    assert vr == len(read_model_description(str(fmu(name))).modelVariables), "time follows the 2.0 variables"
    c = started(path, STATE_START.get(name))
    try:
        assert c.fmu.getFloat64([vr]) == [0.0]
        for k in range(7):
            t = k * 0.01
            c.do_step(t, 0.01)
            assert c.fmu.getFloat64([vr]) == [t + 0.01], k
    finally:
        c.close()
