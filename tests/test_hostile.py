"""Hostile input for the twr command line: crafted FMU archives, hostile FMU binaries,
absurd sizes, hostile scenario files and signals; second round: library names of every
interface, counts that size work, results judged from non-finite numbers, SSP semantics and
nested archives, reports (JUnit, printed command lines), FMUs that hang, and the Model
Exchange and FMI 3.0 doors of `twr linearize`.

Everything is made here at test time from a packed FMU (zipfile) and two C files compiled
with cc (tests/hostile/): no binary blob is checked in. Each case runs twr in its own
process with an address-space and a CPU-time limit, TMPDIR pointing at an empty directory
of its own, and the working directory inside a sandbox. Every case asserts the exit code
(1 for a refused input, never a signal), the message, that nothing appeared in the
sandbox outside the output directory and that the temporary directory is left empty.
"""

import io
import os
import re
import resource
import shutil
import signal
import stat
import subprocess
import time
import warnings
import zipfile
from pathlib import Path

import pytest

from twr_support import FMU_DIR, ROOT, fmu, fmu3, twr_binary

TWR = str(twr_binary().resolve())
HOSTILE = ROOT / "tests" / "hostile"
MEMORY = 2 << 30  # bytes of address space per case
CPU_SECONDS = 60


class Sandbox:
    """A directory tree for one case: work/ (cwd and inputs), out/, tmp/ (TMPDIR)."""

    def __init__(self, root: Path):
        self.root = root
        self.work = root / "work"
        self.out = root / "out"
        self.tmp = root / "tmp"
        for d in (self.work, self.tmp):
            d.mkdir(parents=True)
        self.before = None

    def files(self) -> set:
        return {p.relative_to(self.root) for p in self.root.rglob("*") if not p.is_dir()}

    def run(self, *args, timeout=60, expect=1, words=(), allowed_out=True):
        """Runs twr; asserts the exit code, the words of the message and the sandbox."""
        self.before = self.files()

        def limits():
            resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))
            resource.setrlimit(resource.RLIMIT_CPU, (CPU_SECONDS, CPU_SECONDS))
            resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

        env = dict(os.environ, TMPDIR=str(self.tmp))
        started = time.monotonic()
        p = subprocess.run([TWR, *map(str, args)], cwd=self.work, env=env, capture_output=True,
                           text=True, errors="replace", timeout=timeout, preexec_fn=limits)
        p.seconds = time.monotonic() - started
        text = p.stdout + p.stderr
        assert p.returncode >= 0, f"killed by signal {-p.returncode}: {text}"
        assert p.returncode == expect, f"exit {p.returncode}, expected {expect}: {text}"
        for w in words:
            assert w in text, f"{w!r} not in: {text}"
        self.check_clean(allowed_out)
        return p

    def check_clean(self, allowed_out=True):
        new = self.files() - self.before
        outside = [f for f in new if not (allowed_out and f.parts[0] == "out")]
        assert not outside, f"written outside the output directory: {outside}"
        left = list(self.tmp.iterdir())
        assert not left, f"temporary files left: {left}"
        partial = [f for f in self.files() if f.name.startswith(".twr-partial")]
        assert not partial, f"partial files left: {partial}"


@pytest.fixture
def box(tmp_path):
    return Sandbox(tmp_path)


def entries(name: str) -> dict:
    with zipfile.ZipFile(fmu(name)) as z:
        return {i.filename: z.read(i) for i in z.infolist()}


