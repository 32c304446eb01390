"""twr: the two-wheeled robot's FMUs from Python.

The same library as the ``twr`` command line, without a subprocess: the numbers are the
same bits as ``twr simulate``, ``twr cosim`` and ``twr region`` write.

- :func:`simulate` runs one FMU (FMI 2.0 or 3.0 Co-Simulation), :func:`cosim` a plant
  and a controller in closed loop; both return a numpy structured array, one float64
  field per CSV column (``time`` first; booleans as 0/1, enumerations as their number).
- :func:`region` is ``twr region``: a 2-D map as an ``xarray.Dataset``.
- :class:`Study` is any grid (any number of axes, random robots as an axis), computed by
  index ranges; :func:`twr.dask.region` spreads it over a Dask cluster.
- :func:`fmu_path` gives the packed FMUs bundled in this package, :func:`scenario` the
  thesis' scenario files (``tools/scenarios``); wherever a scenario file is taken, the
  name of a packaged one (``"thesis-regions"``) will do, from any directory.

Units are SI unless an axis says ``_deg``. While Rust runs the GIL is released and
Ctrl-C interrupts the call (``KeyboardInterrupt``); errors raise :class:`TwrError` with
the command line's message.
"""

from __future__ import annotations

import math
import os
import pathlib
import warnings
from typing import Iterable, Mapping, Sequence, Union

import numpy as np

from . import _twr
from ._twr import StudySpec, TwrError

__all__ = [
    "NOT_COMPUTED", "VERDICTS", "Study", "TwrError", "Trajectory", "Z95", "converged", "cosim", "fmu_dir",
    "fmu_path", "region", "scenario", "scenarios", "simulate", "success_rate", "to_netcdf",
]

#: The verdict words; a point's verdict code is the position of its word.
VERDICTS: tuple = tuple(_twr.verdicts())
#: The code of a point not computed (yet, or in another shard).
NOT_COMPUTED = 255

PathLike = Union[str, "os.PathLike[str]"]
_BUNDLE = pathlib.Path(__file__).resolve().parent / "fmus"
_SCENARIOS = pathlib.Path(__file__).resolve().parent / "scenarios"
# A study without fmu_dir opens the FMUs of the package of the process computing it.
_twr.set_bundle_dir(str(_BUNDLE))


def fmu_dir(fmi: int = 2) -> pathlib.Path:
    """The folder of the packed FMUs bundled in this package (FMI 2.0 or 3.0)."""
    if fmi not in (2, 3):
        raise TwrError(f"fmi={fmi!r}: choose 2 or 3")
    return _BUNDLE if fmi == 2 else _BUNDLE / "fmi3"


def fmu_path(name: str, fmi: int = 2) -> pathlib.Path:
    """The bundled ``.fmu`` of model identifier ``name`` (``TwrPlant``, ``TwrLfbc``, ...)."""
    path = fmu_dir(fmi) / f"{name}.fmu"
    if not path.is_file():
        have = sorted(p.stem for p in fmu_dir(fmi).glob("*.fmu"))
        raise TwrError(f"no bundled FMU {name!r} for FMI {fmi}.0 (bundled: "
                       f"{', '.join(have) or 'none: this package was built without them'})")
    return path


def scenarios() -> list:
    """The names of the scenario files packaged with twr (``tools/scenarios``: the thesis'
    figures and the demo), sorted: each is a file stem, as :func:`scenario` takes it."""
    return sorted(p.stem for p in _SCENARIOS.glob("*.toml"))


def scenario(name: str) -> str:
    """The path of the packaged scenario file ``name`` (``"thesis-regions"``, ``"ch4-lfbc"``)."""
    have = scenarios()
    if name not in have:
        raise TwrError(f"no packaged scenario {name!r} (packaged: "
                       f"{', '.join(have) or 'none: this package was built without them'})")
    return str(_SCENARIOS / f"{name}.toml")


