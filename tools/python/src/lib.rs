//! `twr._twr`: the Rust side of the `twr` Python package (see `python/twr/__init__.py`).
//!
//! Every call runs the same library code as the `twr` command line (so the numbers are
//! the same bits), on a thread of its own with the GIL released; the calling thread
//! looks for Ctrl-C every 50 ms and stops the work when it comes. Errors raise
//! `twr.TwrError` with the command line's message.
//!
//! Arrays cross as little-endian bytes (`numpy.frombuffer` on the Python side): no
//! numpy build dependency, one copy.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock, mpsc};
use std::time::Duration;

use anyhow::{Context, Result, anyhow, bail};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};
use twr_common::limits;
use twr_cosim::InputTable;
use twr_cosim::cosim::{ComponentSpec, CosimSpec, Scheme, cosimulate_to};
use twr_cosim::simulate::{SimulationOptions, simulate_to, start_value_arg};
use twr_cosim::trajectory::RowSink;
use twr_import::OpenedFmu;
use twr_studies::region::{
    self, Criterion, CriterionOptions, Dimension, Grid, Kind, RegionOptions, Study, StudySetup,
    Verdict, grid::SAMPLED_PARAMETERS,
};
use twr_studies::scenario::{Run, ScenarioFile};

pyo3::create_exception!(
    _twr,
    TwrError,
    pyo3::exceptions::PyRuntimeError,
    "An error of twr; the message is the one the twr command line prints."
);

fn error(e: anyhow::Error) -> PyErr {
    TwrError::new_err(format!("{e:#}"))
}

/// Runs `work` on a thread of its own with the GIL released. Every 50 ms the calling
/// thread takes the GIL back to look for a signal; on one (Ctrl-C) it sets the flag
/// `work` watches, waits for it to stop and raises the signal's exception.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> Result<T> + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let (tx, mut rx) = mpsc::channel();
        let flag = &cancel;
        scope.spawn(move || {
            let _ = tx.send(catch_unwind(AssertUnwindSafe(|| work(flag))));
        });
        loop {
            // The receiver is Send but not Sync: it goes into the GIL-free closure and back.
            let (got, back) = py.detach(move || (rx.recv_timeout(Duration::from_millis(50)), rx));
            rx = back;
            match got {
                Ok(Ok(result)) => return result.map_err(error),
                Ok(Err(_)) => {
                    return Err(TwrError::new_err(
                        "internal error: the computation panicked (message above)",
                    ));
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if let Err(signal) = py.check_signals() {
                        cancel.store(true, Ordering::Relaxed);
                        let _ = py.detach(move || rx.recv());
                        return Err(signal);
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(TwrError::new_err(
                        "internal error: the computation ended without a result",
                    ));
                }
            }
        }
    })
}

/// Recorded rows, flat; stops the run when the flag is set.
struct Rows<'c> {
    names: Vec<String>,
    values: Vec<f64>,
    cancel: &'c AtomicBool,
}

impl RowSink for Rows<'_> {
    fn columns(&mut self, names: &[String]) -> Result<()> {
        self.names = names.to_vec();
        Ok(())
    }
    fn row(&mut self, row: &[f64]) -> Result<()> {
        if self.cancel.load(Ordering::Relaxed) {
            bail!("interrupted");
        }
        self.values.extend_from_slice(row);
        Ok(())
    }
}

fn f64_bytes<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyBytes> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    PyBytes::new(py, &bytes)
}

/// `(NAME, TEXT)` pairs as `--set NAME=TEXT` reads them (`NAME_deg` in degrees).
fn start_values(pairs: &[(String, String)]) -> Result<Vec<(String, String)>> {
    pairs
        .iter()
        .map(|(n, v)| start_value_arg(&format!("{n}={v}")))
        .collect()
}

/// An input table: times, signal names, one column per signal.
type InputColumns = (Vec<f64>, Vec<String>, Vec<Vec<f64>>);

