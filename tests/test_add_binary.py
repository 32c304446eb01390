"""`twr pack --add-binary PLATFORM=FILE`: libraries built on other machines (Windows,
macOS) go into the FMU they are named after, checked first. Windows and macOS libraries
cannot be built from Rust here (no standard library for those targets), so the test builds
stand-ins with zig's C compiler (the `ziglang` package of the test venv): shared libraries
of the right format that export the FMI 2.0 function names read from the standard's
header (the copy fmpy ships), and others that miss one, have the wrong format or word
size. fmpy then reads the archive's platforms and validates it.
"""

import re
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import supported_platforms
from fmpy.validation import validate_fmu

import fmpy
from twr_support import twr_binary

HEADER = Path(fmpy.__file__).parent / "c-code" / "fmi2Functions.h"
FUNCTIONS = re.findall(r"#define (fmi2\w+)\s+fmi2FullName", HEADER.read_text())
TARGETS = {
    "win64": "x86_64-windows-gnu",
    "win32": "x86-windows-gnu",
    "darwin64": "x86_64-macos",
    "darwin64-arm": "aarch64-macos",
    "linux64": "x86_64-linux-gnu",
}


def stub(tmp_path, target, name, functions=FUNCTIONS):
    """A shared library for `target` exporting `functions` (no libc: -nostdlib)."""
    source = tmp_path / f"{name}.{target}.c"
    body = ["#ifdef _WIN32", "#define EXPORT __declspec(dllexport)", "int __stdcall DllMainCRTStartup(void *m, unsigned r, void *p) { return 1; }", "#else", '#define EXPORT __attribute__((visibility("default")))', "#endif"]
    body += [f"EXPORT int {f}(void) {{ return 0; }}" for f in functions]
    source.write_text("\n".join(body) + "\n")
    folder = tmp_path / target
    folder.mkdir(exist_ok=True)
    out = folder / name
    run = subprocess.run([sys.executable, "-m", "ziglang", "cc", "-target", TARGETS[target], "-shared", "-nostdlib", "-o", str(out), str(source)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    return out


def universal(tmp_path, name, slices):
    """A universal (fat) Mach-O library of `slices` (lipo's layout: 4 KiB-aligned)."""
    cpu = {"darwin64": 0x01000007, "darwin64-arm": 0x0100000C}
    header, body, offset = struct.pack(">II", 0xCAFEBABE, len(slices)), b"", 4096
    for target, path in slices:
        data = path.read_bytes()
        header += struct.pack(">iiIII", cpu[target], 3 if target == "darwin64" else 0, offset, len(data), 12)
        body += data + b"\0" * (-len(data) % 4096)
        offset += len(data) + (-len(data) % 4096)
    out = tmp_path / "fat" / name
    out.parent.mkdir(exist_ok=True)
    out.write_bytes(header + b"\0" * (4096 - len(header)) + body)
    return out


def pack(out, *binaries):
    args = [str(twr_binary()), "pack", "--profile", "release", "-o", str(out)]
    for b in binaries:
        args += ["--add-binary", b]
    return subprocess.run(args, capture_output=True, text=True, timeout=600)


def test_the_stand_ins_export_the_standards_functions():
    assert len(FUNCTIONS) == 44 and "fmi2DoStep" in FUNCTIONS and "fmi2GetDerivatives" in FUNCTIONS


def test_windows_and_universal_macos_libraries_go_into_their_fmus(tmp_path):
    plant_mac = universal(tmp_path, "TwrPlant.dylib", [(t, stub(tmp_path, t, "TwrPlant.dylib")) for t in ("darwin64", "darwin64-arm")])
    run = pack(tmp_path / "fmu", f"win64={stub(tmp_path, 'win64', 'TwrPlant.dll')}", f"darwin64={plant_mac}", f"win32={stub(tmp_path, 'win32', 'TwrLfbc.dll')}")
    assert run.returncode == 0, run.stderr
    plant, lfbc = tmp_path / "fmu" / "TwrPlant.fmu", tmp_path / "fmu" / "TwrLfbc.fmu"
    assert sorted(supported_platforms(str(plant))) == ["darwin64", "linux64", "win64"]
    assert sorted(supported_platforms(str(lfbc))) == ["linux64", "win32"]
    with zipfile.ZipFile(plant) as z:
        assert z.read("binaries/darwin64/TwrPlant.dylib") == plant_mac.read_bytes()
    # Still a valid FMU, and the closed loops packed after carry the added binaries.
    assert validate_fmu(str(plant)) == []
    with zipfile.ZipFile(tmp_path / "fmu" / "TwrPlant-TwrLfbc.ssp") as ssp:
        inner = tmp_path / "inner.fmu"
        inner.write_bytes(ssp.read("resources/TwrLfbc.fmu"))
    assert sorted(supported_platforms(str(inner))) == ["linux64", "win32"]


@pytest.mark.parametrize(
    "case, expected",
    [
        ("windows64", "`windows64` is not a platform folder of FMI 2.0 (one of: win32, win64, linux32, linux64, darwin32, darwin64)"),
        ("elf-as-win64", "a Elf file, but win64 needs a Pe shared library"),
        ("win32-as-win64", "built for I386, but win64 holds [X86_64]"),
        ("no-do-step", "does not export 1 of the FMI 2.0 functions TwrLfbc needs: fmi2DoStep"),
        ("plant-without-model-exchange", "does not export 10 of the FMI 2.0 functions TwrPlant needs: fmi2EnterEventMode"),
        ("unknown-id", "no packed FMU has the model identifier `TwrNobody`"),
        ("wrong-extension", "a darwin64 library is named <modelIdentifier>.dylib"),
        ("linux64-twice", "already has a linux64 binary"),
    ],
)
def test_a_library_that_does_not_fit_is_refused_with_the_reason(tmp_path, case, expected):
    cs_only = [f for f in FUNCTIONS if not re.match(r"fmi2(EnterEventMode|NewDiscreteStates|EnterContinuousTimeMode|CompletedIntegratorStep|SetTime|SetContinuousStates|GetDerivatives|GetEventIndicators|GetContinuousStates|GetNominalsOfContinuousStates)$", f)]
    assert len(cs_only) == 34
    arg = {
        "windows64": lambda: f"windows64={tmp_path / 'TwrPlant.dll'}",
        "elf-as-win64": lambda: f"win64={stub(tmp_path, 'linux64', 'TwrPlant.dll')}",
        "win32-as-win64": lambda: f"win64={stub(tmp_path, 'win32', 'TwrPlant.dll')}",
        "no-do-step": lambda: f"win64={stub(tmp_path, 'win64', 'TwrLfbc.dll', [f for f in FUNCTIONS if f != 'fmi2DoStep'])}",
        "plant-without-model-exchange": lambda: f"win64={stub(tmp_path, 'win64', 'TwrPlant.dll', cs_only)}",
        "unknown-id": lambda: f"win64={stub(tmp_path, 'win64', 'TwrNobody.dll')}",
        "wrong-extension": lambda: f"darwin64={stub(tmp_path, 'darwin64', 'TwrPlant.dll')}",
        "linux64-twice": lambda: f"linux64={stub(tmp_path, 'linux64', 'TwrPlant.so')}",
    }[case]()
    run = pack(tmp_path / "fmu", arg)
    assert run.returncode != 0
    assert expected in run.stderr, run.stderr
    # Nothing half-written is left beside the archives.
    assert not list((tmp_path / "fmu").glob("*.partial")) if (tmp_path / "fmu").exists() else True
