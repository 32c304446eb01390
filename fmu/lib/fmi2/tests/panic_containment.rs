//! A panic inside a model never unwinds into the importer: the call returns fmi2Error,
//! the message reaches the logger, and the instance can be reset and used again.
//! (The C layer is called directly here, with a toy model that panics on demand.)
#![cfg(all(target_arch = "x86_64", target_os = "linux"))]

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::Mutex;
use twr_fmi_core::bytes::{ByteReader, ByteWriter};
use twr_fmi_core::{
    DefaultExperiment, Experiment, Model, ModelInfo, StepOutcome, Values, Variable,
    declare_variables,
};
use twr_fmi2::types::*;
use twr_fmi2::{ffi, state_machine::Function};

mod toy {
    use super::*;
    declare_variables! {
        u: f64 => Variable::real_input(0.0, "1", "Steps panic while u > 0"),
        y: f64 => Variable::real_output("1", "Steps taken"),
    }
}

struct Toy {
    steps: f64,
}

impl Model for Toy {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "Toy",
        description: "panics on demand",
        documentation: "",
        version: "0",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            tolerance: 1e-6,
            step_size: 0.1,
        },
    };
    fn variables() -> &'static [Variable] {
        &toy::VARIABLES
    }
    fn initialize(_: &Values, _: &Experiment) -> Result<Self, String> {
        Ok(Toy { steps: 0.0 })
    }
    fn update_outputs(&self, values: &mut Values) {
        values.set(toy::vr::y, self.steps);
    }
    fn do_step(&mut self, values: &Values, _: f64, _: f64) -> Result<StepOutcome, String> {
        assert!(values.get(toy::vr::u) <= 0.0, "toy model told to panic");
        self.steps += 1.0;
        Ok(StepOutcome::Complete)
    }
    fn save(&self, out: &mut ByteWriter) {
        out.f64(self.steps);
    }
    fn restore(&mut self, input: &mut ByteReader) -> Result<(), String> {
        self.steps = input.f64().map_err(|_| "truncated".to_owned())?;
        Ok(())
    }
}

static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Receives the FMU's `logger(env, name, status, category, "%s", message)` call. On the
/// x86-64 System V ABI a variadic call passes these six arguments exactly like a
/// non-variadic one, so this fixed-argument function can stand in for a C logger.
extern "C" fn logger(
    _env: *mut c_void,
    _name: *const c_char,
    _status: c_int,
    _category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the FMU passes NUL-terminated strings.
    let (format, message) = unsafe { (CStr::from_ptr(format), CStr::from_ptr(message)) };
    assert_eq!(format.to_bytes(), b"%s");
    MESSAGES
        .lock()
        .unwrap()
        .push(message.to_string_lossy().into_owned());
}

#[test]
fn a_panicking_model_returns_error_and_recovers_after_reset() {
    // SAFETY: same calling convention on this target (see `logger`).
    let logger: Fmi2CallbackLogger =
        unsafe { std::mem::transmute(logger as extern "C" fn(_, _, _, _, _, _)) };
    let callbacks = Fmi2CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let guid = std::ffi::CString::new(twr_fmi2::guid::<Toy>()).unwrap();
    unsafe {
        let c = ffi::instantiate::<Toy>(
            c"toy".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        let init = |c| {
            assert_eq!(
                ffi::transition::<Toy>(c, Function::EnterInitializationMode),
                Fmi2Status::Ok
            );
            assert_eq!(
                ffi::transition::<Toy>(c, Function::ExitInitializationMode),
                Fmi2Status::Ok
            );
        };
        init(c);
        assert_eq!(ffi::do_step::<Toy>(c, 0.0, 0.1, 1), Fmi2Status::Ok);
        let u = [toy::vr::u.vr()];
        assert_eq!(
            ffi::set_real::<Toy>(c, u.as_ptr(), 1, [1.0].as_ptr()),
            Fmi2Status::Ok
        );
        assert_eq!(ffi::do_step::<Toy>(c, 0.1, 0.1, 1), Fmi2Status::Error);
        let log = MESSAGES.lock().unwrap().join("\n");
        assert!(
            log.contains("fmi2DoStep: internal error (caught panic: toy model told to panic)"),
            "{log}"
        );
        // In state Error only reading, reset and free remain.
        assert_eq!(ffi::do_step::<Toy>(c, 0.1, 0.1, 1), Fmi2Status::Error);
        let mut y = [0.0];
        let vr_y = [toy::vr::y.vr()];
        assert_eq!(
            ffi::get_real::<Toy>(c, vr_y.as_ptr(), 1, y.as_mut_ptr()),
            Fmi2Status::Ok
        );
        assert_eq!(y, [1.0]);
        assert_eq!(ffi::transition::<Toy>(c, Function::Reset), Fmi2Status::Ok);
        init(c);
        assert_eq!(ffi::do_step::<Toy>(c, 0.0, 0.1, 1), Fmi2Status::Ok);
        // Debug logging off for every category: errors are no longer logged.
        MESSAGES.lock().unwrap().clear();
        assert_eq!(
            ffi::set_debug_logging::<Toy>(c, 0, 0, std::ptr::null()),
            Fmi2Status::Ok
        );
        assert_eq!(ffi::do_step::<Toy>(c, 5.0, 0.1, 1), Fmi2Status::Error);
        assert!(MESSAGES.lock().unwrap().is_empty());
        // An unknown category is refused (and, errors back on, says so).
        let on = [c"logStatusError".as_ptr()];
        assert_eq!(
            ffi::set_debug_logging::<Toy>(c, 1, 1, on.as_ptr()),
            Fmi2Status::Ok
        );
        let bad = [c"logEverything".as_ptr()];
        assert_eq!(
            ffi::set_debug_logging::<Toy>(c, 1, 1, bad.as_ptr()),
            Fmi2Status::Error
        );
        assert!(
            MESSAGES
                .lock()
                .unwrap()
                .join("\n")
                .contains("unknown log category `logEverything`")
        );
        ffi::free_instance::<Toy>(c);
    }
}
