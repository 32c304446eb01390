"""The closed loops `twr pack` writes as SSP 1.0 archives (one per controller), against
fmpy's SSP master `fmpy.ssp.simulation.simulate_ssp`:

- SystemStructure.ssd and every .ssv validate against the SSP 1.0 XSDs fmpy ships;
- a parameter set with a non-default start (theta0 = 5 deg) applied through its .ssv:
  fmpy (steps every component, then exchanges: Jacobi, connectors at 0.0 before the
  first exchange) equals `twr cosim X.ssp --scheme jacobi` bit for bit on every plant
  output the system connects; `twr cosim X.ssp` (Gauss-Seidel, the default) differs by
  the one-step lag of the torque, which is printed;
- `twr cosim X.ssp --parameter-set NAME` equals `twr cosim --plant --controller` with
  the same start values.

fmpy quirks the comparison accounts for (fmpy 0.3.32): its time accumulates (t += h), so
the step is 2^-10 s, exact in binary, for both; its row k holds the values after the
step from t_k, which are our row k + 1; it sets an Enumeration with int(value), so our
sets hold the Integer twins (`terrain_item`, `preset_item`) instead and fmpy reads them
unchanged; it applies none of the .ssd's parameter bindings, so the set is passed as
`parameter_set=read_ssv(ssp, resource="resources/<set>.ssv")`.
"""

import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv
from fmpy.util import read_csv
from lxml import etree

import fmpy.ssp.ssd as fmpy_ssd

from twr_support import CONTROLLER_IDS, FMU_DIR, FMU_IDS, ssp, twr

SCHEMA = Path(fmpy_ssd.__file__).parent / "schema"
STEP = 2.0**-10
STOP = 2.0
CONTROLLERS = CONTROLLER_IDS


def assert_units_defined(root):
    """Every `unit` a document names is one of its own Units (SSP 1.0: a unit attribute
    references the document's unit definitions; the XSD does not check it), with the
    right SI exponents."""
    ssc = "{http://ssp-standard.org/SSP1/SystemStructureCommon}"
    defined = {u.get("name"): u.find(f"{ssc}BaseUnit").attrib for u in root.iter(f"{ssc}Unit")}
    used = {e.get("unit") for e in root.iter() if e.get("unit") is not None}
    assert used, "no unit named at all"
    assert used <= set(defined), used - set(defined)
    expected = {"rad": {"rad": "1"}, "N.m": {"kg": "1", "m": "2", "s": "-2"}, "m/s": {"m": "1", "s": "-1"}}
    for name, exponents in expected.items():
        assert defined.get(name, exponents) == exponents, (name, defined.get(name))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_ssd_and_ssv_are_valid_ssp_1_0(controller):
    ssd_schema = etree.XMLSchema(file=str(SCHEMA / "SystemStructureDescription.xsd"))
    ssv_schema = etree.XMLSchema(file=str(SCHEMA / "SystemStructureParameterValues.xsd"))
    with zipfile.ZipFile(ssp(controller)) as z:
        names = z.namelist()
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
        assert ssd_schema.validate(ssd), ssd_schema.error_log
        assert_units_defined(ssd)
        sets = [n for n in names if n.endswith(".ssv")]
        assert f"resources/flat-{controller_run(controller)}.ssv" in sets, sets
        for name in sets:
            root = etree.fromstring(z.read(name))
            assert ssv_schema.validate(root), (name, ssv_schema.error_log)
            assert_units_defined(root)
        assert {"resources/TwrPlant.fmu", f"resources/{controller}.fmu"} <= set(names)
    # fmpy reads it (validating again) and finds both components and the connections.
    system = read_ssd(str(ssp(controller))).system
    assert [c.name for c in system.elements] == ["plant", "controller"]
    assert any(c.startConnector == "T" and c.endElement == "plant" for c in system.connections)


def controller_run(controller: str) -> str:
    """The run-name suffix of the demo scenarios (flat-baseline, flat-lfbc, ...)."""
    return {
        "TwrBaseline": "baseline",
        "TwrGainScheduled": "gain-scheduled",
        "TwrLfbc": "lfbc",
        "TwrPd": "pd",
    }[controller]


