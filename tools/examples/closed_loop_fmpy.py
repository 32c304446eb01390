"""Balance the two-wheeled robot: TwrPlant.fmu in closed loop with TwrLfbc.fmu, with fmpy.

A starting point for your own co-simulation. The two FMUs are wired by variable name, as
their model descriptions are designed for:

  - every controller input is the plant output of the same name (x_dot, theta,
    theta_dot, alpha), except inputs that no plant output feeds (the speed reference
    v_ref), which are held at a constant;
  - every plant input is the controller output of the same name (the motor torque T).

Each communication step, at t_k = start + k h:

  read plant outputs -> set controller inputs -> read controller outputs
  -> set plant inputs -> doStep(plant), then doStep(controller).

Usage (from the repository root, with the venv of tests/requirements.txt):

    target/venv/bin/python tools/examples/closed_loop_fmpy.py --theta0-deg 5 --csv target/examples/run.csv

writes a figure (pitch, position, torque against time) and prints one summary line.
"""

import argparse
import math
import shutil
import sys
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException  # what fmpy raises when a call does not return OK
from fmpy.fmi2 import FMU2Slave
from fmpy.simulation import apply_start_values

# The repository root: this file is tools/examples/closed_loop_fmpy.py.
ROOT = Path(__file__).resolve().parents[2]

# Controller inputs that no plant output feeds, and the constant each is held at.
CONSTANT_INPUTS = {"v_ref": 0.0}  # m/s: balance on the spot

# "Balanced" for the summary line: |theta| below this at the end of the run.
BALANCED_DEG = 1.0


class Fmu:
    """One instantiated Co-Simulation FMU: its model description, its instance and its
    variables by name. A context manager: leaving the `with` frees the instance."""

    def __init__(self, path, instance_name):
        self.md = read_model_description(str(path))
        self.unzipdir = extract(str(path))
        self.instance = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.instance.instantiate()
        self.initialized = False  # terminate only an instance out of initialization
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]

    def vrs(self, names):
        """The value references of `names` (looked up, never hard-coded)."""
        return [self.variables[name].valueReference for name in names]

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.initialized:
            self.instance.terminate()
        self.instance.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def simulate(fmu_dir, theta0_deg=5.0, stop=5.0, step=1e-3, controller="TwrLfbc"):
    """Runs the closed loop from pitch `theta0_deg` (degrees) for `stop` seconds.

    Returns a dict of numpy arrays: "time" and the plant's signals by name (its Real
    outputs, e.g. theta in rad and x in m, and its input T in N.m), one value per
    communication point. A run in which the robot falls ends at the fall (the plant's
    `stop_on_fall`), so its arrays are shorter.
    """
    start = 0.0
    steps = round((stop - start) / step)
    if steps < 1 or not math.isclose(start + steps * step, stop, rel_tol=1e-9):
        raise SystemExit(f"the stop time {stop} s is not a whole number of steps of {step} s")
    plant_path, ctrl_path = Path(fmu_dir) / "TwrPlant.fmu", Path(fmu_dir) / f"{controller}.fmu"
    for path in (plant_path, ctrl_path):
        if not path.is_file():
            raise SystemExit(f"{path} not found; build and pack the FMUs: cargo run --release -p twr-tools -- pack --build")
    with Fmu(plant_path, "plant") as plant, Fmu(ctrl_path, "controller") as ctrl:
        return _run(plant, ctrl, theta0_deg, start, step, steps)


