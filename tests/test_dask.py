"""twr.dask.region on a dask.distributed LocalCluster of 2 worker processes: the same
bits as `twr region` (2 axes) and as the study computed on one machine (any axes, random
robots), a zarr store that resumes, and a worker killed mid-run that loses nothing.

See twr_support.py for the FMUs and twr; the twr package must be installed.
"""

import os
import signal
import threading
import time

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")
zarr = pytest.importorskip("zarr")

import twr  # noqa: E402
import twr.dask  # noqa: E402
from twr_support import FMU_DIR, ROOT, twr_binary  # noqa: E402

SCENARIO = str(ROOT / "tools" / "scenarios" / "thesis-regions.toml")


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as c:
            yield c


def same_bits(a, b) -> bool:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def assert_same(ds, ref):
    assert ds["verdict"].dims == ref["verdict"].dims
    assert (ds["verdict"].values == ref["verdict"].values).all()
    assert same_bits(ds["t_end"].values, ref["t_end"].values)
    assert (ds["verdict"].values != twr.NOT_COMPUTED).all()


def test_two_axes_equal_twr_region(client, tmp_path):
    """The verdicts and end times of the CLI's CSV, read back exactly."""
    import subprocess
    x, y, run = "theta0_deg:-70:70:9", "theta_dot0:-4:4:7", "flat-baseline-table-2-1"
    subprocess.run([str(twr_binary()), "-q", "region", SCENARIO, "--run", run, "--x", x, "--y", y,
                    "--fmu-dir", str(FMU_DIR), "-o", str(tmp_path), "--threads", "2"],
                   check=True, timeout=300)
    lines = [r for r in (tmp_path / "region.csv").read_text().splitlines() if not r.startswith("#")]
    words = [r.split(",")[2] for r in lines[1:]]
    ends = [float(r.split(",")[3]) for r in lines[1:]]
    ds = twr.dask.region(client, SCENARIO, [x, y], run, chunk_size=5, progress=False,
                         fmu_dir=FMU_DIR)
    flat = ds["verdict"].values.reshape(-1, order="F")
    assert [twr.VERDICTS[c] for c in flat] == words
    assert same_bits(ds["t_end"].values.reshape(-1, order="F"), ends)
    assert ds.attrs["chunks"] == 13 and ds.attrs["simulated"] > 0


def test_four_axes_with_robots_equal_one_machine(client):
    axes = ["theta0_deg:-40:40:4", "robots:3:0.2:11", "x_dot0:-0.5:0.5:2", "theta_dot0:-2:2:3"]
    run, short = "flat-lfbc-table-2-1", dict(horizon=3.0, hold=0.5, fmu_dir=FMU_DIR)
    local = twr.Study(SCENARIO, axes, run, **short).compute(threads=2)
    ds = twr.dask.region(client, SCENARIO, axes, run, chunk_size=7, progress=False, **short)
    assert ds["verdict"].shape == (4, 3, 2, 3)
    assert_same(ds, local)
    assert same_bits(ds["M"].values, local["M"].values)


PLATFORM = """
title = "baseline on the platform"
preset = "table-2-1"
controller = "TwrBaseline"
[imu]
pitch_noise_density = 2e-3
[[run]]
name = "platform"
"""


def test_noise_seeds_on_dask_equal_one_machine_and_give_rates(client, tmp_path):
    """A Monte Carlo study over the IMU's seeds (the loop with the robot's hardware) on
    the cluster: the same bits as on one machine, and per start the success rate with
    its Wilson interval (1 deg holds on every seed; 40 deg is beyond the drive)."""
    scenario = tmp_path / "platform.toml"
    scenario.write_text(PLATFORM)
    axes = ["theta0_deg:1:40:3", "seeds:6:1"]
    short = dict(horizon=3.0, certified_stop=False, fmu_dir=FMU_DIR)
    local = twr.Study(str(scenario), axes, **short).compute(threads=2)
    ds = twr.dask.region(client, str(scenario), axes, chunk_size=5, progress=False, **short)
    assert_same(ds, local)
    assert len(set(ds["imu_seed"].values.tolist())) == 6
    rates = twr.success_rate(ds)
    assert rates.attrs["n"] == 6
    assert rates["rate"].dims == ("theta0_deg",)
    assert float(rates["rate"][0]) == 1.0 and float(rates["rate"][-1]) == 0.0
    assert (rates["low"] <= rates["rate"]).all() and (rates["rate"] <= rates["high"]).all()
    assert 0.5 < float(rates["low"][0]) and float(rates["high"][-1]) < 0.5
    with pytest.raises(twr.TwrError, match="no dimension"):
        twr.success_rate(ds, over="robot")


