//! The C side of an instance, shared by both standards' entry points: the component an
//! importer's opaque pointer points to (the instance behind a busy flag, with the FMU
//! states it handed out and the strings it returned), the guarded call every entry runs
//! (pointer checks, `catch_unwind`, the calling-sequence check, the error message), the
//! importer's (pointer, length) arrays as slices, and the bodies of the calls both
//! standards make alike (FMU states, debug categories, strings).
//!
//! A skin (`twr-fmi2`, `twr-fmi3`) converts its C arguments and [`Status`] to its own
//! types and keeps its calling-sequence table; everything else happens here.

use crate::errors::{self, CallError};
use crate::instance::{Instance, Snapshot};
use crate::logger::Logger;
use crate::model::Model;
use crate::state::{Interface, MachineState};
use crate::status::Status;
use std::cell::UnsafeCell;
use std::collections::HashSet;
use std::ffi::{CStr, CString, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// An FMU state as it crosses the C ABI (`fmi2FMUstate`, `fmi3FMUState`).
pub type FmuState = *mut c_void;

/// Tag at the start of every live component, cleared when it is freed: catches a freed or
/// foreign pointer passed back to us in the common cases.
const LIVE: u64 = 0x5457_5246_4d55_4c56;

/// What an instance pointer (fmi2Component, fmi3Instance) points to: the instance behind
/// a busy flag. FMI forbids
/// concurrent calls on one instance, but importers do make them (a master's worker
/// threads sharing an instance by mistake); the second call is refused with fmi2Error
/// instead of racing the first through the instance's memory.
#[repr(C)]
pub struct Component<M: Model> {
    tag: AtomicU64,
    busy: AtomicBool,
    /// The logger as instantiated, to report a refused concurrent call without touching
    /// the instance that another thread is using.
    reporter: Logger,
    inner: UnsafeCell<Inner<M>>,
}

/// The instance and what the C layer keeps for it; reached only by the thread that holds
/// the busy flag.
pub struct Inner<M: Model> {
    /// The instance.
    pub instance: Instance<M>,
    /// The FMU states handed out by GetFMUstate / DeSerializeFMUstate and not yet
    /// freed: only these pointers are accepted back.
    saved: HashSet<usize>,
    /// Strings returned by the last GetString, alive until the next call.
    pub strings: Vec<CString>,
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}

/// The live component behind `c`, or `None` for NULL or a freed one.
///
/// # Safety
/// `c` must be NULL or a pointer [`instantiate`] returned (freed or not: the tag tells).
unsafe fn live<'a, M: Model>(c: *mut c_void) -> Option<&'a Component<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: a non-null instance pointer must be one we returned; only atomics and the
    // immutable reporter are read through this shared reference.
    let component = unsafe { &*c.cast::<Component<M>>() };
    (component.tag.load(Ordering::Acquire) == LIVE).then_some(component)
}

/// Holds a component's busy flag; released on drop (also when a panic unwinds).
struct Busy<'a>(&'a AtomicBool);

impl Drop for Busy<'_> {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
    }
}

impl<M: Model> Component<M> {
    /// The busy flag, or `None` (after logging why) if another call holds it.
    fn enter(&self, function: &str) -> Option<Busy<'_>> {
        if self.busy.swap(true, Ordering::Acquire) {
            self.reporter
                .error(&format!("{function}: {}", errors::concurrent_call()));
            return None;
        }
        Some(Busy(&self.busy))
    }
}

