"""Plant + controller co-simulation scripted with fmpy's FMU2Slave: an independent master
with exactly the step order of `twr cosim`, to cross-check it (tests/test_cosim_fmpy.py).
Each FMU's fmiVersion decides its interface: an FMI 3.0 archive (<out>/fmi3/<id>.fmu) is
driven through fmpy's FMU3Slave instead, so 2.0, 3.0 and mixed loops run the same steps
(tests/test_fmpy_fmi3.py).

Wiring by name: every controller input is the plant output of the same name, except the
constants of CONSTANT_INPUTS (v_ref = 0); every plant input is the controller output of
the same name (T). Both FMUs: instantiate, setupExperiment(no tolerance, start, stop),
start values, enterInitializationMode, exitInitializationMode (FMI 3.0: instantiate, start
values, enterInitializationMode(no tolerance, start, stop), exitInitializationMode). Then
at t_k = start + k h (computed, not accumulated), k = 0..N with t_N = stop:

  1. read all plant outputs;
  2. set the controller inputs from them;
  3. read all controller outputs (T is direct feedthrough);
  4. set the plant inputs from them;
  5. record t_k, every plant output (`plant.<name>`), every controller output
     (`controller.<name>`), in model-description order, Booleans as 0/1, read again now
     that all inputs are set (the plant's P_motor, N and F_t depend on T directly);
  6. (k < N) doStep(t_k, h) on the plant, then on the controller. A step that ends the run
     (2.0: fmi2Discard; 3.0: terminateSimulation) ends the script with an error.

Usage:
    python tests/cosim_fmpy.py --plant target/fmu/TwrPlant.fmu \
        --controller target/fmu/TwrBaseline.fmu --set plant.theta0=0.08726646259971647 \
        --stop 5 --step 0.001 --out fmpy_cosim.csv
"""

import argparse
import math
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

# Controller inputs that no plant output feeds, and their constant values.
CONSTANT_INPUTS = {"v_ref": 0.0}
# The floating-point type's name in each FMI version's model description.
FLOAT_TYPES = ("Real", "Float64")


def ordered_outputs(md):
    """The outputs of `md` as fmpy's recorder (and twr) orders its columns: the Reals,
    then the integers (Integer, Enumeration), then the Booleans, each in model-description
    order."""
    rank = {"Real": 0, "Float64": 0, "Boolean": 2}
    return sorted((v for v in md.modelVariables if v.causality == "output"),
                  key=lambda v: rank.get(v.type, 1))