/// A recorded run: column names, the rows flat as bytes, why it ended, warnings.
type Recorded<'py> = (Vec<String>, Bound<'py, PyBytes>, String, Vec<String>);

/// `twr simulate FMU`: the rows, as the CSV holds them.
#[pyfunction]
#[pyo3(signature = (fmu, start_values=Vec::new(), start_time=None, stop_time=None, step=None, tolerance=None, input=None, logging=false, yes=false))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    fmu: PathBuf,
    start_values: Vec<(String, String)>,
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step: Option<f64>,
    tolerance: Option<f64>,
    input: Option<InputColumns>,
    logging: bool,
    yes: bool,
) -> PyResult<Recorded<'py>> {
    let (names, values, ended, warnings) = interruptible(py, |cancel| {
        let options = SimulationOptions {
            start_time,
            stop_time,
            step_size: step,
            tolerance,
            start_values: self::start_values(&start_values)?,
            input: input
                .map(|(time, names, columns)| InputTable::new(time, names, columns))
                .transpose()?,
            logging_on: logging,
            echo_log: logging,
            yes,
        };
        let opened = twr_import::open(&fmu)?;
        let mut rows = Rows {
            names: Vec::new(),
            values: Vec::new(),
            cancel,
        };
        let end = simulate_to(&opened, &options, &mut rows)
            .with_context(|| format!("simulating {}", fmu.display()))?;
        Ok((rows.names, rows.values, end.ended.to_string(), end.warnings))
    })?;
    Ok((names, f64_bytes(py, &values), ended, warnings))
}

/// `twr cosim --plant P --controller C`: the rows, as the CSV holds them.
#[pyfunction]
#[pyo3(signature = (plant, controller, plant_start=Vec::new(), controller_start=Vec::new(), connections=Vec::new(), v_ref=None, scheme="gauss-seidel", stop_time=None, step=1e-3, yes=false))]
#[allow(clippy::too_many_arguments)]
fn cosim<'py>(
    py: Python<'py>,
    plant: PathBuf,
    controller: PathBuf,
    plant_start: Vec<(String, String)>,
    controller_start: Vec<(String, String)>,
    connections: Vec<(String, String)>,
    v_ref: Option<f64>,
    scheme: &str,
    stop_time: Option<f64>,
    step: f64,
    yes: bool,
) -> PyResult<Recorded<'py>> {
    let scheme = match scheme {
        "gauss-seidel" => Scheme::GaussSeidel,
        "jacobi" => Scheme::Jacobi,
        "libcosim" => Scheme::Libcosim,
        "fmucontainer" => Scheme::FmuContainer,
        other => {
            return Err(TwrError::new_err(format!(
                "unknown scheme \"{other}\": choose gauss-seidel, jacobi, libcosim or fmucontainer"
            )));
        }
    };
    let (names, values, ended) = interruptible(py, |cancel| {
        let fmus = [twr_import::open(&plant)?, twr_import::open(&controller)?];
        let names = ["plant".to_owned(), "controller".to_owned()];
        let starts = vec![
            start_values(&plant_start)?,
            start_values(&controller_start)?,
        ];
        let refs: Vec<&OpenedFmu> = fmus.iter().collect();
        // As `twr cosim` for a pair: v_ref 0 unless given.
        let signals = twr_cosim::cosim::speed_reference(&names, &refs, Some(v_ref.unwrap_or(0.0)));
        let spec = CosimSpec {
            components: ComponentSpec::recording_all(&names, &refs, starts),
            connections,
            signals,
            start_time: 0.0,
            stop_time: stop_time.unwrap_or(10.0),
            step,
            yes,
            scheme,
            wire_by_name: true,
        };
        let mut rows = Rows {
            names: Vec::new(),
            values: Vec::new(),
            cancel,
        };
        let ended = cosimulate_to(&spec, &mut rows)?;
        Ok((rows.names, rows.values, ended.to_string()))
    })?;
    Ok((names, f64_bytes(py, &values), ended, Vec::new()))
}

