"""TwrPlant as Model Exchange, integrated by fmpy's CVode (BDF, event location by root
finding), against the in-process model and against the plant's own Co-Simulation, on
flat ground, an incline, the bump and a wavy path; the fall ends the run at the event in
both interfaces; `twr linearize` against the analytic linearization.

The in-process reference is `fmu/lib/model/examples/trajectory.rs` (the model's Stepper at
rtol 1e-12, no FMI in between), built once per session:
    cargo build --release -p twr-model --example trajectory
`TWR_TRAJECTORY` points at a prebuilt binary instead.

Measured here (largest state difference to the reference over runs of up to 1.5 s, open
loop, every one of them unstable and most ending in a fall): fmpy's rtol 1e-8 gives
1.9e-6 (incline) to 5.5e-5 (bump); 1e-10 gives 2.9e-8 to 5.1e-7; 1e-12 gives 4.5e-10 to
1.3e-8. The difference falls with the tolerance at every run: it is CVode's error on an
unstable body (the upright pitch grows like e^{4.2 t}), not a difference of the model. So
the agreement is required at rtol 1e-10; rtol 1e-8 suffices near upright (0.5 s from
0.01 rad: 5.2e-7).
"""

import io
import json
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from twr_support import cargo_example, fmu, twr_binary

STATES = ["x", "x_dot", "theta", "theta_dot", "phi"]
# Required: largest |ME - reference| over the states and the output grid, at rtol 1e-10.
TOLERANCE = 1e-6
# The fall instant: |t_ME - t_reference| [s].
FALL_TOLERANCE = 1e-7

# name, preset, reference terrain, FMU terrain parameters, x0, x_dot0, theta0, T [N.m]
CASES = [
    ("flat", "table-2-1", "flat", {}, 0.0, 0.0, 0.05, 0.0),
    ("incline", "chapter-4", "incline:0.1", {"slope": 0.1}, 0.0, 0.0, 0.25, 10.0),
    ("bump", "chapter-4", "bump", {}, 0.6, 1.0, 0.02, 1.0),
    ("wavy", "table-2-1", "wavy:0.05:2", {"wave_height": 0.05, "wavelength": 2.0}, 0.0, 0.5, 0.02, 0.0),
]
STOP = 1.5
STEP = 0.01


@pytest.fixture(scope="session")
def trajectory():
    return cargo_example("twr-model", "trajectory", "TWR_TRAJECTORY")


def enumeration_value(plant, variable, item):
    md = read_model_description(str(plant))
    declared = next(v for v in md.modelVariables if v.name == variable).declaredType
    return int(next(i.value for i in declared.items if i.name == item))


def start_values(plant, case):
    name, preset, _, extra, x0, x_dot0, theta0, torque = case
    return dict(
        preset=enumeration_value(plant, "preset", preset),
        terrain=enumeration_value(plant, "terrain", name),
        x0=x0, x_dot0=x_dot0, theta0=theta0, T=torque, stop_on_fall=True, **extra,
    )


