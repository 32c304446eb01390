"""The fmpy side of `twr bench` (c): the plant and a controller FMU in a Python loop over
fmpy's FMU2Slave, in the twr master's order (controller inputs from the plant outputs,
the controller's T to the plant, then doStep of both), with batched getReal/setReal; and
fmpy.simulate_fmu of the plant alone; and the same loop in libcosim (libcosimpy, when
installed): the FMUs added through its API, the start values as initial values (the
Enumerations as their Integer twins, which libcosim can set), the plant's state and T
observed as the twr master records them. Prints steps per second, one number per
repetition ("libcosim -" without libcosimpy):

    cosim <r1> <r2> ...
    simulate_fmu <r1> <r2> ...
    libcosim <r1> <r2> ...
"""

import argparse
import shutil
import time

import fmpy
from fmpy.fmi2 import FMU2Slave


def parse_starts(text):
    out = {}
    for item in filter(None, text.split(",")):
        name, value = item.split("=", 1)
        out[name] = value
    return out


def typed(variable, text):
    if variable.type == "Real":
        return float(text)
    if variable.type in ("Integer", "Enumeration"):
        if variable.type == "Enumeration":
            items = [i.name for i in variable.declaredType.items]
            if text in items:
                return items.index(text) + 1
        return int(text)
    if variable.type == "Boolean":
        return text in ("1", "true")
    return text


class Slave:
    def __init__(self, path, name, starts, stop):
        self.md = fmpy.read_model_description(path)
        self.dir = fmpy.extract(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0, stopTime=stop)
        self.fmu.enterInitializationMode()
        for n, text in starts.items():
            v = self.vars[n]
            value = typed(v, text)
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [value])
            elif v.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([v.valueReference], [value])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [value])
            else:
                self.fmu.setString([v.valueReference], [value])
        self.fmu.exitInitializationMode()

    def vr(self, name):
        return self.vars[name].valueReference

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def cosim(args, plant_starts):
    plant = Slave(args.plant, "plant", plant_starts, args.duration)
    ctrl = Slave(args.controller, "controller", {"preset": args.preset}, args.duration)
    inputs = [
        v.name
        for v in ctrl.md.modelVariables
        if v.causality == "input" and v.name in plant.vars and plant.vars[v.name].causality == "output"
    ]
    out_vrs = [plant.vr(n) for n in inputs]
    in_vrs = [ctrl.vr(n) for n in inputs]
    v_ref, ctrl_T, plant_T = ctrl.vr("v_ref"), ctrl.vr("T"), plant.vr("T")
    steps = int(round(args.duration / args.step))
    h = args.step
    start = time.perf_counter()
    done = 0
    for k in range(steps):
        t = k * h
        ctrl.fmu.setReal(in_vrs, plant.fmu.getReal(out_vrs))
        ctrl.fmu.setReal([v_ref], [args.v_ref])
        plant.fmu.setReal([plant_T], ctrl.fmu.getReal([ctrl_T]))
        status = plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        done += 1
        if status != 0:
            break
    elapsed = time.perf_counter() - start
    plant.close()
    ctrl.close()
    return done / elapsed


def simulate_alone(args, plant_starts):
    md = fmpy.read_model_description(args.plant)
    starts = {n: typed({v.name: v for v in md.modelVariables}[n], t) for n, t in plant_starts.items()}
    start = time.perf_counter()
    result = fmpy.simulate_fmu(
        args.plant,
        stop_time=args.duration,
        output_interval=args.step,
        start_values=starts,
    )
    # It stops when the plant falls (fmi2Discard): count the steps it made.
    return (len(result) - 1) / (time.perf_counter() - start)


def libcosim(args, plant_starts):
    """Steps per second of libcosim's own run of the loop (ex.step over the whole
    duration; instantiation and initialization not counted, as in cosim above)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    step_ns = round(args.step * 1e9)
    steps = int(round(args.duration / args.step))
    ex = CosimExecution.from_step_size(step_size=step_ns)
    mds = {"plant": fmpy.read_model_description(args.plant),
           "controller": fmpy.read_model_description(args.controller)}
    index = {name: ex.add_local_slave(CosimLocalSlave(fmu_path=path, instance_name=name))
             for name, path in (("plant", args.plant), ("controller", args.controller))}
    variables = {name: {v.name: v for v in md.modelVariables} for name, md in mds.items()}

    def initial(element, name, text):
        v = variables[element][name]
        if v.type == "Enumeration":
            v, text = variables[element][name + "_item"], str(typed(v, text))
        value = typed(v, text)
        setter = {"Real": ex.real_initial_value, "Integer": ex.integer_initial_value,
                  "Boolean": ex.boolean_initial_value}[v.type]
        assert setter(index[element], v.valueReference, value), (element, name)

    for n, text in plant_starts.items():
        initial("plant", n, text)
    initial("controller", "preset", args.preset)
    initial("controller", "v_ref", repr(args.v_ref))
    plant, ctrl = variables["plant"], variables["controller"]
    for n, v in ctrl.items():
        if v.causality == "input" and n in plant and plant[n].causality == "output":
            assert ex.connect_real_variables(index["plant"], plant[n].valueReference,
                                             index["controller"], v.valueReference) == 0
    assert ex.connect_real_variables(index["controller"], ctrl["T"].valueReference,
                                     index["plant"], plant["T"].valueReference) == 0
    observer = CosimObserver.create_time_series(buffer_size=steps + 10)
    ex.add_observer(observer)
    for element, names in (("plant", ["x", "x_dot", "theta", "theta_dot", "phi"]), ("controller", ["T"])):
        for n in names:
            observer.start_time_series(index[element], value_reference=variables[element][n].valueReference,
                                       variable_type=CosimVariableType.REAL)
    ex.step(1)  # initialization (libcosim initializes at the first step)
    start = time.perf_counter()
    assert ex.step(steps - 1)
    return (steps - 1) / (time.perf_counter() - start)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--plant", required=True)
    p.add_argument("--controller", required=True)
    p.add_argument("--preset", required=True)
    p.add_argument("--v-ref", type=float, required=True)
    p.add_argument("--duration", type=float, required=True)
    p.add_argument("--step", type=float, required=True)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--plant-start", default="")
    args = p.parse_args()
    starts = parse_starts(args.plant_start)
    print("cosim " + " ".join(f"{cosim(args, starts):.6g}" for _ in range(args.repeats)))
    print("simulate_fmu " + " ".join(f"{simulate_alone(args, starts):.6g}" for _ in range(args.repeats)))
    try:
        import libcosimpy  # noqa: F401
    except ImportError:
        print("libcosim -")
        return
    print("libcosim " + " ".join(f"{libcosim(args, starts):.6g}" for _ in range(args.repeats)))


if __name__ == "__main__":
    main()
