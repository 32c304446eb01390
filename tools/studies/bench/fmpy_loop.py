"""The fmpy side of `twr bench` (c): the plant and a controller FMU in a Python loop over
fmpy's FMU2Slave, in the twr master's order (controller inputs from the plant outputs,
the controller's T to the plant, then doStep of both), with batched getReal/setReal; and
fmpy.simulate_fmu of the plant alone. Prints steps per second, one number per repetition:

    cosim <r1> <r2> ...
    simulate_fmu <r1> <r2> ...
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


if __name__ == "__main__":
    main()