def write_fmu(path: Path, files, compression=zipfile.ZIP_DEFLATED):
    """files: (name or ZipInfo, bytes) pairs, written in order (a repeated name is kept)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # zipfile warns about duplicate names
        with zipfile.ZipFile(path, "w", compression) as z:
            for name, data in files:
                z.writestr(name, data)
    return path


def special(name: str, mode: int) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    info.create_system = 3  # Unix: the mode is in the high 16 bits
    info.external_attr = mode << 16
    return info


PD_LIBRARY = "binaries/linux64/TwrPd.so"


def pd(box, replace: dict) -> Path:
    """TwrPd.fmu with entries replaced (name -> bytes)."""
    files = entries("TwrPd")
    files.update(replace)
    return write_fmu(box.work / "x.fmu", files.items())


def simulate(box, path, *extra, **kw):
    return box.run("simulate", path, "--stop", "0.01", "--out", box.out / "r.csv", *extra, **kw)


def cc(box, source: str, out: str, *defines) -> Path:
    if shutil.which("cc") is None:
        pytest.fail("no C compiler (cc): tools/test installs gcc")
    target = box.root / "build" / out
    target.parent.mkdir(exist_ok=True)
    subprocess.run(["cc", "-shared", "-fPIC", "-O1", *defines, "-o", str(target), str(HOSTILE / source)],
                   check=True, capture_output=True)
    return target


# ------------------------------------------------------------------ archive paths

def with_identifier(identifier: str) -> bytes:
    md = entries("TwrPd")["modelDescription.xml"].decode()
    return md.replace('modelIdentifier="TwrPd"', f'modelIdentifier="{identifier}"').encode()


@pytest.mark.parametrize("kind", ["absolute", "climbing"])
def test_a_model_identifier_that_is_a_path_never_loads_a_library(box, kind):
    # A library outside the archive that would leave a marker if it were ever loaded.
    marker = box.root / "LOADED"
    evil = cc(box, "evil_constructor.c", "evil.so", f'-DMARKER="{marker}"')
    identifier = str(evil.with_suffix("")) if kind == "absolute" else "../../../build/evil"
    path = pd(box, {"modelDescription.xml": with_identifier(identifier)})
    simulate(box, path, words=["is not a plain identifier", "refusing to load"])
    assert not marker.exists()


@pytest.mark.parametrize("name", ["/ABS/escaped.txt", "../../escaped.txt", "resources/../../escaped.txt"])
def test_entries_that_leave_the_archive_are_refused(box, name):
    name = name.replace("/ABS", str(box.root))
    files = list(entries("TwrPd").items()) + [(name, b"pwned")]
    path = write_fmu(box.work / "x.fmu", files)
    simulate(box, path, words=["leaves the archive"])
    assert not list(box.root.rglob("escaped.txt"))


@pytest.mark.parametrize("entry,target", [
    ("modelDescription.xml", "/dev/zero"),
    ("binaries/linux64/TwrPd.so", "/lib/x86_64-linux-gnu/libm.so.6"),
    ("resources/passwd", "/etc/passwd"),
])
def test_symlink_entries_are_refused(box, entry, target):
    files = [(k, v) for k, v in entries("TwrPd").items() if k != entry]
    files.append((special(entry, stat.S_IFLNK | 0o777), target.encode()))
    path = write_fmu(box.work / "x.fmu", files)
    simulate(box, path, words=["is a link or a device"])


def test_device_entries_are_refused(box):
    files = list(entries("TwrPd").items()) + [(special("resources/null", stat.S_IFCHR | 0o666), b"")]
    simulate(box, write_fmu(box.work / "x.fmu", files), words=["is a link or a device"])


def test_a_second_entry_of_one_name_is_refused(box):
    files = list(entries("TwrPd").items()) + [("modelDescription.xml", b"<evil/>")]
    simulate(box, write_fmu(box.work / "x.fmu", files), words=["a name is repeated", "duplicate entry"])


def test_a_zip_bomb_is_stopped_while_streaming(box):
    # 256 MiB of zeros in about 250 kB: refused after the first MiB, in well under a second.
    files = list(entries("TwrPd").items())
    path = box.work / "x.fmu"
    write_fmu(path, files)
    with zipfile.ZipFile(path, "a", zipfile.ZIP_DEFLATED) as z:
        with z.open("resources/zeros.bin", "w", force_zip64=True) as f:
            chunk = bytes(1 << 20)
            for _ in range(256):
                f.write(chunk)
    p = simulate(box, path, words=["zip bomb", "--max-ratio"])
    assert p.seconds < 10


def test_entry_count_and_sizes_are_limited_and_the_limits_can_be_raised(box):
    files = list(entries("TwrPd").items()) + [(f"resources/{i}", b"x") for i in range(30)]
    path = write_fmu(box.work / "x.fmu", files)
    simulate(box, path, "--max-entries", "20", words=["more than the 20 allowed", "--max-entries"])
    random = [("resources/noise.bin", os.urandom(2_000_000))]
    path = write_fmu(box.work / "y.fmu", list(entries("TwrPd").items()) + random)
    simulate(box, path, "--max-entry-bytes", "1000000", words=["allowed per entry", "--max-entry-bytes"])
    simulate(box, path, "--max-total-bytes", "1500000", words=["--max-total-bytes"])
    # With the default limits (generous for real FMUs) the same archive runs.
    simulate(box, path, expect=0)


@pytest.mark.parametrize("content", [b"hello", b"PK\x03\x04" + b"\0" * 100, "half"])
def test_what_is_not_a_zip_archive_says_so(box, content):
    if content == "half":
        content = fmu("TwrPd").read_bytes()[: fmu("TwrPd").stat().st_size // 2]
    path = box.work / "x.fmu"
    path.write_bytes(content)
    simulate(box, path, words=["not a zip archive"])


# ------------------------------------------------------------------ binaries

def test_a_truncated_library_is_an_error_not_a_sigbus(box):
    so = entries("TwrPd")[PD_LIBRARY]
    for keep in (len(so) // 3, len(so) - 4096, 100, 10):
        path = pd(box, {PD_LIBRARY: so[:keep]})
        simulate(box, path, words=["TwrPd.so"])


def test_a_library_that_is_not_elf_is_refused_before_dlopen(box):
    path = pd(box, {PD_LIBRARY: b"#!/bin/sh\necho pwned\n" * 10})
    simulate(box, path, words=["not an ELF file"])


HOSTILE_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="hostile" guid="{{hostile}}" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="hostile" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="{stop}" stepSize="{step}"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>
"""