/// Runs `body` on the component behind `c` (NULL, freed or busy: an error) after
/// `check` admitted the call, inside `catch_unwind`; an `Err` is logged as
/// `<function>: <message>`, a panic as an internal error that moves the instance to the
/// Error state.
///
/// # Safety
/// `c` must be NULL or a pointer [`new_component`] returned for `M` (freed or not).
pub unsafe fn guarded_call<M: Model>(
    c: *mut c_void,
    function: &str,
    check: impl FnOnce(&Instance<M>) -> Result<(), CallError>,
    body: impl FnOnce(&mut Inner<M>) -> Result<Status, CallError>,
) -> Status {
    // SAFETY: this function's contract.
    let Some(component) = (unsafe { live::<M>(c) }) else {
        return Status::Error;
    };
    let Some(_busy) = component.enter(function) else {
        return Status::Error;
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: this thread holds the busy flag: no other reference to `inner` exists.
        let comp = unsafe { &mut *component.inner.get() };
        check(&comp.instance)?;
        body(comp)
    }));
    // SAFETY: as above; the closure's borrow has ended.
    let comp = unsafe { &mut *component.inner.get() };
    match outcome {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            comp.instance
                .logger
                .error(&format!("{function}: {message}"));
            Status::Error
        }
        Err(payload) => {
            comp.instance.enter_error();
            comp.instance.logger.error(&format!(
                "{function}: {}",
                errors::internal(&panic_message(payload.as_ref()))
            ));
            Status::Error
        }
    }
}

/// A new component holding a fresh instance of `interface`, as the opaque pointer an
/// importer gets.
pub fn new_component<M: Model>(logger: Logger, interface: Interface) -> *mut c_void {
    new_component_of(Instance::<M>::new(logger, interface))
}

/// [`new_component`] around an instance already made (the FMI 3.0 layer names its states).
pub fn new_component_of<M: Model>(instance: Instance<M>) -> *mut c_void {
    let component = Box::new(Component::<M> {
        tag: AtomicU64::new(LIVE),
        busy: AtomicBool::new(false),
        reporter: instance.logger.clone(),
        inner: UnsafeCell::new(Inner {
            instance,
            saved: HashSet::new(),
            strings: Vec::new(),
        }),
    });
    Box::into_raw(component).cast::<c_void>()
}

/// What both standards' instantiate functions were given, once the skin has read its C
/// arguments: checked in FMI's order by [`instantiate`].
pub struct Instantiation<'a> {
    /// The function, for the message ("fmi2Instantiate").
    pub function: &'static str,
    /// The instance name.
    pub instance_name: Option<&'a CStr>,
    /// The interface asked for, or the whole refusal (`argument `fmuType`: ...`).
    pub interface: Result<Interface, CallError>,
    /// The name of the identity argument ("fmuGUID", "instantiationToken").
    pub token_argument: &'static str,
    /// The identity the importer read from the modelDescription.
    pub token: Option<&'a CStr>,
    /// This binary's identity.
    pub expected_token: &'a str,
    /// A refusal of the skin's own arguments (argument, why), checked last.
    pub refused: Option<(&'static str, String)>,
    /// The standard's names of the states, for messages.
    pub state_names: Option<fn(MachineState) -> &'static str>,
}

/// The name an instance is logged under: its name, or `?` when it has none.
pub fn display_name(instance_name: Option<&CStr>) -> CString {
    instance_name.map_or_else(|| c"?".to_owned(), CStr::to_owned)
}

/// A new component for `request`, or NULL after logging why through `logger` (an empty
/// or missing name, an interface the model does not provide, a foreign identity, the
/// skin's own refusal).
pub fn instantiate<M: Model>(logger: Logger, request: Instantiation<'_>) -> *mut c_void {
    let fail = |refusal: CallError| {
        logger.error(&format!("{}: {refusal}", request.function));
        std::ptr::null_mut()
    };
    match request.instance_name {
        None => return fail(errors::instantiate_refused("instanceName", "is NULL")),
        Some(n) if n.is_empty() => {
            return fail(errors::instantiate_refused("instanceName", "is empty"));
        }
        _ => {}
    }
    let interface = match request.interface {
        Ok(interface) => interface,
        Err(refusal) => return fail(refusal),
    };
    let argument = request.token_argument;
    match request.token {
        None => return fail(errors::instantiate_refused(argument, "is NULL")),
        Some(t) if t.to_bytes() != request.expected_token.as_bytes() => {
            let why = errors::foreign_token(&t.to_string_lossy(), request.expected_token);
            return fail(errors::instantiate_refused(argument, &why));
        }
        _ => {}
    }
    if let Some((argument, why)) = request.refused {
        return fail(errors::instantiate_refused(argument, &why));
    }
    let mut instance = Instance::<M>::new(logger, interface);
    if let Some(names) = request.state_names {
        instance.set_state_names(names);
    }
    new_component_of(instance)
}