class Component:
    """One FMU instance (FMU2Slave or FMU3Slave, by the archive's fmiVersion): its model
    description, outputs and inputs by name."""

    def __init__(self, role, path):
        self.role = role
        self.md = read_model_description(path)
        self.fmi3 = self.md.fmiVersion.startswith("3.")
        self.unzipdir = extract(path)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.outputs = ordered_outputs(self.md)
        self.inputs = [v for v in self.md.modelVariables if v.causality == "input"]
        unsupported = [v.name for v in self.outputs + self.inputs if v.type == "String"]
        if unsupported:
            raise SystemExit(f"{role}: String inputs/outputs are not supported: {unsupported}")
        # One get call per type; `columns` puts the values back in the columns' order.
        self.groups = {}
        for i, v in enumerate(self.outputs):
            kind = "Real" if v.type in FLOAT_TYPES else ("Boolean" if v.type == "Boolean" else v.type)
            vrs, columns = self.groups.setdefault(kind, ([], []))
            vrs.append(v.valueReference)
            columns.append(i)
        slave = FMU3Slave if self.fmi3 else FMU2Slave
        self.fmu = slave(
            guid=self.md.instantiationToken if self.fmi3 else self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=role,
        )
        self.start, self.stop = 0.0, None

    def get_reals(self, vrs):
        return self.fmu.getFloat64(vrs) if self.fmi3 else self.fmu.getReal(vrs)

    def set_reals(self, vrs, values):
        if self.fmi3:
            self.fmu.setFloat64(vrs, values)
        else:
            self.fmu.setReal(vrs, values)

    def get_integers(self, kind, vrs):
        """Integer or Enumeration values (FMI 3.0: Int32, or Int64 for enumerations)."""
        if not self.fmi3:
            return self.fmu.getInteger(vrs)
        return self.fmu.getInt64(vrs) if kind in ("Enumeration", "Int64") else self.fmu.getInt32(vrs)

    def set_integers(self, kind, vrs, values):
        if not self.fmi3:
            self.fmu.setInteger(vrs, values)
        elif kind in ("Enumeration", "Int64"):
            self.fmu.setInt64(vrs, values)
        else:
            self.fmu.setInt32(vrs, values)

    def setup_experiment(self, start, stop):
        """FMI 2.0: setupExperiment; FMI 3.0 passes start and stop to
        enterInitializationMode."""
        if self.fmi3:
            self.start, self.stop = start, stop
        else:
            self.fmu.setupExperiment(startTime=start, stopTime=stop)

    def enter_initialization_mode(self):
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=self.start, stopTime=self.stop)
        else:
            self.fmu.enterInitializationMode()

    def do_step(self, t, h):
        """doStep(t, h); a step that ends the run ends the script."""
        try:
            if self.fmi3:
                _, terminate, _, last = self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                if terminate:
                    raise SystemExit(f"{self.role}: doStep at t = {t!r} s ended the run at t = {last!r} s")
            else:
                self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except SystemExit:
            raise
        except Exception as e:  # fmpy raises FMICallException for fmi2Discard/Error
            raise SystemExit(f"{self.role}: doStep at t = {t!r} s failed: {e}")

    def close(self):
        """terminate, freeInstance, and the extracted archive removed."""
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)

    def read_outputs(self):
        """All outputs, in the columns' order (Booleans and Integers as float)."""
        values = [0.0] * len(self.outputs)
        for kind, (vrs, columns) in self.groups.items():
            if kind == "Real":
                got = self.get_reals(vrs)
            elif kind == "Boolean":
                got = [1.0 if b else 0.0 for b in self.fmu.getBoolean(vrs)]
            else:
                got = [float(n) for n in self.get_integers(kind, vrs)]
            for c, value in zip(columns, got):
                values[c] = value
        return values

    def set_start_value(self, name, text):
        if name not in self.variables:
            raise SystemExit(f"{self.role} has no variable {name!r}")
        v = self.variables[name]
        if v.type in FLOAT_TYPES:
            self.set_reals([v.valueReference], [float(text)])
        elif v.type == "Boolean":
            value = {"true": True, "1": True, "false": False, "0": False}[text.strip().lower()]
            self.fmu.setBoolean([v.valueReference], [value])
        elif v.type == "Enumeration":
            items = {item.name: int(item.value) for item in v.declaredType.items}
            self.set_integers(v.type, [v.valueReference], [items[text] if text in items else int(text)])
        elif v.type in ("Integer", "Int32", "Int64"):
            self.set_integers(v.type, [v.valueReference], [int(text)])
        else:
            self.fmu.setString([v.valueReference], [text])


def real_inputs(component, names):
    """Value references of Real inputs `names` of `component`."""
    vrs = []
    for name in names:
        v = component.variables[name]
        if v.type not in FLOAT_TYPES:
            raise SystemExit(f"{component.role} input {name} is a {v.type}: only Real inputs are wired")
        vrs.append(v.valueReference)
    return vrs


