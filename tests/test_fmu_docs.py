"""Each packed FMU's documentation as a user sees it: opened in a real headless browser
(Debian's chromium), the page renders with the robot figure (its pixels are on the
screenshot), every link and image inside the archive resolves (index.html, model.html,
robot.svg, the licences), and the copy-paste fmpy example runs as printed.

The browser: $TWR_CHROMIUM, else chromium / chromium-browser on PATH (tools/test
installs Debian's chromium).
"""

import html
import os
import re
import shutil
import subprocess
import sys
import zipfile
from html.parser import HTMLParser
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from twr_support import FMU_IDS, HARDWARE_IDS, fmu

# The body's colour in robot.svg (#2ca02c).
BODY_GREEN = np.array([0x2C, 0xA0, 0x2C]) / 255.0


def chromium() -> str:
    for candidate in (os.environ.get("TWR_CHROMIUM"), "chromium", "chromium-browser"):
        if candidate and shutil.which(candidate):
            return shutil.which(candidate)
    pytest.fail("no chromium: install Debian's chromium (apt-get install chromium) or set TWR_CHROMIUM")


class Links(HTMLParser):
    """The href and src attributes of a page."""

    def __init__(self):
        super().__init__()
        self.targets = []
        self.ids = set()

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("href", "src") and value:
                self.targets.append(value)
            if name == "id":
                self.ids.add(value)


def unpack(fmu_id: str, into: Path) -> Path:
    with zipfile.ZipFile(fmu(fmu_id)) as z:
        z.extractall(into)
    return into / "documentation"


@pytest.mark.parametrize("fmu_id", FMU_IDS)
def test_links_inside_the_archive_resolve(fmu_id, tmp_path):
    docs = unpack(fmu_id, tmp_path)
    for page in ("index.html", "model.html"):
        parser = Links()
        parser.feed((docs / page).read_text(encoding="utf-8"))
        assert parser.targets, page
        for target in parser.targets:
            assert "://" not in target, f"{page}: external link {target}"
            path, _, fragment = target.partition("#")
            if path:
                assert (docs / path).is_file(), f"{page}: broken link {target}"
            if fragment and not path:
                assert fragment in parser.ids, f"{page}: no anchor #{fragment}"
    index = (docs / "index.html").read_text(encoding="utf-8")
    for section in ("Sign conventions", "Closed loop", "Example (fmpy)", "Model", "Variables", "Error messages"):
        assert f"<h2>{section}</h2>" in index, section
    assert "<h2>" in (docs / "model.html").read_text(encoding="utf-8"), "MODEL.md rendered"


@pytest.mark.parametrize("fmu_id", FMU_IDS)
def test_the_page_renders_with_the_figure_in_chromium(fmu_id, tmp_path):
    docs = unpack(fmu_id, tmp_path / "fmu")
    shots = {}
    for page in ("index.html", "model.html"):
        shot = tmp_path / f"{page}.png"
        run = subprocess.run(
            [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             f"--user-data-dir={tmp_path / 'profile'}", "--window-size=1200,1400",
             f"--screenshot={shot}", (docs / page).as_uri()],
            capture_output=True, text=True, timeout=120)
        assert run.returncode == 0 and shot.is_file(), run.stderr
        shots[page] = matplotlib.image.imread(str(shot))[..., :3]
    # The figure sits near the top of the index: its green body is on the screenshot.
    green = np.all(np.abs(shots["index.html"] - BODY_GREEN) < 0.03, axis=-1).sum()
    assert green > 300, f"{fmu_id}: the robot figure did not render ({green} body pixels)"
    # The model page renders text: a good share of dark pixels.
    dark = (shots["model.html"].mean(axis=-1) < 0.5).mean()
    assert dark > 0.01, f"model.html looks blank ({dark:.4f} dark)"


@pytest.mark.parametrize("fmu_id", FMU_IDS)
def test_the_fmpy_example_runs_as_printed(fmu_id, tmp_path):
    with zipfile.ZipFile(fmu(fmu_id)) as z:
        page = z.read("documentation/index.html").decode()
    code = html.unescape(re.search(r'<pre class="fmpy-example">(.*?)</pre>', page, re.S).group(1))
    for other in FMU_IDS:
        shutil.copy(fmu(other), tmp_path / f"{other}.fmu")
    script = tmp_path / "example.py"
    script.write_text(code)
    run = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    if fmu_id == "TwrPlant":
        assert re.search(r"reached the ground at t = 0\.\d+ s", run.stdout), run.stdout
    elif fmu_id in HARDWARE_IDS:
        # The part alone, its inputs held: two finite outputs after 1 s.
        found = re.search(rf"{fmu_id} after 1 s: \w+ = (-?[\d.]+), \w+ = (-?[\d.]+)", run.stdout)
        assert found, run.stdout
    else:
        theta = float(re.search(r"theta = (-?[\d.]+) rad after 5 s", run.stdout).group(1))
        assert abs(theta) < 0.01, f"{fmu_id} did not balance from 5 deg: {run.stdout}"