/// A slice from an importer's (pointer, length); NULL is accepted only for length 0.
///
/// # Safety
/// A non-null `ptr` must point to `n` readable values.
pub unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], CallError> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(errors::null_array(what, n));
    }
    // SAFETY: the importer promises n readable values at ptr.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// [`slice()`], writable.
///
/// # Safety
/// A non-null `ptr` must point to `n` writable values.
pub unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], CallError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(errors::null_array(what, n));
    }
    // SAFETY: the importer promises n writable values at ptr.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// The C string at `ptr`, `None` for NULL.
///
/// # Safety
/// A non-null `ptr` must be NUL-terminated.
pub unsafe fn c_str<'a>(ptr: *const c_char) -> Option<&'a CStr> {
    // SAFETY: a non-null C string of the importer is NUL-terminated.
    (!ptr.is_null()).then(|| unsafe { CStr::from_ptr(ptr) })
}

/// Frees the component behind `c` and any FMU states the importer did not free; NULL,
/// freed or busy components are left alone.
///
/// # Safety
/// `c` must be NULL or a pointer [`new_component`] returned for `M` (freed or not).
pub unsafe fn free_component<M: Model>(c: *mut c_void, function: &str) {
    // SAFETY: this function's contract.
    let Some(component) = (unsafe { live::<M>(c) }) else {
        return;
    };
    // A free while another thread is inside a call would pull the memory from under it:
    // refused (the instance leaks, nothing is corrupted).
    let Some(busy) = component.enter(function) else {
        return;
    };
    // The tag is cleared first so that a second free, or a call racing this one, is
    // refused.
    if component.tag.swap(0, Ordering::AcqRel) != LIVE {
        return;
    }
    std::mem::forget(busy);
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: created by Box::into_raw in instantiate; this thread holds the busy flag
        // and cleared the tag, so no other call can reach it.
        unsafe {
            let comp = Box::from_raw(c.cast::<Component<M>>());
            for &p in &(*comp.inner.get()).saved {
                drop(Box::from_raw(p as *mut Snapshot));
            }
        }
    }));
}

/// The body of fmi2SetDebugLogging and fmi3SetDebugLogging: switches the named
/// categories (all with none) to `on`; NULL, non-UTF-8 or unknown names change nothing.
///
/// # Safety
/// `categories` is NULL (with `n` = 0) or points to `n` NULL or NUL-terminated strings.
pub unsafe fn set_categories<M: Model>(
    comp: &mut Inner<M>,
    on: bool,
    categories: *const *const c_char,
    n: usize,
) -> Result<(), CallError> {
    // SAFETY: this function's contract; `slice`/`c_str` check each pointer.
    let raw = unsafe { slice(categories, n, "categories")? };
    let mut names = Vec::with_capacity(raw.len());
    for &p in raw {
        // SAFETY: as above.
        let name = unsafe { c_str(p) }.ok_or_else(|| errors::bad_category("a name is NULL"))?;
        names.push(
            name.to_str()
                .map_err(|_| errors::bad_category("a name is not UTF-8"))?,
        );
    }
    comp.instance
        .logger
        .set_categories(on, &names)
        .map_err(|name| errors::unknown_category(name, &crate::categories::names()))
}

/// The strings of `vrs` into `out`, as C strings kept in `comp` until its next call.
pub fn get_strings<M: Model>(
    comp: &mut Inner<M>,
    vrs: &[u32],
    out: &mut [*const c_char],
) -> Result<(), CallError> {
    let strings: Vec<CString> = comp
        .instance
        .get_string(vrs)?
        .into_iter()
        .map(|s| CString::new(s.replace('\0', " ")).unwrap_or_default())
        .collect();
    comp.strings = strings;
    for (o, s) in out.iter_mut().zip(&comp.strings) {
        *o = s.as_ptr();
    }
    Ok(())
}