def cosimulate(plant_path, controller_path, start_values, stop, step, start=0.0):
    """Runs the loop; returns (header, rows). `start_values` maps `plant.NAME` or
    `controller.NAME` to the value as text."""
    plant = Component("plant", plant_path)
    controller = Component("controller", controller_path)
    components = {"plant": plant, "controller": controller}

    # Wiring by name.
    plant_output_index = {v.name: i for i, v in enumerate(plant.outputs)}
    controller_output_index = {v.name: i for i, v in enumerate(controller.outputs)}
    wired = [v.name for v in controller.inputs if v.name in plant_output_index]
    constants = [v.name for v in controller.inputs if v.name not in plant_output_index]
    for name in constants:
        if name not in CONSTANT_INPUTS:
            raise SystemExit(f"controller input {name} has no source (no plant output of that name)")
    for v in plant.inputs:
        if v.name not in controller_output_index:
            raise SystemExit(f"plant input {v.name} has no source (no controller output of that name)")
    wired_vrs = real_inputs(controller, wired)
    wired_from = [plant_output_index[name] for name in wired]
    constant_vrs = real_inputs(controller, constants)
    constant_values = [CONSTANT_INPUTS[name] for name in constants]
    plant_input_vrs = real_inputs(plant, [v.name for v in plant.inputs])
    plant_input_from = [controller_output_index[v.name] for v in plant.inputs]

    steps = round((stop - start) / step)
    if steps < 1 or not math.isclose(start + steps * step, stop, rel_tol=1e-9, abs_tol=1e-12 * step):
        raise SystemExit(f"the stop time {stop} s is not start + a whole number of steps of {step} s")

    for c in (plant, controller):
        c.fmu.instantiate()
    for c in (plant, controller):
        c.setup_experiment(start, stop)
    for key, text in start_values.items():
        role, _, name = key.partition(".")
        if role not in components or not name:
            raise SystemExit(f"--set {key}: expected plant.NAME or controller.NAME")
        components[role].set_start_value(name, text)
    for c in (plant, controller):
        c.enter_initialization_mode()
    for c in (plant, controller):
        c.fmu.exitInitializationMode()

    header = ["time"]
    header += [f"plant.{v.name}" for v in plant.outputs]
    header += [f"controller.{v.name}" for v in controller.outputs]
    rows = []
    for k in range(steps + 1):
        t = start + k * step
        y_plant = plant.read_outputs()
        if wired_vrs:
            controller.set_reals(wired_vrs, [y_plant[i] for i in wired_from])
        if constant_vrs:
            controller.set_reals(constant_vrs, constant_values)
        y_controller = controller.read_outputs()
        if plant_input_vrs:
            plant.set_reals(plant_input_vrs, [y_controller[i] for i in plant_input_from])
        # Re-read after all inputs are set: T-dependent plant outputs (P_motor, N, F_t)
        # are those of the torque applied over the coming step.
        rows.append([t, *plant.read_outputs(), *controller.read_outputs()])
        if k == steps:
            break
        for c in (plant, controller):
            c.do_step(t, step)
    for c in (plant, controller):
        c.close()
    return header, rows


def write_csv(path, header, rows, boolean_columns=()):
    """Quoted header; Reals in round-trip precision, Booleans and Integers as integers."""
    integral = set(boolean_columns)
    with open(path, "w") as f:
        f.write(",".join(f'"{name}"' for name in header) + "\n")
        for row in rows:
            f.write(",".join(str(int(v)) if i in integral else repr(float(v)) for i, v in enumerate(row)) + "\n")


def integral_columns(plant_path, controller_path):
    """Indices (in the row) of the Boolean and Integer outputs."""
    indices = []
    i = 1
    for path in (plant_path, controller_path):
        for v in ordered_outputs(read_model_description(path)):
            if v.type != "String":
                if v.type not in FLOAT_TYPES:
                    indices.append(i)
                i += 1
    return indices


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--plant", required=True)
    parser.add_argument("--controller", required=True)
    parser.add_argument("--set", action="append", default=[], metavar="ROLE.NAME=VALUE")
    parser.add_argument("--start", type=float, default=0.0)
    parser.add_argument("--stop", type=float, required=True)
    parser.add_argument("--step", type=float, required=True)
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    start_values = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set {item}: expected ROLE.NAME=VALUE")
        start_values[key.strip()] = value
    header, rows = cosimulate(args.plant, args.controller, start_values, args.stop, args.step, args.start)
    write_csv(args.out, header, rows, integral_columns(args.plant, args.controller))
    print(f"{len(rows) - 1} steps to t = {rows[-1][0]!r} s; wrote {args.out}")


if __name__ == "__main__":
    sys.exit(main())
