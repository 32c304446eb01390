"""The PEP 517 backend of the twr package: maturin, after the packed FMUs are copied in.

`pip install tools/python` (from a clone) builds the FMUs and packs them with `twr pack`
(cargo, release, portable when cargo-zigbuild is installed), copies the archives into
`python/twr/fmus/` (FMI 2.0) and `python/twr/fmus/fmi3/` (FMI 3.0) and lets maturin build
the wheel, so `twr.fmu_path("TwrPlant")` works wherever the wheel is installed.
TWR_FMU_DIR=DIR takes the archives from DIR (a `twr pack` output) instead of packing.
"""

import os
import pathlib
import shutil
import subprocess

import maturin

HERE = pathlib.Path(__file__).resolve().parent.parent
WORKSPACE = HERE.parent.parent
BUNDLE = HERE / "python" / "twr" / "fmus"


def _packed_dir():
    given = os.environ.get("TWR_FMU_DIR")
    if given:
        return pathlib.Path(given)
    out = WORKSPACE / "target" / "python-fmus"
    subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "twr-tools", "--",
         "-q", "pack", "--build", "--profile", "release", "--out", str(out)],
        cwd=WORKSPACE, check=True)
    return out


def _bundle():
    packed = _packed_dir()
    shutil.rmtree(BUNDLE, ignore_errors=True)
    for sub in ["", "fmi3"]:
        fmus = sorted((packed / sub).glob("*.fmu"))
        if not fmus:
            raise RuntimeError(f"no packed FMU in {packed / sub} (run `twr pack`)")
        (BUNDLE / sub).mkdir(parents=True, exist_ok=True)
        for fmu in fmus:
            shutil.copy2(fmu, BUNDLE / sub / fmu.name)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    _bundle()
    return maturin.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    _bundle()
    return maturin.build_editable(wheel_directory, config_settings, metadata_directory)


build_sdist = maturin.build_sdist
get_requires_for_build_wheel = maturin.get_requires_for_build_wheel
get_requires_for_build_editable = maturin.get_requires_for_build_editable
get_requires_for_build_sdist = maturin.get_requires_for_build_sdist
prepare_metadata_for_build_wheel = maturin.prepare_metadata_for_build_wheel
prepare_metadata_for_build_editable = maturin.prepare_metadata_for_build_editable