def _run(plant, ctrl, theta0_deg, start, step, steps):
    # Wiring by name, from the model descriptions.
    wired = [name for name in ctrl.inputs if name in plant.outputs]
    constants = [name for name in ctrl.inputs if name not in plant.outputs]
    unknown = [name for name in constants if name not in CONSTANT_INPUTS]
    if unknown:
        raise SystemExit(f"controller inputs without a source: {unknown} (add them to CONSTANT_INPUTS)")
    unfed = [name for name in plant.inputs if name not in ctrl.outputs]
    if unfed:
        raise SystemExit(f"plant inputs no controller output feeds: {unfed}")
    # What is recorded: the plant's Real outputs (not its Boolean flags fallen, lifted, ...).
    recorded = [name for name in plant.outputs if plant.variables[name].type == "Real"]

    # Value references, looked up once.
    wired_from, wired_to = plant.vrs(wired), ctrl.vrs(wired)
    constant_to = ctrl.vrs(constants)
    constant_values = [CONSTANT_INPUTS[name] for name in constants]
    torque_from, torque_to = ctrl.vrs(plant.inputs), plant.vrs(plant.inputs)
    recorded_vrs = plant.vrs(recorded)

    stop = start + steps * step
    for fmu in (plant, ctrl):
        fmu.instance.setupExperiment(startTime=start, stopTime=stop)
    # The initial pitch in degrees: FMU2Slave.setReal takes SI values only (rad), but
    # fmpy's apply_start_values converts a (value, display unit) pair with the model
    # description's DisplayUnit "deg" of unit "rad", as fmpy.simulate_fmu does.
    not_set = apply_start_values(plant.instance, plant.md, {"theta0": (theta0_deg, "deg")})
    if not_set:
        raise SystemExit(f"TwrPlant has no variable {list(not_set)}")
    try:
        for fmu in (plant, ctrl):
            fmu.instance.enterInitializationMode()
        for fmu in (plant, ctrl):
            fmu.instance.exitInitializationMode()
            fmu.initialized = True
    except FMICallException as e:
        raise SystemExit(f"{e} (the FMU logged why above)")

    rows = []
    for k in range(steps + 1):
        t = start + k * step  # computed, not accumulated: no drift over many steps
        # 1-2. plant outputs -> controller inputs (and the constant ones).
        ctrl.instance.setReal(wired_to, plant.instance.getReal(wired_from))
        if constant_to:
            ctrl.instance.setReal(constant_to, constant_values)
        # 3-4. controller outputs (T) -> plant inputs.
        torque = ctrl.instance.getReal(torque_from)
        plant.instance.setReal(torque_to, torque)
        # Recorded after T is set: P_motor, N and F_t depend on it directly.
        rows.append([t, *plant.instance.getReal(recorded_vrs), *torque])
        if k == steps:
            break
        # 5. advance both over [t, t + h]: the plant first, then the controller.
        try:
            plant.instance.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        except FMICallException as e:
            if e.status != 2:  # fmi2Discard: the body reached the ground within the step
                raise
            print(f"the robot fell between t = {t:.3f} s and {t + step:.3f} s", file=sys.stderr)
            break
        ctrl.instance.doStep(currentCommunicationPoint=t, communicationStepSize=step)

    columns = np.array(rows).T
    return dict(zip(["time", *recorded, *plant.inputs], columns))


def summary(result):
    """One line: final pitch, max |pitch|, and whether the robot balanced."""
    theta_deg = np.degrees(result["theta"])
    final, peak = theta_deg[-1], np.max(np.abs(theta_deg))
    balanced = abs(final) < BALANCED_DEG
    return (
        f"t = {result['time'][-1]:g} s: final pitch {final:.4f} deg, max |pitch| {peak:.3f} deg, "
        f"balanced: {'yes' if balanced else 'no'} (|theta| < {BALANCED_DEG:g} deg at the end)"
    )


def plot(result, title="TwrPlant + TwrLfbc (fmpy)"):
    """Pitch, position and torque against time; returns the matplotlib Figure."""
    import matplotlib.pyplot as plt

    t = result["time"]
    fig, (ax_theta, ax_x, ax_torque) = plt.subplots(3, 1, sharex=True, figsize=(7, 7), layout="constrained")
    ax_theta.plot(t, np.degrees(result["theta"]))
    ax_theta.axhline(0.0, color="grey", lw=0.5)
    ax_theta.set_ylabel("pitch theta [deg]")
    ax_x.plot(t, result["x"], color="tab:green")
    ax_x.set_ylabel("position x [m]")
    ax_torque.plot(t, result["T"], color="tab:red")
    ax_torque.set_ylabel("motor torque T [N.m]")
    ax_torque.set_xlabel("time [s]")
    for ax in (ax_theta, ax_x, ax_torque):
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    return fig


def write_csv(path, result):
    """time and the recorded signals, SI units, full precision."""
    names = list(result)
    np.savetxt(path, np.column_stack([result[n] for n in names]), delimiter=",",
               header=",".join(names), comments="", fmt="%.17g")


def main(argv=None):
    import matplotlib

    matplotlib.use("Agg")  # files only, no display needed
    import matplotlib.pyplot as plt

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=ROOT / "target" / "fmu",
                        help="directory of TwrPlant.fmu and TwrLfbc.fmu [default: %(default)s]")
    parser.add_argument("--theta0-deg", type=float, default=5.0, help="initial pitch [deg] [default: 5]")
    parser.add_argument("--stop", type=float, default=5.0, help="stop time [s] [default: 5]")
    parser.add_argument("--step", type=float, default=0.001, help="communication step [s] [default: 0.001]")
    parser.add_argument("--out", type=Path, default=ROOT / "target" / "examples" / "closed_loop_fmpy.png",
                        help="figure (PNG) [default: %(default)s]")
    parser.add_argument("--csv", type=Path, help="also write the signals to this CSV")
    args = parser.parse_args(argv)

    result = simulate(args.fmu_dir, theta0_deg=args.theta0_deg, stop=args.stop, step=args.step)

    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig = plot(result, title=f"TwrPlant + TwrLfbc (fmpy) from theta0 = {args.theta0_deg:g} deg")
    fig.savefig(args.out, dpi=100)
    plt.close(fig)
    if args.csv:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        write_csv(args.csv, result)
    print(summary(result))


if __name__ == "__main__":
    main()
