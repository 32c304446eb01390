//! [`export_fmi3!`]: the FMI 3.0 C symbols of one FMU.

/// Exports every fmi3 function for the model type `$model` (Co-Simulation, Model Exchange
/// and Scheduled Execution's names: importers such as fmpy bind all of them; the ones that
/// do not apply answer fmi3Error with the reason), plus `twrModelDescription3` (the FMU's
/// FMI 3.0 `modelDescription.xml`, so that `twr pack` takes it from the very binary it
/// packs). Use it once per cdylib, beside `twr_fmi2::export_fmi2!`: the binary then
/// serves both standards from the same instance code.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        mod __fmi3_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use super::*;
            use $crate::ffi;
            use $crate::state_machine::{Function, ValueType};
            use $crate::types::*;
            type M = $model;

            #[unsafe(no_mangle)]
            pub extern "C" fn twrModelDescription3() -> *const std::ffi::c_char {
                static XML: std::sync::OnceLock<Option<std::ffi::CString>> =
                    std::sync::OnceLock::new();
                $crate::core::component::cached_text(&XML, $crate::model_description::<M>)
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const std::ffi::c_char {
                ffi::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: Fmi3Instance,
                on: Fmi3Boolean,
                n: usize,
                categories: *const Fmi3String,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_debug_logging::<M>(c, on, n, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: Fmi3String,
                token: Fmi3String,
                resources: Fmi3String,
                visible: Fmi3Boolean,
                logging_on: Fmi3Boolean,
                environment: Fmi3InstanceEnvironment,
                log: Fmi3LogMessageCallback,
            ) -> Fmi3Instance {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::instantiate_model_exchange::<M>(
                        name,
                        token,
                        resources,
                        visible,
                        logging_on,
                        environment,
                        log,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: Fmi3String,
                token: Fmi3String,
                resources: Fmi3String,
                visible: Fmi3Boolean,
                logging_on: Fmi3Boolean,
                event_mode_used: Fmi3Boolean,
                early_return_allowed: Fmi3Boolean,
                required: *const Fmi3ValueReference,
                n_required: usize,
                environment: Fmi3InstanceEnvironment,
                log: Fmi3LogMessageCallback,
                intermediate: Fmi3IntermediateUpdateCallback,
            ) -> Fmi3Instance {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::instantiate_co_simulation::<M>(
                        name,
                        token,
                        resources,
                        visible,
                        logging_on,
                        event_mode_used,
                        early_return_allowed,
                        required,
                        n_required,
                        environment,
                        log,
                        intermediate,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: Fmi3String,
                _token: Fmi3String,
                _resources: Fmi3String,
                _visible: Fmi3Boolean,
                _logging_on: Fmi3Boolean,
                environment: Fmi3InstanceEnvironment,
                log: Fmi3LogMessageCallback,
                _clock_update: Fmi3ClockUpdateCallback,
                _lock: Fmi3LockPreemptionCallback,
                _unlock: Fmi3UnlockPreemptionCallback,
            ) -> Fmi3Instance {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::instantiate_scheduled_execution::<M>(name, environment, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) -> () {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: Fmi3Instance,
                tol_defined: Fmi3Boolean,
                tol: f64,
                start: f64,
                stop_defined: Fmi3Boolean,
                stop: f64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::enter_initialization_mode::<M>(
                        c,
                        tol_defined,
                        tol,
                        start,
                        stop_defined,
                        stop,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: Fmi3Instance) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::EnterEventMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::Terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::Reset) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: Fmi3Instance) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::transition::<M>(c, Function::EnterContinuousTimeMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat32(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *mut f32,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Get(ValueType::Float32),
                        ValueType::Float32,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat32(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *const f32,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Set(ValueType::Float32),
                        ValueType::Float32,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *mut f64,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_float64::<M>(c, vr, nvr, values, n_values) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *const f64,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_float64::<M>(c, vr, nvr, values, n_values) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt8(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *mut i8,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Get(ValueType::Int8),
                        ValueType::Int8,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt8(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *const i8,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Set(ValueType::Int8),
                        ValueType::Int8,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt8(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *mut u8,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Get(ValueType::UInt8),
                        ValueType::UInt8,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt8(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *const u8,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Set(ValueType::UInt8),
                        ValueType::UInt8,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt16(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *mut i16,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Get(ValueType::Int16),
                        ValueType::Int16,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt16(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *const i16,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Set(ValueType::Int16),
                        ValueType::Int16,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt16(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *mut u16,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Get(ValueType::UInt16),
                        ValueType::UInt16,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt16(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *const u16,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Set(ValueType::UInt16),
                        ValueType::UInt16,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *mut i32,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::get_integers::<M, i32>(c, ValueType::Int32, vr, nvr, values, n_values)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *const i32,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::set_integers::<M, i32>(c, ValueType::Int32, vr, nvr, values, n_values)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt32(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *mut u32,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Get(ValueType::UInt32),
                        ValueType::UInt32,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt32(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *const u32,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Set(ValueType::UInt32),
                        ValueType::UInt32,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *mut i64,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::get_integers::<M, i64>(c, ValueType::Int64, vr, nvr, values, n_values)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *const i64,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::set_integers::<M, i64>(c, ValueType::Int64, vr, nvr, values, n_values)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *mut u64,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Get(ValueType::UInt64),
                        ValueType::UInt64,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *const u64,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Set(ValueType::UInt64),
                        ValueType::UInt64,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *mut Fmi3Boolean,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_boolean::<M>(c, vr, nvr, values, n_values) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *const Fmi3Boolean,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_boolean::<M>(c, vr, nvr, values, n_values) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *mut Fmi3String,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_string::<M>(c, vr, nvr, values, n_values) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *const Fmi3String,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_string::<M>(c, vr, nvr, values, n_values) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _sizes: *mut usize,
                _values: *mut Fmi3Binary,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Get(ValueType::Binary),
                        ValueType::Binary,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _sizes: *const usize,
                _values: *const Fmi3Binary,
                n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Set(ValueType::Binary),
                        ValueType::Binary,
                        vr,
                        nvr,
                        Some(n_values),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *mut Fmi3Clock,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Get(ValueType::Clock),
                        ValueType::Clock,
                        vr,
                        nvr,
                        None,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _values: *const Fmi3Clock,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::absent_type::<M>(
                        c,
                        Function::Set(ValueType::Clock),
                        ValueType::Clock,
                        vr,
                        nvr,
                        None,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: Fmi3Instance,
                _vr: Fmi3ValueReference,
                _n: *mut usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::GetNumberOfVariableDependencies,
                        ffi::why::NO_DEPENDENCIES,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: Fmi3Instance,
                _dependent: Fmi3ValueReference,
                _element_of_dependent: *mut usize,
                _independents: *mut Fmi3ValueReference,
                _element_of_independents: *mut usize,
                _kinds: *mut Fmi3DependencyKind,
                _n: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::GetVariableDependencies,
                        ffi::why::NO_DEPENDENCIES,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(
                c: Fmi3Instance,
                state: *mut Fmi3FmuState,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_fmu_state::<M>(c, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(
                c: Fmi3Instance,
                state: Fmi3FmuState,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_fmu_state::<M>(c, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                c: Fmi3Instance,
                state: *mut Fmi3FmuState,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::free_fmu_state::<M>(c, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: Fmi3Instance,
                state: Fmi3FmuState,
                size: *mut usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::serialized_fmu_state_size::<M>(c, state, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: Fmi3Instance,
                state: Fmi3FmuState,
                bytes: *mut Fmi3Byte,
                size: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::serialize_fmu_state::<M>(c, state, bytes, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: Fmi3Instance,
                bytes: *const Fmi3Byte,
                size: usize,
                state: *mut Fmi3FmuState,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::deserialize_fmu_state::<M>(c, bytes, size, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: Fmi3Instance,
                unknowns: *const Fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const Fmi3ValueReference,
                n_knowns: usize,
                seed: *const f64,
                n_seed: usize,
                sensitivity: *mut f64,
                n_sensitivity: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::get_directional_derivative::<M>(
                        c,
                        unknowns,
                        n_unknowns,
                        knowns,
                        n_knowns,
                        seed,
                        n_seed,
                        sensitivity,
                        n_sensitivity,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                c: Fmi3Instance,
                _unknowns: *const Fmi3ValueReference,
                _n_unknowns: usize,
                _knowns: *const Fmi3ValueReference,
                _n_knowns: usize,
                _seed: *const f64,
                _n_seed: usize,
                _sensitivity: *mut f64,
                _n_sensitivity: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(c, Function::GetAdjointDerivative, ffi::why::NO_ADJOINT)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: Fmi3Instance) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::EnterConfigurationMode,
                        ffi::why::NO_STRUCTURAL_PARAMETERS,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: Fmi3Instance) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::ExitConfigurationMode,
                        ffi::why::NO_STRUCTURAL_PARAMETERS,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                c: Fmi3Instance,
                _vr: *const Fmi3ValueReference,
                _nvr: usize,
                _intervals: *mut f64,
                _qualifiers: *mut Fmi3IntervalQualifier,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(c, Function::GetIntervalDecimal, ffi::why::NO_CLOCKS)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                c: Fmi3Instance,
                _vr: *const Fmi3ValueReference,
                _nvr: usize,
                _counters: *mut u64,
                _resolutions: *mut u64,
                _qualifiers: *mut Fmi3IntervalQualifier,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(c, Function::GetIntervalFraction, ffi::why::NO_CLOCKS)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                c: Fmi3Instance,
                _vr: *const Fmi3ValueReference,
                _nvr: usize,
                _shifts: *mut f64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::unsupported::<M>(c, Function::GetShiftDecimal, ffi::why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                c: Fmi3Instance,
                _vr: *const Fmi3ValueReference,
                _nvr: usize,
                _counters: *mut u64,
                _resolutions: *mut u64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::unsupported::<M>(c, Function::GetShiftFraction, ffi::why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                c: Fmi3Instance,
                _vr: *const Fmi3ValueReference,
                _nvr: usize,
                _intervals: *const f64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(c, Function::SetIntervalDecimal, ffi::why::NO_CLOCKS)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                c: Fmi3Instance,
                _vr: *const Fmi3ValueReference,
                _nvr: usize,
                _counters: *const u64,
                _resolutions: *const u64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(c, Function::SetIntervalFraction, ffi::why::NO_CLOCKS)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                c: Fmi3Instance,
                _vr: *const Fmi3ValueReference,
                _nvr: usize,
                _shifts: *const f64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::unsupported::<M>(c, Function::SetShiftDecimal, ffi::why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                c: Fmi3Instance,
                _vr: *const Fmi3ValueReference,
                _nvr: usize,
                _counters: *const u64,
                _resolutions: *const u64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::unsupported::<M>(c, Function::SetShiftFraction, ffi::why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: Fmi3Instance) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::EvaluateDiscreteStates,
                        ffi::why::NO_DISCRETE_STATES,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: Fmi3Instance,
                again: *mut Fmi3Boolean,
                terminate: *mut Fmi3Boolean,
                nominals_changed: *mut Fmi3Boolean,
                values_changed: *mut Fmi3Boolean,
                next_defined: *mut Fmi3Boolean,
                next: *mut f64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::update_discrete_states::<M>(
                        c,
                        again,
                        terminate,
                        nominals_changed,
                        values_changed,
                        next_defined,
                        next,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: Fmi3Instance,
                no_prior: Fmi3Boolean,
                enter_event_mode: *mut Fmi3Boolean,
                terminate: *mut Fmi3Boolean,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::completed_integrator_step::<M>(c, no_prior, enter_event_mode, terminate)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: Fmi3Instance, time: f64) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_time::<M>(c, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: Fmi3Instance,
                x: *const f64,
                nx: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::set_continuous_states::<M>(c, x, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: Fmi3Instance,
                out: *mut f64,
                n: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_vector::<M>(c, Function::GetContinuousStateDerivatives, out, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: Fmi3Instance,
                out: *mut f64,
                n: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_vector::<M>(c, Function::GetEventIndicators, out, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: Fmi3Instance,
                out: *mut f64,
                n: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_vector::<M>(c, Function::GetContinuousStates, out, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: Fmi3Instance,
                out: *mut f64,
                n: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_vector::<M>(c, Function::GetNominalsOfContinuousStates, out, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                c: Fmi3Instance,
                n: *mut usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_count::<M>(c, Function::GetNumberOfEventIndicators, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                c: Fmi3Instance,
                n: *mut usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe { ffi::get_count::<M>(c, Function::GetNumberOfContinuousStates, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: Fmi3Instance) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(c, Function::EnterStepMode, ffi::why::NO_EVENT_MODE)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                _orders: *const i32,
                _values: *mut f64,
                _n_values: usize,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::GetOutputDerivatives,
                        ffi::why::NO_OUTPUT_DERIVATIVES,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: Fmi3Instance,
                t: f64,
                h: f64,
                no_prior: Fmi3Boolean,
                event_handling_needed: *mut Fmi3Boolean,
                terminate: *mut Fmi3Boolean,
                early_return: *mut Fmi3Boolean,
                last_successful_time: *mut f64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::do_step::<M>(
                        c,
                        t,
                        h,
                        no_prior,
                        event_handling_needed,
                        terminate,
                        early_return,
                        last_successful_time,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                c: Fmi3Instance,
                _clock: Fmi3ValueReference,
                _activation_time: f64,
            ) -> Fmi3Status {
                // SAFETY: the importer's arguments, forwarded; the ffi function checks them.
                unsafe {
                    ffi::unsupported::<M>(
                        c,
                        Function::ActivateModelPartition,
                        ffi::why::NO_SCHEDULED_EXECUTION,
                    )
                }
            }
        }
    };
}