def fmpy_parameter_set(path: Path, name: str):
    """The set as fmpy reads it, unchanged: our sets hold no Enumeration (fmpy's
    set_value int()s one: "invalid literal for int()"), only the Integer twins, and no
    Boolean (fmpy 0.3.32 sets every Boolean string to True)."""
    parameter_set = read_ssv(str(path), resource=f"resources/{name}.ssv")
    for p in parameter_set.parameters:
        assert p.type not in ("Enumeration", "Boolean"), (p.name, p.type)
    return parameter_set


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_fmpy_ssp_master_equals_twr_cosim_jacobi(controller, tmp_path):
    path = ssp(controller)
    name = f"flat-{controller_run(controller)}"
    parameter_set = fmpy_parameter_set(path, name)
    theta0 = next(float(p.value) for p in parameter_set.parameters if p.name == "plant.theta0")
    assert theta0 == pytest.approx(np.radians(5.0), abs=1e-15)
    ours = {}
    for scheme in ("jacobi", "gauss-seidel"):
        out = tmp_path / f"{scheme}.csv"
        twr("cosim", str(path), "--parameter-set", name, "--scheme", scheme,
            "--stop", repr(STOP), "--step", repr(STEP), "-o", str(out))
        ours[scheme] = read_csv(str(out))
    fmpy_rows = simulate_ssp(str(path), stop_time=STOP, step_size=STEP, parameter_set=parameter_set)
    assert len(fmpy_rows) == round(STOP / STEP)
    jacobi, seidel = ours["jacobi"], ours["gauss-seidel"]
    assert len(jacobi) == len(fmpy_rows) + 1
    assert jacobi["plant.theta"][0] == theta0, "the set's theta0 was applied"
    compared = []
    for column in fmpy_rows.dtype.names[1:]:
        element, connector = column.split(".", 1)
        if element != "plant" or column not in jacobi.dtype.names:
            continue
        # fmpy row k: after the step from t_k = our row k + 1.
        theirs, mine = fmpy_rows[column], jacobi[column][1:]
        assert np.array_equal(theirs, mine), (
            f"{column}: fmpy and twr --scheme jacobi differ by up to {np.max(np.abs(theirs - mine)):.3e}")
        compared.append(column)
    assert "plant.theta" in compared and "plant.x_dot" in compared, compared
    # The two schemes: the same loop, the torque one step later under Jacobi.
    d_theta = np.max(np.abs(jacobi["plant.theta"] - seidel["plant.theta"]))
    d_speed = np.max(np.abs(jacobi["plant.x_dot"] - seidel["plant.x_dot"]))
    print(f"{controller}: Jacobi vs Gauss-Seidel over {STOP} s at h = 2^-10 s: "
          f"max |d theta| = {d_theta:.3e} rad, max |d x_dot| = {d_speed:.3e} m/s")
    assert 0 < d_theta < 0.01, d_theta


def test_a_parameter_set_equals_the_same_start_values_on_the_command_line(tmp_path):
    path = ssp("TwrLfbc")
    a, b = tmp_path / "ssp.csv", tmp_path / "pair.csv"
    twr("cosim", str(path), "--parameter-set", "bump-lfbc", "--stop", "3", "-o", str(a))
    twr("cosim", "--plant", str(FMU_DIR / "TwrPlant.fmu"), "--controller", str(FMU_DIR / "TwrLfbc.fmu"),
        "--set", "plant.M=45", "--set", "plant.I_p=1.3", "--set", "plant.l=0.19",
        "--set", "plant.terrain=bump", "--set", "controller.preset=chapter-4",
        "--v-ref", "0.5", "--stop", "3", "-o", str(b))
    assert a.read_bytes() == b.read_bytes()