/// The verdict words in code order (a point's code is its position; 255: not computed).
#[pyfunction]
fn verdicts() -> Vec<&'static str> {
    Verdict::ALL.iter().map(|v| v.as_str()).collect()
}

fn code(v: Verdict) -> u8 {
    Verdict::ALL.iter().position(|w| *w == v).unwrap_or(255) as u8
}

/// The criterion options of every region call, a dict from Python (`twr._criterion`),
/// with `twr region`'s names.
#[derive(Clone, Debug, FromPyObject, IntoPyObject)]
#[pyo3(from_item_all)]
struct CriterionArgs {
    kind: String,
    horizon: f64,
    tol_theta_deg: f64,
    tol_rate: f64,
    tol_speed: f64,
    hold: f64,
    certified_stop: bool,
    prove: bool,
}

impl CriterionArgs {
    fn options(&self) -> Result<CriterionOptions> {
        let CriterionArgs {
            ref kind,
            horizon,
            tol_theta_deg,
            tol_rate,
            tol_speed,
            hold,
            certified_stop,
            prove,
        } = *self;
        Ok(CriterionOptions {
            kind: kind.parse::<Kind>()?,
            horizon,
            tol_theta_deg,
            tol_rate,
            tol_speed,
            hold,
            certified_stop,
            prove,
        })
    }
}

/// `twr region SCENARIO --x X --y Y`: the map's points and header, and its CSV text.
#[pyfunction(name = "region")]
#[pyo3(signature = (scenario, x, y, fmu_dir, criterion, run=None, shard=None, step=None, threads=None, yes=false))]
#[allow(clippy::too_many_arguments)]
fn region_map<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    x: String,
    y: String,
    fmu_dir: PathBuf,
    criterion: CriterionArgs,
    run: Option<String>,
    shard: Option<String>,
    step: Option<f64>,
    threads: Option<usize>,
    yes: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let csv = interruptible(py, |cancel| {
        let o = RegionOptions {
            scenario,
            run,
            x,
            y,
            criterion: criterion.options()?,
            shard,
            step,
            fmu_dir,
            out: None,
            target: PathBuf::new(),
            threads: threads
                .map(|t| limits::threads(t, "threads="))
                .transpose()?,
            yes,
        };
        let file = ScenarioFile::from_file(&o.scenario)?;
        let run = region::run_of(&file, o.run.as_deref(), o.step)?;
        Ok(region::sweep_run(&o, run, false, Some(cancel))?.csv)
    })?;
    let h = &csv.header;
    let d = PyDict::new(py);
    d.set_item("csv", csv.to_csv())?;
    d.set_item("run", &h.run)?;
    d.set_item("controller", &h.controller)?;
    d.set_item("criterion", h.criterion.to_string())?;
    d.set_item("certificate_note", &h.certificate_note)?;
    d.set_item(
        "certified_level",
        h.certificate.as_ref().map(|c| c.certificate.level),
    )?;
    d.set_item("shard", h.shard)?;
    for (key, axis) in [("x", &h.x), ("y", &h.y)] {
        let values: Vec<f64> = (0..axis.n).map(|i| axis.value(i)).collect();
        d.set_item(key, (axis.column(), axis.unit(), axis.label(), values))?;
    }
    let index: Vec<u64> = csv.points.iter().map(|p| p.index as u64).collect();
    let codes: Vec<u8> = csv.points.iter().map(|p| code(p.verdict)).collect();
    let t_end: Vec<f64> = csv.points.iter().map(|p| p.t_end).collect();
    d.set_item("index", index)?;
    d.set_item("verdict", PyBytes::new(py, &codes))?;
    d.set_item("t_end", f64_bytes(py, &t_end))?;
    Ok(d)
}

/// A study's set-up, opened once per process (a Dask worker unpickles one per task).
struct Prepared {
    run: Run,
    plant: OpenedFmu,
    controller: OpenedFmu,
    hardware: Option<twr_studies::platform::HardwareFmus>,
    grid: Grid,
    criterion: Criterion,
    setup: StudySetup,
    points: u64,
}

