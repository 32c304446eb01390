"""What the Python cross-checks share: where the packed FMUs and the twr binary are, and
the FMU list, taken from `twr list` (the registry): a test parametrised over it covers a
new FMU by construction and fails if its archive is missing.

FMUs: target/fmu, or $TWR_FMU_DIR. The twr binary: $TWR_BIN, else the newer of
target/release/twr and target/debug/twr. Build and pack first:
    cargo run --release -p twr-tools -- pack --build
"""

import os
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


def registered_ids() -> list:
    """The modelIdentifiers of `twr list`, in its order."""
    run = subprocess.run([str(twr_binary()), "list", "--tsv"], capture_output=True, text=True, timeout=60, check=True)
    return [line.split("\t")[0] for line in run.stdout.splitlines() if line]


FMU_IDS = registered_ids()


def fmu(name: str) -> Path:
    """The packed archive of FMU `name`; a test fails if it is missing."""
    path = FMU_DIR / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} not found; {BUILD_HINT}")
    return path