def test_the_component_bindings_equal_the_whole_set_and_a_system_binding_wins(tmp_path):
    """The packed loop binds its default set on the components (the FMU's own names,
    `theta0`, in resources/<element>/<set>.ssv), where libcosim reads it; the run equals
    `--parameter-set <set>` (the whole set, hierarchical names `plant.theta0`) bit for
    bit. SSP 1.0: a binding at a higher level takes precedence, so a system-level binding
    added with another theta0 wins over the components'."""
    source = ssp("TwrLfbc")
    with zipfile.ZipFile(source) as z:
        members = {n: z.read(n) for n in z.namelist()}
    ssd = members["SystemStructure.ssd"].decode()
    assert ssd.index("<ssd:ParameterBindings>") > ssd.index("<ssd:Elements>"), "bound at system level"
    ssv = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
    name = "flat-lfbc"

    def names(text: bytes, prefix: str = "") -> dict:
        return {prefix + p.get("name"): etree.tostring(p[0]) for p in etree.fromstring(text).iter(f"{ssv}Parameter")}

    whole = names(members[f"resources/{name}.ssv"])
    parts = {**names(members[f"resources/plant/{name}.ssv"], "plant."),
             **names(members[f"resources/controller/{name}.ssv"], "controller.")}
    assert parts == whole

    def run(label: str, *args: str, extra: dict | None = None, text: str = ssd) -> bytes:
        path = tmp_path / f"{label}.ssp"
        with zipfile.ZipFile(path, "w") as z:
            for n, data in {**members, **(extra or {}), "SystemStructure.ssd": text.encode()}.items():
                z.writestr(n, data)
        out = tmp_path / f"{label}.csv"
        twr("cosim", str(path), *args, "--stop", "1", "-o", str(out))
        return out.read_bytes()

    reference = run("components")
    assert run("whole", "--parameter-set", name) == reference
    tree = etree.fromstring(members[f"resources/{name}.ssv"])
    for p in tree.iter(f"{ssv}Parameter"):
        if p.get("name") == "plant.theta0":
            p.find(f"{ssv}Real").set("value", "0.5")
    system_set = etree.tostring(tree, xml_declaration=True, encoding="UTF-8")
    head, tail = ssd.split("<ssd:Elements>", 1)
    with_system = (f'{head}<ssd:ParameterBindings><ssd:ParameterBinding source="resources/system.ssv"/>'
                   f'</ssd:ParameterBindings><ssd:Elements>{tail}')
    both = run("both", extra={"resources/system.ssv": system_set}, text=with_system)
    (tmp_path / "system.ssv").write_bytes(system_set)
    assert both == run("system-only", "--parameter-set", str(tmp_path / "system.ssv"))
    assert both != reference


def test_fmpy_runs_the_platform_loop_as_twr_cosim_jacobi(tmp_path):
    """The loop with the robot's hardware (plant, drive, controller, encoder, IMU; the
    hardware at its FMUs' start values, the IMU's noise from its seed) in fmpy's SSP
    master equals `twr cosim --scheme jacobi` bit for bit: five FMUs, fan-out
    connections, a generator in an FMU state, and the same numbers in both masters."""
    path = ssp("TwrLfbc", platform=True)
    system = read_ssd(str(path)).system
    assert [c.name for c in system.elements] == ["plant", "drive", "controller", "encoder", "imu"]
    name = "flat-lfbc"
    parameter_set = fmpy_parameter_set(path, name)
    out = tmp_path / "jacobi.csv"
    twr("cosim", str(path), "--parameter-set", name, "--scheme", "jacobi",
        "--stop", repr(STOP), "--step", repr(STEP), "-o", str(out))
    mine = read_csv(str(out))
    theirs = simulate_ssp(str(path), stop_time=STOP, step_size=STEP, parameter_set=parameter_set)
    compared = []
    # The plant's columns (fmpy records after its steps, before the exchange: the
    # hardware's direct-feedthrough outputs there still see the old inputs).
    for column in theirs.dtype.names[1:]:
        if column not in mine.dtype.names or not column.startswith("plant."):
            continue
        a, b = theirs[column], mine[column][1:]
        assert np.array_equal(a, b), f"{column}: fmpy and twr differ by up to {np.max(np.abs(a - b)):.3e}"
        compared.append(column)
    assert {"plant.theta", "plant.x_dot", "plant.omega_rel"} <= set(compared), compared
    noise = np.max(np.abs(mine["imu.theta_measured"] - mine["plant.theta"]))
    print(f"platform loop, fmpy = twr --scheme jacobi on {len(compared)} columns; IMU error up to {noise:.2e} rad")
    assert noise > 0, "the IMU added nothing"