impl Prepared {
    fn study(&self) -> Study<'_> {
        Study {
            run: self.run.clone(),
            plant: &self.plant,
            controller: &self.controller,
            hardware: self.hardware.as_ref(),
            grid: self.grid.clone(),
            criterion: self.criterion,
        }
    }
}

/// What a [`StudySpec`] is made from: also its pickled form.
#[derive(Clone, Debug)]
struct StudyArgs {
    scenario_text: String,
    scenario_name: String,
    run: Option<String>,
    dims: Vec<String>,
    /// None: the FMUs bundled with the package of the process computing (on a cluster,
    /// each worker's own installation).
    fmu_dir: Option<PathBuf>,
    step: Option<f64>,
    criterion: CriterionArgs,
}

/// The bundled FMUs' folder of this process' package (set by `twr/__init__.py`).
static BUNDLE: Mutex<Option<PathBuf>> = Mutex::new(None);

#[pyfunction]
fn set_bundle_dir(path: PathBuf) -> PyResult<()> {
    *BUNDLE
        .lock()
        .map_err(|_| TwrError::new_err("internal error: poisoned lock"))? = Some(path);
    Ok(())
}

fn prepared(args: &StudyArgs) -> Result<Arc<Prepared>> {
    static CACHE: OnceLock<Mutex<HashMap<String, Arc<Prepared>>>> = OnceLock::new();
    let key = format!("{args:?}");
    let cache = CACHE.get_or_init(Default::default);
    if let Some(found) = cache.lock().map_err(|_| anyhow!("poisoned"))?.get(&key) {
        return Ok(found.clone());
    }
    let file = ScenarioFile::parse_named(&args.scenario_text, &args.scenario_name)?;
    let run = region::run_of(&file, args.run.as_deref(), args.step)?;
    let fmu_dir = match &args.fmu_dir {
        Some(dir) => dir.clone(),
        None => BUNDLE
            .lock()
            .map_err(|_| anyhow!("poisoned"))?
            .clone()
            .ok_or_else(|| anyhow!("no FMU folder given and none bundled"))?,
    };
    let (plant, controller) = region::open_fmus(&run, &fmu_dir)?;
    let hardware = region::open_hardware(&run, &fmu_dir)?;
    let grid = Grid::parse(&args.dims)?;
    let criterion = args.criterion.options()?.criterion();
    let study = Study {
        run: run.clone(),
        plant: &plant,
        controller: &controller,
        hardware: hardware.as_ref(),
        grid: grid.clone(),
        criterion,
    };
    let (setup, points) = (study.setup()?, study.points()?);
    let p = Prepared {
        run,
        plant,
        controller,
        hardware,
        grid,
        criterion,
        setup,
        points,
    };
    let p = Arc::new(p);
    let mut cache = cache.lock().map_err(|_| anyhow!("poisoned"))?;
    // A worker process serves one study at a time; keep the cache small.
    if cache.len() >= 8 {
        cache.clear();
    }
    cache.insert(key, p.clone());
    Ok(p)
}

/// A study over any grid (`twr.dask.region`, `twr.study`): picklable, so Dask sends it to
/// its workers, which open the FMUs once per process.
#[pyclass(module = "twr._twr", frozen)]
struct StudySpec {
    args: StudyArgs,
    prepared: Arc<Prepared>,
}