def reference(binary, case, stop=STOP):
    _, preset, terrain, _, x0, x_dot0, theta0, torque = case
    numbers = [x0, x_dot0, theta0, 0.0, torque, stop, STEP, 1e-12]
    run = subprocess.run([str(binary), preset, terrain, *map(repr, numbers)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    return np.genfromtxt(io.StringIO(run.stdout), delimiter=",", names=True)


def model_exchange(plant, case, rtol, stop=STOP):
    return simulate_fmu(
        str(plant), fmi_type="ModelExchange", solver="CVode", stop_time=stop, output_interval=STEP,
        relative_tolerance=rtol, start_values=start_values(plant, case), output=STATES,
    )


def largest_difference(a, b):
    n = min(len(a), len(b))
    return max(float(np.max(np.abs(a[k][:n] - b[k][:n]))) for k in STATES)


def test_validate_finds_no_problem_with_both_interfaces():
    plant = fmu("TwrPlant")
    md = read_model_description(str(plant))
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.numberOfEventIndicators == 3
    assert [v.name for v in (d.variable for d in md.derivatives)] == [f"der_{s}" for s in STATES]
    assert validate_fmu(str(plant)) == []


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_model_exchange_equals_the_in_process_model(trajectory, case):
    plant = fmu("TwrPlant")
    ref = reference(trajectory, case)
    me = model_exchange(plant, case, 1e-10)
    assert largest_difference(me, ref) <= TOLERANCE
    # The same rows: the fall (or the stop) at the same instant.
    assert len(me) == len(ref)
    assert abs(me["time"][-1] - ref["time"][-1]) <= FALL_TOLERANCE
    # The difference is the integrator's: it shrinks with the tolerance.
    coarse = largest_difference(model_exchange(plant, case, 1e-8), ref)
    assert largest_difference(me, ref) < coarse / 5


def test_near_upright_the_default_like_tolerance_suffices(trajectory):
    """Half a second close to upright (theta <= 0.05 rad): CVode at rtol 1e-8 is within
    1e-6 of the in-process model (measured 5.2e-7); it is the falls and the fast
    divergence of the other runs that need 1e-10."""
    plant = fmu("TwrPlant")
    case = ("flat", "table-2-1", "flat", {}, 0.0, 0.3, 0.01, 0.0)
    ref = reference(trajectory, case, stop=0.5)
    me = model_exchange(plant, case, 1e-8, stop=0.5)
    assert len(me) == len(ref) == 51
    assert largest_difference(me, ref) <= TOLERANCE


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_model_exchange_equals_co_simulation(case):
    plant = fmu("TwrPlant")
    values = dict(start_values(plant, case), rtol=1e-12)
    cs = simulate_fmu(str(plant), fmi_type="CoSimulation", stop_time=STOP, output_interval=STEP,
                      start_values=values, output=STATES + ["fallen"])
    me = model_exchange(plant, case, 1e-10)
    assert largest_difference(me, cs) <= TOLERANCE
    assert abs(me["time"][-1] - cs["time"][-1]) <= FALL_TOLERANCE
    fell = cs["time"][-1] < STOP - 1e-9
    assert fell == (me["time"][-1] < STOP - 1e-9)
    if fell:
        assert cs["fallen"][-1]
        # At the end the body lies on the ground: |theta + alpha| = pi/2.
        alpha = simulate_fmu(str(plant), fmi_type="ModelExchange", stop_time=STOP, output_interval=STEP,
                             relative_tolerance=1e-10, start_values=start_values(plant, case),
                             output=["theta", "alpha"])
        assert abs(abs(alpha["theta"][-1] + alpha["alpha"][-1]) - np.pi / 2) < 1e-6


def test_linearize_at_a_slope_equilibrium_is_the_analytic_one(tmp_path):
    """`twr linearize` of TwrPlant at the equilibrium on a 10 deg incline (chapter-4 body):
    the (2.21)-type entries of the corrected model, A[x_dot, theta], A[theta_dot, theta],
    B, from the closed form of twr-model's linearization evaluated here independently."""
    plant = fmu("TwrPlant")
    slope = float(np.deg2rad(10.0))
    out = tmp_path / "lin.json"
    run = subprocess.run(
        [str(twr_binary()), "linearize", str(plant), "--set", "preset=chapter-4", "--set", "terrain=incline",
         "--set", f"slope={slope!r}", "--at", "equilibrium", "--json", str(out)],
        capture_output=True, text=True, timeout=120,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    lin = json.loads(out.read_text())
    assert lin["method"] == "directional_derivatives" and lin["interface"] == "ModelExchange"
    # MODEL.md: chapter-4 body, Table 2-1 wheels (per wheel m, I; n_w wheels).
    M, I_p, l, m, I, r, n_w, g = 45.0, 1.3, 0.19, 1.385, 0.04455, 0.196, 2, 9.81
    md = {v.name: v for v in read_model_description(str(plant)).modelVariables}
    m, I, r, n_w, g = (float(md[k].start) for k in ("m", "I", "r", "n_w", "g"))
    M_t, m_eff, J = M + n_w * m, M + n_w * m + n_w * I / r**2, M * l**2 + I_p
    theta_e = np.arcsin(M_t * r * np.sin(slope) / (M * l))
    c = np.cos(theta_e + slope)
    det = m_eff * J - (M * l * c) ** 2
    sigma = 1.0 / np.cos(slope)
    A, B = np.array(lin["A"]), np.array(lin["B"])
    i = {s: k for k, s in enumerate(lin["states"])}
    assert abs(lin["x"][i["theta"]] - theta_e) < 1e-12
    assert abs(lin["u"][0] - M_t * g * r * np.sin(slope)) < 1e-9
    expected = {
        ("x_dot", "theta"): -(M * l * c) * (M * l * g * np.cos(theta_e)) / (sigma * det),
        ("theta_dot", "theta"): m_eff * M * l * g * np.cos(theta_e) / det,
    }
    for (row, col), value in expected.items():
        assert abs(A[i[row], i[col]] - value) <= 1e-9 * abs(value), (row, col, A[i[row], i[col]], value)
    assert abs(B[i["x_dot"], 0] - (J / r + M * l * c) / (sigma * det)) < 1e-9 * abs(B[i["x_dot"], 0])
    assert abs(B[i["theta_dot"], 0] + (m_eff + M * l * c / r) / det) < 1e-9 * abs(B[i["theta_dot"], 0])