def test_a_store_resumes_with_the_chunks_not_done(client, tmp_path):
    axes, run = ["theta0_deg:-60:60:6", "theta_dot0:-3:3:5"], "flat-lfbc-table-2-1"
    store = str(tmp_path / "study.zarr")
    study = twr.Study(SCENARIO, axes, run, fmu_dir=FMU_DIR)
    # A run that stopped after chunks 0 and 3 of 5: computed as the tasks do.
    twr.dask._open_group(store, study, 6, resume=True)
    for i in (0, 3):
        a, b = twr.dask.chunk_ranges(study.points, 6)[i]
        twr.dask._compute_chunk(study.spec, i, a, b, store)
    partial = twr.dask.open_store(store, SCENARIO, run, fmu_dir=FMU_DIR)
    assert (partial["verdict"].values == twr.NOT_COMPUTED).sum() == 30 - 12
    ds = twr.dask.region(client, SCENARIO, axes, run, chunk_size=6, store=store, progress=False,
                         fmu_dir=FMU_DIR)
    assert ds.attrs["chunks"] == 5 and ds.attrs["chunks_computed"] == 3
    assert_same(ds, study.compute())
    # Done: nothing left to compute; another study is refused.
    again = twr.dask.region(client, SCENARIO, axes, run, chunk_size=6, store=store, progress=False,
                            fmu_dir=FMU_DIR)
    assert again.attrs["chunks_computed"] == 0
    assert_same(again, ds)
    with pytest.raises(twr.TwrError, match="holds another study"):
        twr.dask.region(client, SCENARIO, axes, "flat-baseline-table-2-1", chunk_size=6,
                        store=store, progress=False, fmu_dir=FMU_DIR)
    with pytest.raises(twr.TwrError, match="resume=True"):
        twr.dask.region(client, SCENARIO, axes, run, chunk_size=6, store=store, resume=False,
                        progress=False, fmu_dir=FMU_DIR)
    # The same run name and axes in another scenario (the run's robot limited to 1.911 N m):
    # another study, refused, not served the old verdicts.
    other = tmp_path / "other.toml"
    other.write_text(open(SCENARIO).read().replace(
        'name = "flat-lfbc-table-2-1"\npreset = "table-2-1"\ncontroller = "TwrLfbc"\n',
        'name = "flat-lfbc-table-2-1"\npreset = "table-2-1"\ncontroller = "TwrLfbc"\n'
        'plant = { T_max = 1.911 }\n', 1))
    assert open(other).read() != open(SCENARIO).read()
    with pytest.raises(twr.TwrError, match="holds another study"):
        twr.dask.region(client, str(other), axes, run, chunk_size=6, store=store, progress=False,
                        fmu_dir=FMU_DIR)
    # A chunk's data lost from a finished store: found by its checksum, read as not
    # computed, and computed again on resume.
    lost = next(p for p in (tmp_path / "study.zarr" / "verdict").rglob("*") if p.is_file() and p.name == "2")
    lost.unlink()
    with pytest.warns(UserWarning, match="do not match their checksum"):
        damaged = twr.dask.open_store(store, SCENARIO, run, fmu_dir=FMU_DIR)
    assert damaged.attrs["damaged_chunks"] == 1
    assert (damaged["verdict"].values == twr.NOT_COMPUTED).sum() == 6
    with pytest.warns(UserWarning, match="computed again"):
        mended = twr.dask.region(client, SCENARIO, axes, run, chunk_size=6, store=store,
                                 progress=False, fmu_dir=FMU_DIR)
    assert mended.attrs["chunks_computed"] == 1
    assert_same(mended, ds)