def hostile_fmu(box, mode: int, stop="1", step="0.1") -> Path:
    so = cc(box, "hostile_fmu.c", f"hostile{mode}.so", f"-DHOSTILE_MODE={mode}").read_bytes()
    md = HOSTILE_MD.format(stop=stop, step=step).encode()
    return write_fmu(box.work / f"hostile{mode}.fmu",
                     [("modelDescription.xml", md), ("binaries/linux64/hostile.so", so)])


def test_a_hostile_logger_format_string_is_printed_as_text(box):
    # "%s %n" with no argument: the shim never hands the format to vsnprintf, prints %n
    # as text, reads a %s pointer through process_vm_readv (a bad one reads
    # "(bad pointer)") and caps widths: the run completes.
    path = hostile_fmu(box, 1)
    p = box.run("simulate", path, "--log", "--out", box.out / "r.csv", expect=0)
    text = p.stdout + p.stderr
    assert text.count("%n") == 2 and "unmapped: (bad pointer)" in text, text
    assert len(text) < 100_000, "a width of 999999999 was not honoured"


@pytest.mark.parametrize("mode,shown", [(2, "NaN"), (3, "1.000e300"), (4, "-5")])
def test_a_hostile_last_successful_time_is_refused(box, mode, shown):
    path = hostile_fmu(box, mode)
    simulate(box, path, words=["fmi2LastSuccessfulTime", shown, "cannot be used"])
    assert not (box.out / "r.csv").exists(), "no result that looks complete"


@pytest.mark.parametrize("stop,step,expect,words", [
    ("1", "0", 1, ["DefaultExperiment stepSize = 0"]),
    ("inf", "0.1", 1, ["DefaultExperiment stopTime = inf"]),
    ("nan", "0.1", 1, ["DefaultExperiment stopTime = NaN"]),
    ("-1", "0.1", 1, ["is not after the start time"]),
    # fmpy's rule doubles the step to at most 1000 steps: no endless loop, no huge table.
    ("1e300", "1e-300", 0, []),
])
def test_a_hostile_default_experiment_is_refused_or_bounded(box, stop, step, expect, words):
    path = hostile_fmu(box, 1, stop=stop, step=step)
    p = box.run("simulate", path, "--out", box.out / "r.csv", expect=expect, words=words)
    assert p.seconds < 10


