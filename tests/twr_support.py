"""What the Python cross-checks share: where the packed FMUs and the twr binary are, and
the FMU list, taken from `twr list` (the registry): a test parametrised over it covers a
new FMU by construction and fails if its archive is missing.

FMUs: target/fmu (the FMI 3.0 archives in its fmi3/), or $TWR_FMU_DIR. The twr binary:
$TWR_BIN, else the newer of target/release/twr and target/debug/twr. Build and pack first:
    cargo run --release -p twr-tools -- pack --build
"""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FMU_DIR = Path(os.environ.get("TWR_FMU_DIR", ROOT / "target" / "fmu"))
BUILD_HINT = "build and pack them: cargo run --release -p twr-tools -- pack --build"


def twr_binary() -> Path:
    if "TWR_BIN" in os.environ:
        return Path(os.environ["TWR_BIN"])
    candidates = [p for p in (ROOT / "target" / "release" / "twr", ROOT / "target" / "debug" / "twr") if p.is_file()]
    if not candidates:
        raise RuntimeError("no twr binary in target/release or target/debug (cargo build --release -p twr-tools)")
    return max(candidates, key=lambda p: p.stat().st_mtime)


def registered() -> list:
    """(modelIdentifier, kind) of `twr list`, in its order (kind: plant, controller or
    hardware)."""
    run = subprocess.run([str(twr_binary()), "list", "--tsv"], capture_output=True, text=True, timeout=60, check=True)
    return [(fields[0], fields[3]) for fields in (line.split("\t") for line in run.stdout.splitlines() if line)]


FMU_IDS = [i for i, _ in registered()]
CONTROLLER_IDS = [i for i, kind in registered() if kind == "controller"]
HARDWARE_IDS = [i for i, kind in registered() if kind == "hardware"]


def fmu(name: str) -> Path:
    """The packed archive of FMU `name`; a test fails if it is missing."""
    path = FMU_DIR / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} not found; {BUILD_HINT}")
    return path


def fmu3(name: str) -> Path:
    """The FMI 3.0 archive of FMU `name` (`twr pack` writes it to <out>/fmi3/); a test fails
    if it is missing."""
    path = FMU_DIR / "fmi3" / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} not found; {BUILD_HINT}")
    return path


def cargo_example(package: str, example: str, override: str) -> Path:
    """The release build of a workspace example (built here once per call; cargo is quick
    when it is up to date), or the binary `$<override>` names. A failed build fails the test."""
    if override in os.environ:
        path = Path(os.environ[override])
        if not path.is_file():
            pytest.fail(f"{override}={path} is not a file")
        return path
    cargo = shutil.which("cargo") or str(Path.home() / ".cargo" / "bin" / "cargo")
    command = [cargo, "build", "--release", "-q", "-p", package, "--example", example]
    try:
        build = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=1800)
    except (OSError, subprocess.TimeoutExpired) as e:
        pytest.fail(f"{' '.join(command)} could not run: {e}")
    if build.returncode != 0:
        pytest.fail(f"{' '.join(command)} failed:\n{build.stdout}{build.stderr}")
    path = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "examples" / example
    if not path.is_file():
        pytest.fail(f"the build succeeded but {path} does not exist")
    return path


def twr(*args: str) -> None:
    """Runs the twr binary; a non-zero exit fails the test with its stderr."""
    run = subprocess.run([str(twr_binary()), *args], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr


def ssp(controller: str, platform: bool = False) -> Path:
    """The packed closed loop of TwrPlant and `controller` (with `platform`, the loop with
    the robot's hardware); a test fails if it is missing."""
    path = FMU_DIR / (f"TwrPlant-{controller}-platform.ssp" if platform else f"TwrPlant-{controller}.ssp")
    if not path.is_file():
        pytest.fail(f"{path} not found; {BUILD_HINT}")
    return path