def _scenario(path: PathLike) -> str:
    """A scenario file: an existing file as given, else a packaged scenario by name. A bare
    word that is neither is refused with the packaged names; a path is left to the reader's
    message."""
    text = os.fspath(path)
    if os.path.exists(text) or os.sep in text or text.endswith(".toml"):
        return text
    try:
        return scenario(text)
    except TwrError as e:
        raise TwrError(f"no scenario file {text!r} here, and {e}") from None


def _fmu(fmu: PathLike) -> str:
    """A path, or the model identifier of a bundled FMU."""
    text = os.fspath(fmu)
    if os.path.exists(text) or os.sep in text or text.endswith(".fmu"):
        return text
    return str(fmu_path(text))


def _text(value) -> str:
    """A start value as ``--set`` reads it (floats in their shortest exact form)."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def _pairs(values: Mapping | Iterable | None) -> list:
    if values is None:
        return []
    items = values.items() if isinstance(values, Mapping) else values
    return [(str(name), _text(value)) for name, value in items]


class Trajectory(np.ndarray):
    """A structured array of recorded rows; ``ended`` says why the run stopped and
    ``warnings`` holds the non-fatal remarks (also issued as Python warnings)."""

    ended: str = ""
    warnings: tuple = ()

    def __array_finalize__(self, obj):
        if obj is not None:
            self.ended = getattr(obj, "ended", "")
            self.warnings = getattr(obj, "warnings", ())


def _trajectory(recorded) -> Trajectory:
    names, data, ended, remarks = recorded
    flat = np.frombuffer(data, dtype="<f8")
    rows = flat.reshape(-1, len(names)) if names else flat.reshape(0, 0)
    dtype = np.dtype([(name, "<f8") for name in names])
    out = np.ascontiguousarray(rows).view(dtype).reshape(-1).view(Trajectory)
    out.ended = ended
    out.warnings = tuple(remarks)
    for remark in remarks:
        warnings.warn(remark, stacklevel=3)
    return out


def simulate(fmu: PathLike, start_values: Mapping | None = None, stop_time: float | None = None,
             step: float | None = None, *, start_time: float | None = None,
             tolerance: float | None = None, input: np.ndarray | None = None,
             logging: bool = False, yes: bool = False) -> Trajectory:
    """``twr simulate FMU``: one FMU (FMI 2.0 or 3.0 Co-Simulation) on fmpy's fixed-step
    grid; every output recorded at every communication point.

    ``start_values`` maps variable names to values (``theta0_deg`` sets ``theta0`` in
    degrees); ``stop_time`` and ``step`` default to the FMU's DefaultExperiment;
    ``input`` is a structured array with ``time`` first and one field per input, as
    fmpy's ``simulate_fmu`` takes it.
    """
    table = None
    if input is not None:
        names = list(input.dtype.names or ())
        if not names or names[0] != "time":
            raise TwrError("the input must be a structured array with 'time' as its first field")
        table = ([float(t) for t in input["time"]], names[1:],
                 [[float(v) for v in input[n]] for n in names[1:]])
    return _trajectory(_twr.simulate(
        _fmu(fmu), _pairs(start_values), start_time, stop_time, step, tolerance, table,
        logging, yes))


def cosim(plant: PathLike = "TwrPlant", controller: PathLike = "TwrLfbc", *,
          plant_start: Mapping | None = None, controller_start: Mapping | None = None,
          connections: Mapping | Sequence | None = None, v_ref: float | None = None,
          scheme: str = "gauss-seidel", stop_time: float | None = None,
          step: float = 1e-3, yes: bool = False) -> Trajectory:
    """``twr cosim --plant P --controller C``: the closed loop, inputs wired to the
    outputs of the same name (plus ``connections``, ``{"plant.theta": "controller.theta"}``),
    the controller's ``v_ref`` held at ``v_ref`` (0); fields ``time``, ``plant.*``,
    ``controller.*``. ``plant``/``controller``: a path, or a bundled FMU's name.
    ``scheme``: ``gauss-seidel``, ``jacobi`` (fmpy's SSP master), ``libcosim`` or
    ``fmucontainer`` (those masters' order: one exchange before the first step, then
    Jacobi; libcosim's on whole nanoseconds).
    """
    conn = connections.items() if isinstance(connections, Mapping) else (connections or [])
    return _trajectory(_twr.cosim(
        _fmu(plant), _fmu(controller), _pairs(plant_start), _pairs(controller_start),
        [(str(a), str(b)) for a, b in conn], v_ref, scheme, stop_time, step, yes))


def _verdict_attrs() -> dict:
    """CF-convention flag attributes of the verdict codes."""
    return {
        "flag_values": np.arange(len(VERDICTS), dtype=np.uint8),
        "flag_meanings": " ".join(v.replace("-", "_") for v in VERDICTS),
        "_FillValue_meaning": f"{NOT_COMPUTED}: not computed",
        "long_name": "verdict of the closed-loop run from this point",
    }


def _criterion(kind, horizon, tol_theta_deg, tol_rate, tol_speed, hold, certified_stop,
               prove=False) -> dict:
    """The criterion options as the Rust side takes them (twr region's names)."""
    return {"kind": str(kind), "horizon": float(horizon), "tol_theta_deg": float(tol_theta_deg),
            "tol_rate": float(tol_rate), "tol_speed": float(tol_speed), "hold": float(hold),
            "certified_stop": bool(certified_stop), "prove": bool(prove)}


def region(scenario: PathLike, x: str, y: str, run: str | None = None, *,
           criterion: str = "pitch", horizon: float = 10.0, tol_theta_deg: float = 1.0,
           tol_rate: float = 0.05, tol_speed: float = 0.05, hold: float = 1.0,
           certified_stop: bool = True, prove: bool = False, shard: str | None = None,
           step: float | None = None, threads: int | None = None,
           fmu_dir: PathLike | None = None, yes: bool = False, as_dataset: bool = True):
    """``twr region SCENARIO --x X --y Y``: the map as an ``xarray.Dataset`` with
    ``verdict`` (codes into :data:`VERDICTS`; :data:`NOT_COMPUTED` outside the shard) and
    ``t_end`` [s] over the two axes, the header in ``attrs`` and the CLI's CSV text in
    ``attrs["csv"]``. ``scenario``: a file, or a packaged scenario's name (:func:`scenarios`).
    ``as_dataset=False``: a dict of numpy arrays instead.
    ``prove=True``: the certified set proven by interval arithmetic (``twr region
    --prove``), only the proven level stopping points.
    """
    folder = os.fspath(fmu_dir) if fmu_dir is not None else str(globals()["fmu_dir"]())
    r = _twr.region(_scenario(scenario), x, y, folder,
                    _criterion(criterion, horizon, tol_theta_deg, tol_rate, tol_speed, hold,
                               certified_stop, prove), run, shard, step, threads, yes)
    (xname, xunit, xlabel, xs), (yname, yunit, ylabel, ys) = r["x"], r["y"]
    nx, ny = len(xs), len(ys)
    verdict = np.full(nx * ny, NOT_COMPUTED, dtype=np.uint8)
    t_end = np.full(nx * ny, math.nan)
    index = np.asarray(r["index"], dtype=np.int64)
    verdict[index] = np.frombuffer(r["verdict"], dtype=np.uint8)
    t_end[index] = np.frombuffer(r["t_end"], dtype="<f8")
    attrs = {k: r[k] for k in ("run", "controller", "criterion", "csv")}
    attrs.update({k: r[k] for k in ("certified_level", "certificate_note") if r[k] is not None})
    attrs["shard"] = f"{r['shard'][0]}/{r['shard'][1]}"
    shape = (nx, ny)
    if not as_dataset:
        return {xname: np.asarray(xs), yname: np.asarray(ys),
                "verdict": verdict.reshape(shape, order="F"),
                "t_end": t_end.reshape(shape, order="F"), "attrs": attrs}
    import xarray as xr
    dims = (xname, yname)
    return xr.Dataset(
        {"verdict": (dims, verdict.reshape(shape, order="F"), _verdict_attrs()),
         "t_end": (dims, t_end.reshape(shape, order="F"),
                   {"units": "s", "long_name": "instant of the verdict"})},
        coords={xname: (xname, np.asarray(xs), {"units": xunit, "long_name": xlabel}),
                yname: (yname, np.asarray(ys), {"units": yunit, "long_name": ylabel})},
        attrs=attrs)


class Study:
    """A region study over any grid: ``axes`` are ``VAR:MIN:MAX:N`` (``theta0``,
    ``theta_dot0``, ``x_dot0``, ``x0``, ``v_ref``, ``slope``; ``_deg`` for angles) or
    ``robots:N:SPREAD:SEED`` (N random robots: the plant's ``M``, ``I_p`` and ``l`` each
    scaled by a factor uniform in 1 ± SPREAD; the controller keeps its design) or
    ``seeds:N:SEED`` (N noise seeds of the IMU, for a run with the robot's hardware:
    ``hardware = true`` or a ``drive``/``imu``/``encoder`` table in the scenario; the
    success rate over them is :func:`success_rate`). Points
    are numbered over the Cartesian product with the first axis fastest (a 2-D study
    numbers them as ``twr region``); each point is a pure function of its number, so
    any range can be computed anywhere, again, and the pieces join bit for bit.

    ``scenario``: a file, or a packaged scenario's name (:func:`scenarios`), read here (a
    Dask worker gets its text). The criterion arguments are ``twr region``'s. ``fmu_dir``
    defaults to the bundled FMUs of the process that computes (on a cluster: of the twr
    installed on each worker).
    """

    def __init__(self, scenario: PathLike, axes: Sequence[str], run: str | None = None, *,
                 criterion: str = "pitch", horizon: float = 10.0, tol_theta_deg: float = 1.0,
                 tol_rate: float = 0.05, tol_speed: float = 0.05, hold: float = 1.0,
                 certified_stop: bool = True, prove: bool = False, step: float | None = None,
                 fmu_dir: PathLike | None = None):
        path = pathlib.Path(_scenario(scenario))
        try:
            text = path.read_text()
        except OSError as e:
            raise TwrError(f"cannot read the scenario file {path}: {e.strerror}") from None
        folder = os.fspath(fmu_dir) if fmu_dir is not None else None
        self.spec = StudySpec(text, str(path), [str(a) for a in axes],
                              _criterion(criterion, horizon, tol_theta_deg, tol_rate, tol_speed,
                                         hold, certified_stop, prove), folder, run, step)

    @property
    def points(self) -> int:
        """Number of points."""
        return self.spec.points

    @property
    def shape(self) -> tuple:
        """Points per axis."""
        return tuple(self.spec.shape)

    def evaluate(self, start: int, stop: int, threads: int | None = None):
        """The points ``start..stop``: ``(verdict codes uint8, t_end float64 [s])``."""
        codes, t_end, _, _ = self.spec.evaluate(start, stop, threads)
        return np.frombuffer(codes, dtype=np.uint8), np.frombuffer(t_end, dtype="<f8")

    def compute(self, threads: int | None = None, chunk: int = 1_000_000):
        """Every point on this machine (``threads``: default every core), as a Dataset."""
        verdict = np.empty(self.points, dtype=np.uint8)
        t_end = np.empty(self.points)
        for a in range(0, self.points, chunk):
            b = min(a + chunk, self.points)
            verdict[a:b], t_end[a:b] = self.evaluate(a, b, threads)
        return self.dataset(verdict, t_end)

    def dataset(self, verdict: np.ndarray, t_end: np.ndarray, attrs: dict | None = None):
        """The flat results (by point number) as an ``xarray.Dataset`` over the axes;
        robots get the coordinates ``M``, ``I_p``, ``l`` [SI] of each sample."""
        import xarray as xr
        coords, dims = {}, []
        for c in self.spec.coords():
            name = c["name"]
            dims.append(name)
            coords[name] = (name, np.asarray(c["values"]),
                            {"units": c["unit"], "long_name": c["label"]})
            if "seeds" in c:
                coords["imu_seed"] = (name, np.asarray(c["seeds"], dtype=np.int32),
                                      {"long_name": "the IMU's seed of each sample"})
            for p, factors in c.get("factors", {}).items():
                coords[p] = (name, c["nominal"][p] * np.asarray(factors),
                             {"long_name": f"sampled plant {p} (nominal {c['nominal'][p]!r})"})
        shape = self.shape
        meta = {"run": self.spec.run, "controller": self.spec.controller,
                "criterion": self.spec.criterion, "axes": " ".join(self.spec.dims)}
        if self.spec.certified_level is not None:
            meta["certified_level"] = self.spec.certified_level
        if self.spec.certificate_note is not None:
            meta["certificate_note"] = self.spec.certificate_note
        meta.update(attrs or {})
        return xr.Dataset(
            {"verdict": (dims, np.asarray(verdict).reshape(shape, order="F"), _verdict_attrs()),
             "t_end": (dims, np.asarray(t_end).reshape(shape, order="F"),
                       {"units": "s", "long_name": "instant of the verdict"})},
            coords=coords, attrs=meta)


def converged(ds) -> "object":
    """Where the verdict is converged or certified (a boolean DataArray)."""
    codes = [VERDICTS.index("converged"), VERDICTS.index("certified")]
    return ds["verdict"].isin(codes)


Z95 = 1.959963984540054
"""The standard normal quantile of a two-sided 95 % interval."""


def success_rate(ds, over: str = "seed", z: float = Z95):
    """The success probability over the dimension ``over`` (``seed``: the noise seeds,
    or ``robot``) at every point of the others: a Dataset of ``rate`` (converged or
    certified, of ``n``), ``successes``, ``n`` and the Wilson score interval ``low``,
    ``high`` at the normal quantile ``z`` (95 % by default)."""
    import xarray as xr
    if over not in ds.dims:
        raise TwrError(f"success_rate: the study has no dimension {over!r} (dimensions: {list(ds.dims)})")
    ok = converged(ds)
    successes = ok.sum(over)
    n = ok.sizes[over]
    flat = successes.values.ravel().tolist()
    low, high = _twr.wilson_interval(flat, [n] * len(flat), z)
    shape = successes.shape
    out = xr.Dataset({
        "successes": successes,
        "rate": successes / n,
        "low": (successes.dims, np.asarray(low).reshape(shape)),
        "high": (successes.dims, np.asarray(high).reshape(shape)),
    })
    out.attrs.update(ds.attrs, n=n, confidence=f"Wilson score interval, z = {z}")
    return out


def to_netcdf(ds, path: PathLike) -> str:
    """Writes a map or study Dataset to a netCDF file; returns the engine used. netCDF-4
    (netCDF4, or h5netcdf with h5py) keeps the uint8 verdict codes; netCDF-3 (scipy, the
    fallback) has no unsigned bytes nor 64-bit integers: the codes are stored as int16
    there (255, not computed, stays 255) and large integer attributes as floats."""
    import importlib.util
    if importlib.util.find_spec("netCDF4"):
        engine = "netcdf4"
    elif importlib.util.find_spec("h5netcdf") and importlib.util.find_spec("h5py"):
        engine = "h5netcdf"
    else:
        engine = "scipy"
    if engine == "scipy":
        ds = ds.copy()
        ds["verdict"] = ds["verdict"].astype("int16")
        ds["verdict"].attrs["flag_values"] = np.asarray(ds["verdict"].attrs["flag_values"], "int16")
        for key, value in list(ds.attrs.items()):
            if isinstance(value, (int, np.integer)) and not -2**31 <= value < 2**31:
                ds.attrs[key] = float(value)
    ds.to_netcdf(os.fspath(path), engine=engine)
    return engine
