//! [`export_fmi2!`]: the C symbols of one FMU.

/// Exports every common and Co-Simulation fmi2 function for the model type `$model`, plus
/// `twrModelDescription` and `twrDocumentation` (the FMU's own `modelDescription.xml` and
/// `documentation/index.html`, so that `twr pack` takes them from the very binary it packs).
/// `export_fmi2!(Model, model_exchange)` also exports the ten Model Exchange functions
/// (the model must set `Model::MODEL_EXCHANGE`).
/// Use it once per cdylib.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty, model_exchange) => {
        $crate::export_fmi2!($model);
        const _: () = assert!(
            <$model as $crate::core::Model>::MODEL_EXCHANGE,
            "export_fmi2!(.., model_exchange) for a model without MODEL_EXCHANGE"
        );
        mod __fmi2_model_exchange_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use $crate::ffi;
            use $crate::state_machine::Function;
            use $crate::types::*;
            type M = $model;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::EnterEventMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: Fmi2Component,
                info: *mut Fmi2EventInfo,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::new_discrete_states::<M>(c, info) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::EnterContinuousTimeMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: Fmi2Component,
                no_prior: Fmi2Boolean,
                enter_event_mode: *mut Fmi2Boolean,
                terminate_simulation: *mut Fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::completed_integrator_step::<M>(
                        c,
                        no_prior,
                        enter_event_mode,
                        terminate_simulation,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(c: Fmi2Component, time: Fmi2Real) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_time::<M>(c, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: Fmi2Component,
                x: *const Fmi2Real,
                nx: usize,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_continuous_states::<M>(c, x, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: Fmi2Component,
                derivatives: *mut Fmi2Real,
                nx: usize,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_vector::<M>(c, Function::GetDerivatives, derivatives, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: Fmi2Component,
                indicators: *mut Fmi2Real,
                ni: usize,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_vector::<M>(c, Function::GetEventIndicators, indicators, ni) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: Fmi2Component,
                x: *mut Fmi2Real,
                nx: usize,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_vector::<M>(c, Function::GetContinuousStates, x, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: Fmi2Component,
                x_nominal: *mut Fmi2Real,
                nx: usize,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::get_vector::<M>(c, Function::GetNominalsOfContinuousStates, x_nominal, nx)
                }
            }
        }
    };
    ($model:ty) => {
        mod __fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use $crate::ffi;
            use $crate::state_machine::Function;
            use $crate::types::*;
            type M = $model;

            // NULL if generating the text panics (a broken table): never unwind into C.
            #[unsafe(no_mangle)]
            pub extern "C" fn twrModelDescription() -> Fmi2String {
                static XML: std::sync::OnceLock<Option<std::ffi::CString>> =
                    std::sync::OnceLock::new();
                $crate::core::component::cached_text(&XML, $crate::model_description::<M>)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn twrDocumentation() -> Fmi2String {
                static HTML: std::sync::OnceLock<Option<std::ffi::CString>> =
                    std::sync::OnceLock::new();
                $crate::core::component::cached_text(&HTML, || {
                    $crate::core::documentation_html::<M>(&$crate::guid::<M>())
                })
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> Fmi2String {
                ffi::get_types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> Fmi2String {
                ffi::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: Fmi2Component,
                on: Fmi2Boolean,
                n: usize,
                categories: *const Fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_debug_logging::<M>(c, on, n, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: Fmi2String,
                ty: Fmi2TypeRaw,
                guid: Fmi2String,
                resources: Fmi2String,
                functions: *const Fmi2CallbackFunctions,
                visible: Fmi2Boolean,
                logging_on: Fmi2Boolean,
            ) -> Fmi2Component {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::instantiate::<M>(name, ty, guid, resources, functions, visible, logging_on)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: Fmi2Component,
                tol_defined: Fmi2Boolean,
                tol: Fmi2Real,
                start: Fmi2Real,
                stop_defined: Fmi2Boolean,
                stop: Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::EnterInitializationMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::ExitInitializationMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::Terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::Reset) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                v: *mut Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                v: *mut Fmi2Integer,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                v: *mut Fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                v: *mut Fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                v: *const Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                v: *const Fmi2Integer,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                v: *const Fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                v: *const Fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: Fmi2Component,
                s: *mut Fmi2FmuState,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: Fmi2Component,
                s: Fmi2FmuState,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: Fmi2Component,
                s: *mut Fmi2FmuState,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: Fmi2Component,
                s: Fmi2FmuState,
                size: *mut usize,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: Fmi2Component,
                s: Fmi2FmuState,
                bytes: *mut Fmi2Byte,
                size: usize,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::serialize_fmu_state::<M>(c, s, bytes, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: Fmi2Component,
                bytes: *const Fmi2Byte,
                size: usize,
                s: *mut Fmi2FmuState,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::deserialize_fmu_state::<M>(c, bytes, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: Fmi2Component,
                unknown: *const Fmi2ValueReference,
                n_unknown: usize,
                known: *const Fmi2ValueReference,
                n_known: usize,
                dv_known: *const Fmi2Real,
                dv_unknown: *mut Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::get_directional_derivative::<M>(
                        c, unknown, n_unknown, known, n_known, dv_known, dv_unknown,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: Fmi2Component,
                _vr: *const Fmi2ValueReference,
                _n: usize,
                _order: *const Fmi2Integer,
                _v: *const Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::SetRealInputDerivatives,
                        $crate::core::errors::NO_INPUT_DERIVATIVES,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: Fmi2Component,
                _vr: *const Fmi2ValueReference,
                _n: usize,
                _order: *const Fmi2Integer,
                _v: *mut Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::GetRealOutputDerivatives,
                        $crate::core::errors::NO_OUTPUT_DERIVATIVES,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: Fmi2Component,
                t: Fmi2Real,
                h: Fmi2Real,
                no_prior: Fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::do_step::<M>(c, t, h, no_prior) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::CancelStep,
                        $crate::core::errors::NO_STEP_TO_CANCEL,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: Fmi2Component,
                kind: Fmi2StatusKindRaw,
                v: *mut Fmi2StatusRaw,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_status::<M>(c, kind, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: Fmi2Component,
                kind: Fmi2StatusKindRaw,
                v: *mut Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_real_status::<M>(c, kind, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: Fmi2Component,
                _kind: Fmi2StatusKindRaw,
                _v: *mut Fmi2Integer,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::GetIntegerStatus,
                        $crate::core::errors::NO_INTEGER_STATUS,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: Fmi2Component,
                kind: Fmi2StatusKindRaw,
                v: *mut Fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_boolean_status::<M>(c, kind, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: Fmi2Component,
                _kind: Fmi2StatusKindRaw,
                _v: *mut Fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::GetStringStatus,
                        $crate::core::errors::NO_STRING_STATUS,
                    )
                }
            }
        }
    };
}