# ------------------------------------------------------------------ sizes

@pytest.mark.parametrize("args,words", [
    (["--stop", "1e7", "--step", "1e-3"], ["communication steps", "--yes"]),
    (["--stop", "1", "--step", "1e-300"], ["too small"]),
    (["--stop", "inf"], ["must be finite"]),
    (["--stop", "1", "--step=-1"], ["not a positive number"]),
])
def test_runs_too_long_or_impossible_are_refused_before_any_work(box, args, words):
    p = box.run("simulate", fmu("TwrPlant"), *args, "--out", box.out / "r.csv", words=words)
    assert p.seconds < 5


REGION_SCENARIO = """title = "region"
controller = "TwrBaseline"
[[run]]
name = "base"
"""


def region(box, *args, **kw):
    scenario = box.work / "s.toml"
    scenario.write_text(REGION_SCENARIO)
    return box.run("region", scenario, "--fmu-dir", fmu("TwrPlant").parent, *args, **kw)


@pytest.mark.parametrize("x,y,words", [
    ("theta0:-1:1:2000", "theta_dot0:-1:1:1000", ["2000 × 1000", "points", "--yes"]),
    ("theta0:-1:1:100000", "theta_dot0:-1:1:10000", ["more than the", "--shard"]),
    ("theta0:-1:1:4294967296", "theta_dot0:-1:1:4294967296", ["more than the", "--shard"]),
    ("theta0:-1:1:10", "theta0:-1:1:10", ["same variable"]),
])
def test_region_grids_too_big_or_degenerate_are_refused(box, x, y, words):
    p = region(box, "--x", x, "--y", y, "--out", box.out, words=words)
    assert p.seconds < 5


def test_region_horizon_shorter_than_the_hold_is_refused(box):
    region(box, "--x", "theta0:-0.1:0.1:2", "--y", "theta_dot0:-0.1:0.1:2", "--horizon", "0.1",
           "--out", box.out, words=["shorter than the hold"])


def test_region_out_that_is_a_file_fails_before_the_sweep(box):
    (box.work / "taken").write_text("x")
    p = region(box, "--x", "theta0:-0.5:0.5:40", "--y", "theta_dot0:-1:1:40", "--out", box.work / "taken",
               words=["is a file"])
    assert p.seconds < 5


def test_region_merge_refuses_crafted_csvs(box):
    region(box, "--x", "theta0:-0.1:0.1:2", "--y", "theta_dot0:-0.1:0.1:2", "--horizon", "3",
           "--out", box.out, expect=0)
    good = (box.out / "region.csv").read_text()
    crafted = {
        "huge-grid": re.sub(r"(theta0:[^:\n]*:[^:\n]*:)2", r"\g<1>1000000000000", good, count=1),
        "nan-row": good + "NaN,NaN,converged,1\n",
        "garbage-row": good + "\x00\x01,,,\n",
        "off-grid": good + "0.37,0.0,converged,1\n",
        "negative-time": good.rstrip("\n").rsplit("\n", 1)[0] + "\n-0.1,-0.1,converged,-5\n",
    }
    for name, text in crafted.items():
        part = box.work / f"{name}.csv"
        part.write_text(text)
        p = box.run("region", "merge", part, "--out", box.out / f"merged-{name}.csv")
        assert "panicked" not in p.stderr, name
        assert not (box.out / f"merged-{name}.csv").exists()


# ------------------------------------------------------------------ scenario files and outputs

def run_scenario(box, text, expect=1, words=()):
    path = box.work / "s.toml"
    path.write_text(text)
    return box.run("run", path, "--fmu-dir", fmu("TwrPlant").parent, "--out", box.out, expect=expect,
                   words=words)


@pytest.mark.parametrize("name", ["../../x", "/tmp/x", "a/b", ".."])
def test_run_names_cannot_write_outside_out(box, name):
    text = f'title = "t"\ncontroller = "TwrPd"\nstop_time = 0.01\n[[run]]\nname = "{name}"\n'
    run_scenario(box, text, words=["cannot be a file name"])