#[pymethods]
impl StudySpec {
    #[new]
    #[pyo3(signature = (scenario_text, scenario_name, dims, criterion, fmu_dir=None, run=None, step=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario_text: String,
        scenario_name: String,
        dims: Vec<String>,
        criterion: CriterionArgs,
        fmu_dir: Option<PathBuf>,
        run: Option<String>,
        step: Option<f64>,
    ) -> PyResult<Self> {
        let args = StudyArgs {
            scenario_text,
            scenario_name,
            run,
            dims,
            fmu_dir,
            step,
            criterion,
        };
        let prepared = interruptible(py, |_| prepared(&args))?;
        Ok(StudySpec { args, prepared })
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let a = &slf.get().args;
        let args = (
            a.scenario_text.clone(),
            a.scenario_name.clone(),
            a.dims.clone(),
            a.criterion.clone(),
            a.fmu_dir.clone(),
            a.run.clone(),
            a.step,
        )
            .into_pyobject(slf.py())?;
        Ok((slf.get_type().into_any(), args))
    }

    /// Number of points.
    #[getter]
    fn points(&self) -> u64 {
        self.prepared.points
    }

    /// Points per dimension, first fastest.
    #[getter]
    fn shape(&self) -> Vec<usize> {
        self.prepared.grid.dims.iter().map(|d| d.len()).collect()
    }

    /// The run's name.
    #[getter]
    fn run(&self) -> String {
        self.prepared.run.name.clone()
    }

    /// The controller's model identifier.
    #[getter]
    fn controller(&self) -> String {
        self.prepared.run.controller.clone()
    }

    /// The criterion as applied (the certified stop off where no set applies).
    #[getter]
    fn criterion(&self) -> String {
        self.prepared.setup.criterion().to_string()
    }

    /// The level of the certified set every point shares, if there is one.
    #[getter]
    fn certified_level(&self) -> Option<f64> {
        self.prepared.setup.certified_level()
    }

    /// Why no single certified set applies, if the criterion would use one.
    #[getter]
    fn certificate_note(&self) -> Option<String> {
        self.prepared.setup.certificate_note().map(str::to_owned)
    }

    /// Everything the study's results depend on, as text (a store of its results is
    /// fingerprinted by a hash of it): this version of twr, the run as resolved from the
    /// scenario (robot parameters, controller, start values of both FMUs, speed
    /// reference, step), the FMUs' names and guids, every grid value and the criterion.
    /// Where the scenario file lies and on which line a value was written are not in it.
    #[getter]
    fn identity(&self) -> String {
        let p = &self.prepared;
        let r = &p.run;
        let fmu = |f: &OpenedFmu| {
            let md = &f.model_description;
            format!("{} FMI {} guid {}", md.model_name, md.fmi_version, md.guid)
        };
        format!(
            "twr {}\nrun {:?} preset {:?} controller {:?} step {:?} stop {:?} distance {:?} \
             settle {:?} infeasible {:?}\nparams {:?}\nv_ref {:?}\nplant start {:?}\n\
             controller start {:?}\nplant FMU {}\ncontroller FMU {}\ngrid {:?}\ncriterion {:?}\n\
             applied {}",
            env!("CARGO_PKG_VERSION"),
            r.name,
            r.preset,
            r.controller,
            r.step,
            r.stop_time,
            r.distance,
            r.settle_tolerance,
            r.infeasible,
            r.params,
            r.v_ref,
            r.plant,
            r.controller_parameters,
            fmu(&p.plant),
            fmu(&p.controller),
            p.grid,
            p.criterion,
            p.setup.criterion(),
        )
    }

    /// The dimensions as texts (`theta0_deg:-90:90:30`, `robots:1000:0.2:1`).
    #[getter]
    fn dims(&self) -> Vec<String> {
        self.prepared
            .grid
            .dims
            .iter()
            .map(|d| d.to_string())
            .collect()
    }

    /// Each dimension's name, unit, label and values; for robots the values are the
    /// sample numbers and `factors` maps M, I_p, l to each sample's factor.
    fn coords<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let p = &self.prepared;
        p.grid
            .dims
            .iter()
            .map(|d| {
                let out = PyDict::new(py);
                out.set_item("name", d.name())?;
                match d {
                    Dimension::Range(a) => {
                        out.set_item("unit", a.unit())?;
                        out.set_item("label", a.label())?;
                        out.set_item("values", (0..a.n).map(|i| a.value(i)).collect::<Vec<_>>())?;
                    }
                    Dimension::Robots(s) => {
                        out.set_item("unit", "")?;
                        out.set_item("label", format!("robot sample ({s})"))?;
                        out.set_item("values", (0..s.n as u64).collect::<Vec<_>>())?;
                        let factors = PyDict::new(py);
                        let nominal = PyDict::new(py);
                        let values = [p.run.params.M, p.run.params.I_p, p.run.params.l];
                        for (j, name) in SAMPLED_PARAMETERS.iter().enumerate() {
                            factors.set_item(
                                *name,
                                (0..s.n).map(|i| s.factors(i)[j]).collect::<Vec<_>>(),
                            )?;
                            nominal.set_item(*name, values[j])?;
                        }
                        out.set_item("factors", factors)?;
                        out.set_item("nominal", nominal)?;
                    }
                    Dimension::Seeds(s) => {
                        out.set_item("unit", "")?;
                        out.set_item("label", format!("noise seed sample ({s})"))?;
                        out.set_item("values", (0..s.n as u64).collect::<Vec<_>>())?;
                        out.set_item("seeds", (0..s.n).map(|i| s.seed_of(i)).collect::<Vec<_>>())?;
                    }
                }
                Ok(out)
            })
            .collect()
    }

    /// Computes the points `start..stop` on `threads` threads (default: every core):
    /// `(verdict codes, end times [s] as f64 bytes, points simulated, steps)`.
    #[pyo3(signature = (start, stop, threads=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        start: u64,
        stop: u64,
        threads: Option<usize>,
    ) -> PyResult<(Bound<'py, PyBytes>, Bound<'py, PyBytes>, usize, u64)> {
        let prepared = self.prepared.clone();
        let threads = threads
            .map(|t| limits::threads(t, "threads="))
            .transpose()
            .map_err(error)?;
        let chunk = interruptible(py, move |cancel| {
            prepared
                .study()
                .evaluate(&prepared.setup, start..stop, threads, Some(cancel))
        })?;
        let codes: Vec<u8> = chunk.verdicts.iter().map(|v| code(*v)).collect();
        Ok((
            PyBytes::new(py, &codes),
            f64_bytes(py, &chunk.t_end),
            chunk.simulated,
            chunk.steps,
        ))
    }
}