/// An importer's C strings as `&str`, or why each cannot be one (NULL, not UTF-8).
///
/// # Safety
/// Each pointer is NULL or NUL-terminated.
pub unsafe fn strings_in<'a>(values: &[*const c_char]) -> Vec<Result<&'a str, &'static str>> {
    values
        .iter()
        // SAFETY: this function's contract.
        .map(|&p| match unsafe { c_str(p) } {
            None => Err(errors::STRING_NULL),
            Some(s) => s.to_str().map_err(|_| errors::STRING_NOT_UTF8),
        })
        .collect()
}

/// Stores `snapshot` in `*slot`: reuses the state already there if it is one of ours.
///
/// # Safety
/// A non-null `slot` must point to a writable FMU-state pointer.
pub unsafe fn hand_out<M: Model>(
    comp: &mut Inner<M>,
    slot: *mut FmuState,
    snapshot: Snapshot,
) -> Result<(), CallError> {
    if slot.is_null() {
        return Err(errors::null_argument("FMUstate"));
    }
    // SAFETY: slot is a valid pointer to an FMU state.
    let existing = unsafe { *slot } as usize;
    if comp.saved.contains(&existing) {
        // SAFETY: registered pointers are live Box<Snapshot>s of this instance.
        unsafe { *(existing as *mut Snapshot) = snapshot };
    } else {
        let p = Box::into_raw(Box::new(snapshot));
        comp.saved.insert(p as usize);
        // SAFETY: as above.
        unsafe { *slot = p.cast() };
    }
    Ok(())
}

/// The snapshot behind an FMU-state pointer this instance handed out (any other pointer
/// is refused).
pub fn saved<'a, M: Model>(comp: &Inner<M>, state: FmuState) -> Result<&'a Snapshot, CallError> {
    if !comp.saved.contains(&(state as usize)) {
        return Err(errors::foreign_fmu_state());
    }
    // SAFETY: registered pointers are live Box<Snapshot>s of this instance.
    Ok(unsafe { &*(state as *const Snapshot) })
}

/// Frees the FMU state `*state` (one this instance handed out) and sets it to NULL;
/// NULL is a no-op.
///
/// # Safety
/// A non-null `state` must point to a readable and writable FMU-state pointer.
pub unsafe fn release<M: Model>(
    comp: &mut Inner<M>,
    state: *mut FmuState,
) -> Result<(), CallError> {
    // SAFETY: this function's contract; `saved` admits only pointers we boxed.
    unsafe {
        if state.is_null() || (*state).is_null() {
            return Ok(());
        }
        saved(comp, *state)?;
        comp.saved.remove(&(*state as usize));
        drop(Box::from_raw((*state).cast::<Snapshot>()));
        *state = std::ptr::null_mut();
    }
    Ok(())
}

/// The importer's out-argument `ptr` of one value (NULL refused, naming `what`).
///
/// # Safety
/// A non-null `ptr` must point to a writable value.
pub unsafe fn out<'a, T>(ptr: *mut T, what: &str) -> Result<&'a mut T, CallError> {
    // SAFETY: this function's contract.
    Ok(&mut unsafe { slice_mut(ptr, 1, what) }?[0])
}

impl<M: Model> Inner<M> {
    /// GetFMUstate: a snapshot of the instance into `*slot` (an FMU state of this instance
    /// there is overwritten, any other value replaced by a new one).
    ///
    /// # Safety
    /// A non-null `slot` must point to a writable FMU-state pointer.
    pub unsafe fn get_fmu_state(&mut self, slot: *mut FmuState) -> Result<(), CallError> {
        let snapshot = self.instance.snapshot();
        // SAFETY: this function's contract.
        unsafe { hand_out(self, slot, snapshot) }
    }

