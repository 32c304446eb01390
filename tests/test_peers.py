"""The closed loops in the other co-simulation masters CI can run, each against
`twr cosim` under that master's scheme, bit for bit:

- libcosim (DNV's Open Simulation Platform, pip `libcosimpy`) loading each packed .ssp
  itself (the parameter sets bound on the components, Enumerations as their Integer
  twins, the step from the .ssd's OSP annotation) and the same loops wired by hand
  through its API, against
  `twr cosim --scheme libcosim` (one exchange before the first step, then Jacobi, on
  libcosim's grid of whole nanoseconds; h = 1 ms, as 2^-10 s is no whole number of ns);
- an fmu-manipulation-toolbox container FMU (`fmucontainer`) of each loop, run by fmpy,
  against `twr cosim --scheme fmucontainer` (the same order, on the grid t0 + k h). Its
  SSP reader ignores every parameter binding (and the DefaultExperiment), so the
  container is built from its JSON description, the bound component sets as its "start"
  values: the workaround docs/ssp.md gives;
- fmu-manipulation-toolbox's checker on every FMU, FMI 2.0 and 3.0.

libcosim runs in a subprocess: on what its SSP parser cannot read (an ssv:Enumeration in
a component binding, which our archives no longer hold) it aborts the whole process.
"""

import json
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

from twr_support import CONTROLLER_IDS, FMU_IDS, fmu, fmu3, ssp, twr

STEP = 1e-3
STOP = 2.0
CONTROLLERS = CONTROLLER_IDS
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
RECORDED = ("theta", "x_dot")

# Runs in a fresh interpreter: argv = mode, config (JSON), output .npz.
LIBCOSIM = r"""
import json, sys
import numpy as np
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

log_output_level(CosimLogLevel.ERROR)
mode, config, out = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3]
step_ns, n = config["step_ns"], config["steps"]
if mode == "ssp":
    # The step from the .ssd's OSP annotation (SSP 1.0 itself has none).
    ex = CosimExecution.from_ssp_file(ssp_path=config["ssp"])
else:
    ex = CosimExecution.from_step_size(step_size=step_ns)
    for name, path in config["slaves"].items():
        ex.add_local_slave(CosimLocalSlave(fmu_path=path, instance_name=name))
index = {i.name.decode(): i.index for i in ex.slave_infos()}
refs = {name: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for name, i in index.items()}
for element, name, kind, value in config.get("initial", []):
    set_initial = {"real": ex.real_initial_value, "integer": ex.integer_initial_value}[kind]
    assert set_initial(index[element], refs[element][name], value), (element, name)
for (fe, fv), (te, tv) in config.get("connections", []):
    # Returns libcosimc's status: 0 on success.
    assert ex.connect_real_variables(index[fe], refs[fe][fv], index[te], refs[te][tv]) == 0, (fv, tv)
observer = CosimObserver.create_time_series(buffer_size=n + 10)
ex.add_observer(observer)
plant = index["plant"]
for name in config["record"]:
    observer.start_time_series(plant, value_reference=refs["plant"][name], variable_type=CosimVariableType.REAL)
assert ex.step(n)
assert ex.status().current_time == n * step_ns, ex.status().current_time
series = {}
for name in config["record"]:
    times, _, values = observer.time_series_real_samples(plant, refs["plant"][name], from_step=0, sample_count=n + 1)
    series[name] = np.array(values)
    series["time"] = np.array(times) / 1e9
np.savez(out, **series)
"""