/// The Wilson score interval of `successes[i]` in `n[i]` trials at the normal quantile
/// `z` (`twr_studies::region::wilson`): (lows, highs).
#[pyfunction]
fn wilson_interval(successes: Vec<usize>, n: Vec<usize>, z: f64) -> PyResult<(Vec<f64>, Vec<f64>)> {
    if successes.len() != n.len() || successes.iter().zip(&n).any(|(k, n)| k > n) {
        return Err(TwrError::new_err(
            "wilson_interval: one count of trials per count of successes, each at least as large",
        ));
    }
    if !(z.is_finite() && z > 0.0) {
        return Err(TwrError::new_err(format!(
            "wilson_interval: z = {z} must be > 0"
        )));
    }
    Ok(successes
        .iter()
        .zip(&n)
        .map(|(&k, &n)| twr_studies::region::wilson(k, n, z))
        .unzip())
}

/// The grid-size limits: points above which `yes` is needed, and at most per call.
#[pyfunction]
fn point_limits() -> (u64, u64) {
    (limits::CONFIRM_POINTS, limits::MAX_POINTS)
}

#[pymodule]
fn _twr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("TwrError", m.py().get_type::<TwrError>())?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(cosim, m)?)?;
    m.add_function(wrap_pyfunction!(region_map, m)?)?;
    m.add_function(wrap_pyfunction!(verdicts, m)?)?;
    m.add_function(wrap_pyfunction!(point_limits, m)?)?;
    m.add_function(wrap_pyfunction!(wilson_interval, m)?)?;
    m.add_function(wrap_pyfunction!(set_bundle_dir, m)?)?;
    m.add_class::<StudySpec>()?;
    Ok(())
}
