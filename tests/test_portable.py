"""The packed release FMUs are portable and small: built with cargo-zigbuild against
glibc 2.17 (manylinux2014), so no symbol they import is versioned above GLIBC_2.17;
stripped (no debug sections in the archive), with the debug information beside the
archive (`<id>.so.debug`, named by the library's .gnu_debuglink). Read with binutils'
readelf, not with our own ELF code.
"""

import re
import shutil
import subprocess
import zipfile

import pytest

from twr_support import FMU_DIR, FMU_IDS, fmu

BASELINE = (2, 17)
READELF = shutil.which("readelf")


def library(name, tmp_path):
    with zipfile.ZipFile(fmu(name)) as z:
        data = z.read(f"binaries/linux64/{name}.so")
    path = tmp_path / f"{name}.so"
    path.write_bytes(data)
    return path


def readelf(*args):
    run = subprocess.run([READELF, "--wide", *map(str, args)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    return run.stdout


@pytest.mark.skipif(READELF is None, reason="readelf (binutils) is not installed")
@pytest.mark.parametrize("name", FMU_IDS)
def test_no_glibc_symbol_newer_than_2_17(name, tmp_path):
    versions = {tuple(map(int, v.split("."))) for v in re.findall(r"GLIBC_(\d+\.\d+(?:\.\d+)?)", readelf("-V", library(name, tmp_path)))}
    assert versions, "no GLIBC version needed at all: not a glibc-linked library?"
    assert max(versions) <= BASELINE, f"{name} needs GLIBC_{'.'.join(map(str, max(versions)))}"


@pytest.mark.skipif(READELF is None, reason="readelf (binutils) is not installed")
@pytest.mark.parametrize("name", FMU_IDS)
def test_stripped_with_the_debug_information_beside_the_archive(name, tmp_path):
    so = library(name, tmp_path)
    sections = readelf("-S", so)
    assert ".debug_info" not in sections and ".symtab" not in sections
    assert ".gnu_debuglink" in sections
    assert so.stat().st_size < 2_000_000, f"{so.stat().st_size} bytes"
    debug = FMU_DIR / f"{name}.so.debug"
    assert debug.is_file(), f"{debug} is missing"
    assert ".debug_info" in readelf("-S", debug)
    # The link names that file.
    link = subprocess.run(["objcopy", "--dump-section", f".gnu_debuglink={tmp_path / 'link'}", str(so)], capture_output=True)
    assert link.returncode == 0, link.stderr
    assert (tmp_path / "link").read_bytes().split(b"\0")[0] == debug.name.encode()