def libcosim(mode: str, config: dict, tmp_path: Path, stop: float = STOP) -> dict:
    out = tmp_path / "libcosim.npz"
    config = {"step_ns": round(STEP * 1e9), "steps": round(stop / STEP), "record": RECORDED, **config}
    run = subprocess.run([sys.executable, "-c", LIBCOSIM, mode, json.dumps(config), str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, f"libcosim exited with {run.returncode}: {run.stderr[-2000:]}"
    return dict(np.load(out))


def ours(tmp_path: Path, scheme: str, *args: str, stop: float = STOP):
    out = tmp_path / f"{scheme}.csv"
    twr("cosim", *args, "--scheme", scheme, "--step", repr(STEP), "--stop", repr(stop), "-o", str(out))
    return read_csv(str(out))


def assert_identical(theirs: dict, mine, who: str) -> None:
    """libcosim's sample k is the value at t_k, our row k (we have one row more: t_n)."""
    n = len(theirs["theta"])
    assert n == len(mine) - 1, (n, len(mine))
    assert np.array_equal(theirs["time"], mine["time"][:n]), f"{who}: the time grids differ"
    for name in RECORDED:
        a, b = theirs[name], mine[f"plant.{name}"][:n]
        assert np.array_equal(a, b), f"{who}: plant.{name} differs by up to {np.max(np.abs(a - b)):.3e}"


def archive(path: Path) -> dict:
    with zipfile.ZipFile(path) as z:
        return {n: z.read(n) for n in z.namelist()}


def bound_sets(members: dict) -> dict:
    """Each component's bound set (name -> source) in the .ssd."""
    root = ET.fromstring(members["SystemStructure.ssd"])
    assert root.find(f"{SSD}System/{SSD}ParameterBindings") is None, "bound at system level"
    return {c.get("name"): c.find(f"{SSD}ParameterBindings/{SSD}ParameterBinding").get("source")
            for c in root.iter(f"{SSD}Component")}


def parameters(text: bytes) -> list:
    """(name, type, value text) of an .ssv."""
    return [(p.get("name"), v.tag.removeprefix(SSV), v.get("value"))
            for p in ET.fromstring(text).iter(f"{SSV}Parameter") for v in p]


def rebound(members: dict, set_name: str, tmp_path: Path) -> Path:
    """The archive with both component bindings pointed at another set's parts (what a
    libcosim user does to pick a scenario: libcosim reads no system-level binding and no
    --parameter-set)."""
    ssd = members["SystemStructure.ssd"].decode()
    for element, source in bound_sets(members).items():
        ssd = ssd.replace(f'source="{source}"', f'source="resources/{element}/{set_name}.ssv"')
    path = tmp_path / f"{set_name}.ssp"
    with zipfile.ZipFile(path, "w") as z:
        for n, data in {**members, "SystemStructure.ssd": ssd.encode()}.items():
            z.writestr(n, data)
    return path


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_libcosim_runs_each_packed_loop_as_twr_cosim_scheme_libcosim(controller, tmp_path):
    path = ssp(controller)
    members = archive(path)
    for source in bound_sets(members).values():
        kinds = {t for _, t, _ in parameters(members[source])}
        assert "Enumeration" not in kinds, (source, "libcosim aborts on it")
    theirs = libcosim("ssp", {"ssp": str(path)}, tmp_path)
    mine = ours(tmp_path, "libcosim", str(path))
    assert theirs["theta"][0] == pytest.approx(np.radians(5.0), abs=1e-15), "the bound theta0 was applied"
    assert_identical(theirs, mine, controller)


def test_libcosim_runs_the_platform_loop_as_twr_cosim_scheme_libcosim(tmp_path):
    """The loop with the robot's hardware: five FMUs, the hardware at its start values
    (the IMU's noise from its seed), loaded by libcosim from the .ssp: the same plant
    trajectory as `twr cosim --scheme libcosim`, bit for bit."""
    path = ssp("TwrLfbc", platform=True)
    theirs = libcosim("ssp", {"ssp": str(path)}, tmp_path)
    mine = ours(tmp_path, "libcosim", str(path))
    assert theirs["theta"][0] == pytest.approx(np.radians(5.0), abs=1e-15), "the bound theta0 was applied"
    assert_identical(theirs, mine, "platform loop")
    two = ours(tmp_path, "libcosim", str(ssp("TwrLfbc")))
    assert not np.array_equal(mine["plant.theta"], two["plant.theta"]), "the hardware changed nothing"


def test_libcosim_selects_terrain_and_robot_through_the_integer_twins(tmp_path):
    """The bump with the chapter-4 robot: only reachable in libcosim through
    terrain_item and preset_item (it skips every FMI 2.0 Enumeration)."""
    members = archive(ssp("TwrLfbc"))
    plant_part = {n: v for n, _, v in parameters(members["resources/plant/bump-lfbc.ssv"])}
    controller_part = {n: v for n, _, v in parameters(members["resources/controller/bump-lfbc.ssv"])}
    assert plant_part["terrain_item"] == "3" and controller_part["preset_item"] == "3"
    path = rebound(members, "bump-lfbc", tmp_path)
    theirs = libcosim("ssp", {"ssp": str(path)}, tmp_path)
    mine = ours(tmp_path, "libcosim", str(ssp("TwrLfbc")), "--parameter-set", "bump-lfbc")
    assert_identical(theirs, mine, "bump-lfbc")
    flat = ours(tmp_path, "libcosim", str(ssp("TwrLfbc")))
    assert not np.array_equal(mine["plant.theta"], flat["plant.theta"]), "the terrain made no difference"


def test_libcosim_and_twr_settle_from_57_degrees_at_the_same_time(tmp_path):
    members = archive(ssp("TwrLfbc"))
    path = rebound(members, "ch4-lfbc-57deg-rest", tmp_path)
    stop = 5.0
    theirs = libcosim("ssp", {"ssp": str(path)}, tmp_path, stop)
    mine = ours(tmp_path, "libcosim", str(ssp("TwrLfbc")), "--parameter-set", "ch4-lfbc-57deg-rest", stop=stop)
    assert theirs["theta"][0] == pytest.approx(np.radians(57.0), abs=1e-12)
    assert_identical(theirs, mine, "ch4-lfbc-57deg-rest")
    outside = np.nonzero(np.abs(theirs["theta"]) > np.radians(1.0))[0]
    assert outside[-1] + 1 < len(theirs["time"]), "not settled within 1 deg"
    settled = theirs["time"][outside[-1] + 1]
    print(f"LFBC from 57 deg, libcosim and twr --scheme libcosim: settled within 1 deg at {settled:.3f} s")
    assert 1.0 < settled < stop


@pytest.mark.parametrize("controller", ["TwrLfbc", "TwrGainScheduled"])
def test_libcosim_runs_the_hand_wired_loop_as_twr_cosim(controller, tmp_path):
    """The FMUs added one by one through libcosim's API (no SSP): start values as
    initial values, the Enumerations as their twins, the connections by name."""
    initial = [("plant", "theta0", "real", 0.2), ("plant", "terrain_item", "integer", 3),
               ("plant", "preset_item", "integer", 3), ("controller", "preset_item", "integer", 3)]
    wired = [(("plant", n), ("controller", n)) for n in ("x_dot", "theta", "theta_dot", "alpha")]
    wired.append((("controller", "T"), ("plant", "T")))
    config = {"slaves": {"plant": str(fmu("TwrPlant")), "controller": str(fmu(controller))},
              "initial": initial, "connections": wired}
    theirs = libcosim("api", config, tmp_path)
    mine = ours(tmp_path, "libcosim", "--plant", str(fmu("TwrPlant")), "--controller", str(fmu(controller)),
                "--set", "plant.theta0=0.2", "--set", "plant.terrain=bump", "--set", "plant.preset=chapter-4",
                "--set", "controller.preset=chapter-4")
    assert_identical(theirs, mine, f"{controller} by hand")


def container(members: dict, controller: str, set_name: str, tmp_path: Path) -> Path:
    """fmucontainer's FMU of the loop: its FMUs, the .ssd's connections, the set's
    component parts as start values, the recorded plant outputs exposed."""
    work = tmp_path / "container"
    work.mkdir()
    names = {"plant": "TwrPlant.fmu", "controller": f"{controller}.fmu"}
    for element, name in names.items():
        (work / name).write_bytes(members[f"resources/{name}"])
    root = ET.fromstring(members["SystemStructure.ssd"])
    links = [[names[c.get("startElement")], c.get("startConnector"), names[c.get("endElement")], c.get("endConnector")]
             for c in root.iter(f"{SSD}Connection")]
    start = [[names[e], n, v] for e in names
             for n, _, v in parameters(members[f"resources/{e}/{set_name}.ssv"])]
    description = {"name": "loop.fmu", "step_size": STEP, "fmu": list(names.values()), "link": links,
                   "start": start, "output": [["TwrPlant.fmu", n, f"plant.{n}"] for n in RECORDED]}
    (work / "loop.json").write_text(json.dumps(description))
    tool = shutil.which("fmucontainer") or str(Path(sys.executable).parent / "fmucontainer")
    run = subprocess.run([tool, "-container", "loop.json", "-fmu-directory", "."], cwd=work,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and (work / "loop.fmu").is_file(), run.stdout + run.stderr
    return work / "loop.fmu"


@pytest.mark.parametrize("controller,set_name", [(c, None) for c in CONTROLLERS] + [("TwrLfbc", "bump-lfbc")])
def test_an_fmucontainer_of_each_loop_runs_as_twr_cosim_scheme_fmucontainer(controller, set_name, tmp_path):
    """Each loop with its bound set, and the bump (terrain_item, and the controller's
    preset_item = chapter-4, which only the twin reaches)."""
    path = ssp(controller)
    members = archive(path)
    bound = Path(bound_sets(members)["plant"]).stem
    rows = simulate_fmu(str(container(members, controller, set_name or bound, tmp_path)), stop_time=STOP,
                        step_size=STEP, output_interval=STEP, output=[f"plant.{n}" for n in RECORDED])
    mine = ours(tmp_path, "fmucontainer", str(path), "--parameter-set", set_name or bound)
    assert len(rows) == len(mine)
    if set_name is None:
        assert rows["plant.theta"][0] == pytest.approx(np.radians(5.0), abs=1e-15)
    for name in RECORDED:
        a, b = rows[f"plant.{name}"], mine[f"plant.{name}"]
        assert np.array_equal(a, b), f"{controller}: plant.{name} differs by up to {np.max(np.abs(a - b)):.3e}"


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("name", FMU_IDS)
def test_fmu_manipulation_toolbox_checks_every_fmu(name, version):
    path = fmu(name) if version == "2.0" else fmu3(name)
    tool = shutil.which("fmutool") or str(Path(sys.executable).parent / "fmutool")
    run = subprocess.run([tool, "-input", str(path), "-check"], capture_output=True, text=True, timeout=120)
    text = run.stdout + run.stderr
    assert run.returncode == 0, text
    assert f"compliant with FMI-{version}" in text, text
    assert f"No semantic error against the FMI-{version[0]} standard" in text, text
    assert "ERROR" not in text, text