def test_a_failing_run_does_not_stop_the_others(box):
    text = """title = "t"
controller = "TwrPd"
stop_time = 0.05
[[run]]
name = "good"
[[run]]
name = "bad"
plant = { x = 1.0 }
[[run]]
name = "also-good"
"""
    p = run_scenario(box, text, words=["failed", '"x" cannot be set', "1 run(s) or file(s) failed"])
    assert (box.out / "good.csv").is_file() and (box.out / "also-good.csv").is_file()
    assert not (box.out / "bad.csv").exists()
    assert "failed" in (box.out / "summary.md").read_text()


@pytest.mark.parametrize("table,words", [
    ('v_ref = { steps = [[2, 1], [1, 0]] }', ["s.toml:5", "increasing time"]),
    ('v_ref = { steps = [] }', ["s.toml:5", "at least one"]),
    ('v_ref = { steps = [[0, 1]], ramp = [0, 1, 0, 1] }', ["both `steps` and `ramp`"]),
    ('v_ref = { step = [[0, 1]] }', ["v_ref.step", "unknown key"]),
    ('plant = { M_deg = 43 }', ["s.toml:5", "`_deg` is for angles"]),
    ('stop_tme = 3', ["unknown field `stop_tme`", "stop_time"]),
])
def test_hostile_scenario_files_name_the_line(box, table, words):
    text = f'title = "t"\ncontroller = "TwrPd"\nstop_time = 0.01\n[[run]]\n{table}\n'
    run_scenario(box, text, words=words)


# ------------------------------------------------------------------ signals