    /// SetFMUstate: the instance as `state` (one it handed out) saved it.
    pub fn set_fmu_state(&mut self, state: FmuState) -> Result<(), CallError> {
        let snapshot = saved(self, state)?;
        self.instance.restore(snapshot)
    }

    /// FreeFMUstate: frees `*slot` (one this instance handed out) and sets it to NULL.
    ///
    /// # Safety
    /// A non-null `slot` must point to a readable and writable FMU-state pointer.
    pub unsafe fn free_fmu_state(&mut self, slot: *mut FmuState) -> Result<(), CallError> {
        // SAFETY: this function's contract.
        unsafe { release(self, slot) }
    }

    /// SerializedFMUstateSize into `*size`.
    ///
    /// # Safety
    /// A non-null `size` must point to a writable `usize`.
    pub unsafe fn serialized_fmu_state_size(
        &mut self,
        state: FmuState,
        size: *mut usize,
    ) -> Result<(), CallError> {
        let bytes = Instance::<M>::serialize(saved(self, state)?);
        // SAFETY: this function's contract.
        *unsafe { out(size, "size") }? = bytes.len();
        Ok(())
    }

    /// SerializeFMUstate into the importer's buffer of `size` bytes (at least the
    /// serialized size).
    ///
    /// # Safety
    /// A non-null `buffer` must point to `size` writable bytes.
    pub unsafe fn serialize_fmu_state(
        &mut self,
        state: FmuState,
        buffer: *mut u8,
        size: usize,
    ) -> Result<(), CallError> {
        let bytes = Instance::<M>::serialize(saved(self, state)?);
        if size < bytes.len() {
            return Err(errors::buffer_too_small(size, bytes.len()));
        }
        // SAFETY: this function's contract.
        unsafe { slice_mut(buffer, bytes.len(), "serializedState") }?.copy_from_slice(&bytes);
        Ok(())
    }

    /// DeSerializeFMUstate: the `size` bytes at `bytes` into a new FMU state in `*slot`
    /// (truncated, corrupted or foreign bytes refused).
    ///
    /// # Safety
    /// A non-null `bytes` must point to `size` readable bytes, a non-null `slot` to a
    /// writable FMU-state pointer.
    pub unsafe fn deserialize_fmu_state(
        &mut self,
        bytes: *const u8,
        size: usize,
        slot: *mut FmuState,
    ) -> Result<(), CallError> {
        // SAFETY: this function's contract.
        let snapshot =
            Instance::<M>::deserialize(unsafe { slice(bytes, size, "serializedState") }?)?;
        // SAFETY: as above.
        unsafe { hand_out(self, slot, snapshot) }
    }

    /// CompletedIntegratorStep: its two flags (never an event, never the end) as the
    /// standard's booleans `truth`.
    ///
    /// # Safety
    /// Non-null pointers must point to writable booleans.
    pub unsafe fn completed_integrator_step<B>(
        &mut self,
        enter_event_mode: *mut B,
        terminate_simulation: *mut B,
        truth: fn(bool) -> B,
    ) -> Result<(), CallError> {
        // SAFETY: this function's contract.
        let (enter, terminate) = unsafe {
            (
                out(enter_event_mode, "enterEventMode")?,
                out(terminate_simulation, "terminateSimulation")?,
            )
        };
        let (e, t) = self.instance.completed_integrator_step();
        (*enter, *terminate) = (truth(e), truth(t));
        Ok(())
    }
}

/// The NUL-terminated text `make` gives, made once into `cell` and kept for the life of
/// the library (a model description, a documentation page a symbol hands out); NULL if
/// making it panics (a broken table: never unwind into C) or it holds a NUL.
pub fn cached_text(
    cell: &'static std::sync::OnceLock<Option<CString>>,
    make: impl FnOnce() -> String + std::panic::UnwindSafe,
) -> *const c_char {
    cell.get_or_init(|| catch_unwind(make).ok().and_then(|x| CString::new(x).ok()))
        .as_ref()
        .map_or(std::ptr::null(), |s| s.as_ptr())
}