def test_a_worker_killed_mid_run_loses_nothing(tmp_path):
    """SIGKILL to one of the two worker processes once the first chunks are done: Dask
    re-runs its tasks (the nanny restarts it), the store ends complete, equal bit for bit
    to the study on one machine, with each chunk's steps counted once."""
    axes = ["theta0_deg:-10:10:24", "theta_dot0:-0.5:0.5:10"]
    run = "flat-baseline-table-2-1"
    options = dict(certified_stop=False, horizon=4.0, hold=0.5, fmu_dir=FMU_DIR)
    study = twr.Study(SCENARIO, axes, run, **options)
    store = str(tmp_path / "killed.zarr")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        result, failure = {}, []

        def sweep():
            try:
                result["ds"] = twr.dask.region(client, SCENARIO, axes, run, chunk_size=6,
                                               store=store, progress=False, **options)
            except BaseException as e:  # noqa: BLE001 - reported below
                failure.append(e)

        worker = threading.Thread(target=sweep)
        worker.start()
        deadline = time.monotonic() + 120
        done = 0
        while time.monotonic() < deadline and worker.is_alive():
            try:
                done = int(zarr.open_group(store, mode="r")["done"][:].sum())
            except Exception:  # the store is being created
                done = 0
            if done >= 3:
                break
            time.sleep(0.02)
        assert worker.is_alive() and 3 <= done < 40, f"{done} of 40 chunks done before the kill"
        pids = client.run(os.getpid)
        victim = sorted(pids)[0]
        processing = client.processing()
        os.kill(pids[victim], signal.SIGKILL)
        worker.join(timeout=300)
        assert not worker.is_alive() and not failure, failure
        # The victim was busy with a chunk when it died.
        assert processing.get(victim), processing
    ds = result["ds"]
    assert ds.attrs["chunks"] == 40
    codes, t_end, _, steps = study.spec.evaluate(0, study.points, 2)
    assert_same(ds, study.dataset(np.frombuffer(codes, np.uint8), np.frombuffer(t_end, "<f8")))
    assert ds.attrs["steps"] == steps


def test_the_command_line_form(tmp_path):
    """`python -m twr.dask local ...` (the documented `twr region --dask`): its netCDF file
    holds the study of one machine."""
    import subprocess
    import sys
    import xarray as xr
    out = tmp_path / "study.nc"
    axes = ["theta0_deg:-50:50:5", "x_dot0:-0.5:0.5:3"]
    run = subprocess.run(
        [sys.executable, "-m", "twr.dask", "local", SCENARIO, "--run", "flat-lfbc-table-2-1",
         "--axis", axes[0], "--axis", axes[1], "--chunk-size", "4", "--out", str(out)],
        capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "15 points:" in run.stdout and f"wrote {out}" in run.stdout
    with xr.open_dataset(out) as ds:
        local = twr.Study(SCENARIO, axes, "flat-lfbc-table-2-1").compute()
        assert_same(ds.load(), local)
        assert ds.attrs["run"] == "flat-lfbc-table-2-1"


def test_another_client_in_the_process_changes_nothing(client):
    """as_completed and progress take the current client: with a second one (of another
    cluster) created after it, the call must still use, and finish on, the client it was
    given (it waited for ever before)."""
    result = {}
    with distributed.LocalCluster(n_workers=1, processes=False, dashboard_address=":0") as cl, \
            distributed.Client(cl) as other:
        assert distributed.get_client() is other
        call = threading.Thread(target=lambda: result.update(ds=twr.dask.region(
            client, SCENARIO, ["theta0_deg:-30:30:3"], "flat-lfbc-table-2-1", chunk_size=1,
            progress=True, fmu_dir=FMU_DIR)), daemon=True)
        call.start()
        call.join(timeout=120)
        assert not call.is_alive(), "twr.dask.region did not finish with a second client"
    local = twr.Study(SCENARIO, ["theta0_deg:-30:30:3"], "flat-lfbc-table-2-1",
                      fmu_dir=FMU_DIR).compute()
    assert_same(result["ds"], local)