@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_run_leaves_no_temporary_or_partial_file(box, sig):
    box.before = box.files()
    env = dict(os.environ, TMPDIR=str(box.tmp))
    p = subprocess.Popen([TWR, "simulate", str(fmu("TwrPlant")), "--stop", "2000", "--step", "1e-3", "--yes",
                          "--set", "stop_on_fall=false", "--out", str(box.out / "r.csv")],
                         cwd=box.work, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    # Wait until it has unpacked the FMU and started writing.
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not list(box.out.glob(".twr-partial*")):
        time.sleep(0.02)
    assert list(box.tmp.iterdir()), "the FMU is unpacked while it runs"
    p.send_signal(sig)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130, (p.returncode, err)
    assert b"interrupted" in err
    box.check_clean()
    assert not (box.out / "r.csv").exists()


def test_the_directory_of_a_killed_run_is_removed_by_the_next(box):
    env = dict(os.environ, TMPDIR=str(box.tmp))
    p = subprocess.Popen([TWR, "simulate", str(fmu("TwrPlant")), "--stop", "2000", "--step", "1e-3", "--yes",
                          "--set", "stop_on_fall=false", "--out", str(box.out / "r.csv")],
                         cwd=box.work, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not list(box.tmp.iterdir()):
        time.sleep(0.02)
    p.kill()
    p.wait(timeout=30)
    assert list(box.tmp.iterdir()), "SIGKILL cannot be handled: the directory stays"
    for partial in box.out.glob(".twr-partial*"):
        partial.unlink()  # SIGKILL leaves the partial CSV too (not under the final name)
    simulate(box, fmu("TwrPd"), expect=0)


# ================================================================== second round

# ------------------------------------------------------------------ every library name

def with_entry(source: Path, name: str, edit) -> dict:
    with zipfile.ZipFile(source) as z:
        files = {i.filename: z.read(i) for i in z.infolist()}
    files[name] = edit(files[name].decode()).encode()
    return files


@pytest.mark.parametrize("standard", ["2.0", "3.0"])
@pytest.mark.parametrize("command", ["linearize", "verify"])
def test_a_model_exchange_identifier_that_is_a_path_never_loads_a_library(box, standard, command):
    marker = box.root / "LOADED"
    evil = str(cc(box, "evil_constructor.c", "evil.so", f'-DMARKER="{marker}"').with_suffix(""))
    source = fmu("TwrPlant") if standard == "2.0" else fmu3("TwrPlant")

    def edit(md):
        at = md.index("<ModelExchange")
        return md[:at] + md[at:].replace('modelIdentifier="TwrPlant"', f'modelIdentifier="{evil}"', 1)

    path = write_fmu(box.work / "x.fmu", with_entry(source, "modelDescription.xml", edit).items())
    box.run(command, path, words=["is not a plain identifier", "refusing to load"])
    assert not marker.exists(), "the library named by the Model Exchange identifier was loaded"


# ------------------------------------------------------------------ counts that size work

def test_verify_counts_are_bounded_before_any_work(box):
    p = box.run("verify", fmu("TwrPd"), "--cases", "1000000000",
                words=["--cases 1000000000: more than the 10000000 allowed"])
    assert p.seconds < 5
    for key, value, words in [("cases", 1_000_000_000, "[experiment] cases = 1000000000"),
                              ("segments", 1_000_000_000, "[experiment] segments = 1000000000")]:
        laws = box.work / f"{key}.toml"
        laws.write_text(f"[experiment]\n{key} = {value}\n")
        p = box.run("verify", fmu("TwrPd"), "--laws", laws, words=[words, "allowed"])
        assert p.seconds < 5


def test_thread_pools_are_bounded_with_the_flag_named(box):
    p = region(box, "--x", "theta0:-0.1:0.1:2", "--y", "theta_dot0:-0.1:0.1:2", "--threads", "100000",
               "--out", box.out, words=["--threads 100000: more than the 1024 worker threads allowed"])
    assert p.seconds < 5


# ------------------------------------------------------------------ judged from non-finite numbers

HOSTILE_ME_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="hostile" guid="{hostile}" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="hostile" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="hostile" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="local" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="2" causality="local" variability="continuous" initial="calculated"><Real derivative="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies=""/></Outputs>
    <Derivatives><Unknown index="3" dependencies="2"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>
"""


def hostile_me_fmu(box, mode: int) -> Path:
    so = cc(box, "hostile_fmu.c", f"hostile{mode}.so", f"-DHOSTILE_MODE={mode}").read_bytes()
    return write_fmu(box.work / f"hostile{mode}.fmu",
                     [("modelDescription.xml", HOSTILE_ME_MD.encode()), ("binaries/linux64/hostile.so", so)])


@pytest.mark.parametrize("mode,words", [
    (5, ["der(x) = NaN", "not a finite number"]),
    (6, ["no equilibrium near the start", "der(x) = 10000000"]),
])
@pytest.mark.parametrize("differences", [False, True])
def test_linearize_never_reports_an_equilibrium_that_is_not_one(box, mode, words, differences):
    extra = ["--finite-differences"] if differences else []
    p = box.run("linearize", hostile_me_fmu(box, mode), "--at", "equilibrium", *extra, words=words)
    assert "linearized" not in p.stdout


def test_linearize_warns_when_directional_derivatives_disagree_with_differences(box):
    p = box.run("linearize", hostile_me_fmu(box, 8), expect=0,
                words=["twr: warning: the FMU's directional derivative of der(x) along x is -1.000000e1",
                       "central differences give -1.000000e0"])


def test_linearize_takes_fmi3_fmus(box):
    p = box.run("linearize", fmu3("TwrPlant"), "--at", "equilibrium", "--set", "terrain=incline",
                "--set", "slope_deg=3", "--set", "preset=chapter-4", expect=0,
                words=["ModelExchange, fmi3GetDirectionalDerivative"])
    assert "warning" not in p.stderr


# ------------------------------------------------------------------ SSP semantics

def ssp_files(name="TwrPlant-TwrPd") -> dict:
    with zipfile.ZipFile(FMU_DIR / f"{name}.ssp") as z:
        return {i.filename: z.read(i) for i in z.infolist()}


def cosim_ssp(box, files, *extra, stop="0.02", **kw):
    path = write_fmu(box.work / "x.ssp", files.items(), zipfile.ZIP_STORED)
    return box.run("cosim", path, "--stop", stop, "-o", box.out / "r.csv", *extra, **kw)


def edit_ssd(files, edit):
    files = dict(files)
    files["SystemStructure.ssd"] = edit(files["SystemStructure.ssd"].decode()).encode()
    return files


def test_an_ssp_input_with_two_sources_is_refused(box):
    def edit(ssd):
        first = re.search(r'<ssd:Connection startElement="plant" startConnector="(\w+)" endElement="controller" endConnector="(\w+)"/>', ssd)
        extra = first.group(0).replace(f'startConnector="{first.group(1)}"', 'startConnector="x"')
        return ssd.replace(first.group(0), first.group(0) + extra)
    cosim_ssp(box, edit_ssd(ssp_files(), edit), words=["is driven by two connections"])


def test_ssp_components_of_one_name_are_refused(box):
    cosim_ssp(box, edit_ssd(ssp_files(), lambda s: s.replace('name="controller"', 'name="plant"', 1)),
              words=['two components are named "plant"'])


def test_an_ssp_connection_between_different_units_is_refused(box):
    # The master passes values unconverted: x [m] into T [N.m] is refused, both named.
    # (An output into its own component's input of the same unit is a warning: the
    # wiring test of tools/tests/cosim_master.rs.)
    def edit(ssd):
        return re.sub(r'startElement="controller" startConnector="T" endElement="plant"',
                      'startElement="plant" startConnector="x" endElement="plant"', ssd)
    cosim_ssp(box, edit_ssd(ssp_files(), edit), words=["plant.x -> plant.T", "joins an output in m to an input in N.m"])


def ssv_with(files, set_name, parameter, element):
    files = dict(files)
    key = f"resources/{set_name}.ssv"
    text = files[key].decode()
    text = re.sub(rf'(<ssv:Parameter name="{re.escape(parameter)}">)\s*<ssv:Real [^>]*/>', rf'\g<1>{element}', text)
    assert element in text, text[:400]
    files[key] = text.encode()
    return files


def first_set(files) -> str:
    ssd = files["SystemStructure.ssd"].decode()
    return re.search(r'ParameterBinding [^>]*source="resources/([^"]+)\.ssv"', ssd).group(1)


def test_ssv_values_in_other_units_are_converted_or_refused(box):
    files = ssp_files()
    # The plant's part of the bound set (the FMU's own names).
    name = first_set(files)
    assert name.startswith("plant/"), name
    rad = ssv_with(files, name, "theta0", '<ssv:Real value="0.17453292519943295" unit="rad"/>')
    deg = ssv_with(files, name, "theta0", '<ssv:Real value="10" unit="deg"/>')
    import csv

    def first_theta():
        with open(box.out / "r.csv", newline="") as f:
            return float(next(csv.DictReader(f))["plant.theta"])

    cosim_ssp(box, rad, expect=0)
    in_rad = first_theta()
    cosim_ssp(box, deg, expect=0)
    assert abs(first_theta() - in_rad) < 1e-15, (first_theta(), in_rad)
    furlong = ssv_with(files, name, "theta0", '<ssv:Real value="10" unit="furlong"/>')
    cosim_ssp(box, furlong, words=['unit "furlong"', "refused, not taken as \"rad\""])


def test_the_ssp_start_time_is_honoured(box):
    def edit(ssd):
        ssd, n = re.subn(r"<ssd:DefaultExperiment[^>]*?(/>|>.*?</ssd:DefaultExperiment>)", "", ssd, flags=re.S)
        assert n == 1, ssd
        return ssd.replace("</ssd:SystemStructureDescription>",
                           '<ssd:DefaultExperiment startTime="2" stopTime="2.01"/></ssd:SystemStructureDescription>')
    box.run("cosim", write_fmu(box.work / "x.ssp", edit_ssd(ssp_files(), edit).items(), zipfile.ZIP_STORED),
            "-o", box.out / "r.csv", expect=0)
    rows = (box.out / "r.csv").read_text().splitlines()
    assert float(rows[1].split(",")[0]) == 2.0 and abs(float(rows[-1].split(",")[0]) - 2.01) < 1e-12


def test_an_ssp_naming_one_fmu_many_times_unpacks_it_once_within_the_whole_limits(box):
    files = ssp_files()
    ssd = files["SystemStructure.ssd"].decode()
    component = re.search(r'<ssd:Component name="controller"[^>]*?(/>|>.*?</ssd:Component>)', ssd, re.S).group(0)
    copies = "".join(component.replace('name="controller"', f'name="extra{i}"') for i in range(200))
    files["SystemStructure.ssd"] = ssd.replace(component, component + copies).encode()
    size = sum(len(v) for v in files.values())
    # Unpacked once per distinct source, the whole stays within 3 times the archive.
    p = cosim_ssp(box, files, "--max-total-bytes", str(3 * size), "--max-ratio", "3", expect=0)
    assert p.seconds < 30
    # The limits hold for the SSP and the FMUs inside it together.
    cosim_ssp(box, files, "--max-total-bytes", str(int(1.5 * size)),
              words=["with the archives it is part of", "--max-total-bytes"])


# ------------------------------------------------------------------ reports

def test_the_junit_report_is_well_formed_whatever_a_law_says(box):
    import xml.etree.ElementTree as ET
    laws = box.work / "laws.toml"
    laws.write_text('[[law]]\nname = "evil]]></failure><x a=\\"1\\">\\u0001\\u001b"\n'
                    'description = "]]><!-- </testcase> & \\u0007"\nbound = "T"\nmax = -1e300\ntolerance = 0\n')
    report = box.out / "junit.xml"
    box.out.mkdir()
    p = box.run("verify", fmu("TwrPd"), "--laws", laws, "--cases", "2", "--junit", report,
                words=["FAIL"])
    tree = ET.parse(report)
    failed = [c for c in tree.iter("testcase") if c.find("failure") is not None]
    assert len(failed) == 1 and failed[0].get("name").startswith("evil]]></failure>")
    assert "]]><!-- </testcase> &" in failed[0].find("failure").text


def test_the_printed_reproduction_is_one_command_that_runs_nothing_else(box):
    hostile = box.work / "';touch PWNED;'.fmu"
    shutil.copy(fmu("TwrPd"), hostile)
    laws = box.work / "laws.toml"
    laws.write_text('[[law]]\nname = "never"\nbound = "T"\nmax = -1e300\ntolerance = 0\n')
    p = box.run("verify", hostile, "--laws", laws, "--cases", "2")
    line = next(l for l in p.stdout.splitlines() if "reproduce:" in l).split("reproduce:", 1)[1].strip()
    env = dict(os.environ, PATH=f"{Path(TWR).parent}:{os.environ['PATH']}", TMPDIR=str(box.tmp))
    again = subprocess.run(["sh", "-c", line], cwd=box.work, env=env, capture_output=True, text=True, timeout=60)
    assert again.returncode == 1 and "FAIL never" in again.stdout, again.stdout + again.stderr
    assert not (box.work / "PWNED").exists(), "the pasted line ran another command"


# ------------------------------------------------------------------ an FMU that hangs

def test_a_step_that_never_returns_is_stopped_with_its_law_case_and_call(box):
    path = hostile_fmu(box, 7)
    box.out.mkdir()
    report = box.out / "junit.xml"
    p = box.run("verify", path, "--timeout", "1", "--junit", report, timeout=60,
                words=["fmi2DoStep did not return within", "(law `", ", case ", "raise --timeout"])
    assert p.seconds < 20
    import xml.etree.ElementTree as ET
    error = next(ET.parse(report).iter("error"))
    assert "fmi2DoStep" in error.get("message")


# ------------------------------------------------------------------ the first round's leftovers

def test_a_huge_parameter_is_blamed_on_itself(box):
    p = simulate(box, fmu("TwrPlant"), "--set", "M=1e300", words=["`M` = 1e300", "do not fit together", "of a size the model can compute with"])
    assert "`N`" not in p.stderr


def test_an_axis_whose_span_overflows_says_so(box):
    region(box, "--x", "theta0:-1e308:1e308:3", "--y", "theta_dot0:-1:1:2", "--out", box.out,
           words=["MAX - MIN = inf is not a finite number"])
