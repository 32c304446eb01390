//! A deadline for calls into an FMU's code. A foreign `doStep` that never returns cannot
//! be interrupted from Rust (its thread is inside C code, and unwinding through it is
//! undefined), so a tool that drives FMUs where the user cannot see each call (`twr
//! verify`'s thousands of cases, a region sweep) starts a watchdog: a thread that looks
//! at every thread's call in progress and, when one has run longer than the timeout,
//! hands an [`Overrun`] (the function, how long, what the caller was doing) to the tool,
//! which reports it and ends the process.
//!
//! The calls are marked by [`crate::Slave`] (every FMI call of either standard goes
//! through it); the caller names what it is doing with [`set_context`]. A mark is two
//! relaxed atomic stores against a clock the watchdog advances (no system call per FMI
//! call: a master makes millions); without a watchdog it is one atomic load.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, Weak};
use std::time::{Duration, Instant};

static ENABLED: AtomicBool = AtomicBool::new(false);
/// The watchdog's clock: ticks since it started (from 1; 0 marks "no call").
static NOW: AtomicU64 = AtomicU64::new(1);
static SLOTS: Mutex<Vec<Weak<Slot>>> = Mutex::new(Vec::new());

/// One thread's call in progress and its context.
struct Slot {
    /// The tick at which the call in progress started, 0 when none.
    started: AtomicU64,
    /// The function of the call in progress.
    function: AtomicPtr<&'static str>,
    context: Mutex<String>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

thread_local! {
    static SLOT: Arc<Slot> = {
        let slot = Arc::new(Slot {
            started: AtomicU64::new(0),
            function: AtomicPtr::new(std::ptr::null_mut()),
            context: Mutex::new(String::new()),
        });
        lock(&SLOTS).push(Arc::downgrade(&slot));
        slot
    };
}

/// A call that has not returned within the timeout.
#[derive(Clone, Debug, PartialEq)]
pub struct Overrun {
    /// The FMI function (`fmi2DoStep`, `fmi3DoStep`, ...).
    pub function: &'static str,
    /// How long it has been running at least \[s\].
    pub seconds: f64,
    /// What the calling thread said it was doing ([`set_context`]), or "".
    pub context: String,
}

impl std::fmt::Display for Overrun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} did not return within {:.0} s",
            self.function, self.seconds
        )?;
        if !self.context.is_empty() {
            write!(f, " ({})", self.context)?;
        }
        Ok(())
    }
}

/// A call in progress; it ends when dropped.
#[must_use = "the call is watched while the guard lives"]
pub struct Call(bool);

/// Marks the start of a call of `function` on this thread (watched if a watchdog runs).
/// `function` is a reference to a name with static storage (`&"fmi2DoStep"`).
#[inline]
pub fn call(function: &'static &'static str) -> Call {
    if !ENABLED.load(Ordering::Relaxed) {
        return Call(false);
    }
    SLOT.with(|s| {
        s.function
            .store(std::ptr::from_ref(function).cast_mut(), Ordering::Relaxed);
        s.started
            .store(NOW.load(Ordering::Relaxed), Ordering::Release);
    });
    Call(true)
}

impl Drop for Call {
    #[inline]
    fn drop(&mut self) {
        if self.0 {
            SLOT.with(|s| s.started.store(0, Ordering::Release));
        }
    }
}

/// What this thread is doing, for the report of a call that hangs ("law `reset`, case
/// 12"). Kept until the next call of this function.
pub fn set_context(text: impl Into<String>) {
    if ENABLED.load(Ordering::Relaxed) {
        let text = text.into();
        SLOT.with(|s| *lock(&s.context) = text);
    }
}

/// Whether a watchdog runs in this process.
pub fn running() -> bool {
    ENABLED.load(Ordering::Relaxed)
}

/// Starts the watchdog: from now on each call that runs longer than `timeout` is handed
/// to `on_overrun`, once (a tool's handler reports it and ends the process). A second
/// start is refused (one watchdog per process).
pub fn start(
    timeout: Duration,
    on_overrun: impl Fn(Overrun) + Send + 'static,
) -> std::io::Result<()> {
    if ENABLED.swap(true, Ordering::SeqCst) {
        return Err(std::io::Error::other("a watchdog already runs"));
    }
    let tick = (timeout / 20).clamp(Duration::from_millis(5), Duration::from_millis(250));
    let limit = (timeout.as_secs_f64() / tick.as_secs_f64()).ceil() as u64;
    std::thread::Builder::new()
        .name("twr-watchdog".into())
        .spawn(move || {
            let begun = Instant::now();
            let mut reported: HashMap<usize, u64> = HashMap::new();
            loop {
                std::thread::sleep(tick);
                // The clock counts real time, not loop turns (a sleep may last longer).
                let now = 1 + (begun.elapsed().as_secs_f64() / tick.as_secs_f64()) as u64;
                NOW.store(now, Ordering::Relaxed);
                for o in overruns(now, limit, tick, &mut reported) {
                    on_overrun(o);
                }
            }
        })?;
    Ok(())
}

/// The calls that started more than `limit` ticks before `now` and were not reported
/// yet (`reported`: the start tick reported per slot); dead threads are forgotten.
fn overruns(
    now: u64,
    limit: u64,
    tick: Duration,
    reported: &mut HashMap<usize, u64>,
) -> Vec<Overrun> {
    let mut slots = lock(&SLOTS);
    slots.retain(|w| w.strong_count() > 0);
    let mut found = Vec::new();
    for slot in slots.iter().filter_map(Weak::upgrade) {
        let started = slot.started.load(Ordering::Acquire);
        let key = Arc::as_ptr(&slot) as usize;
        if started == 0 || now.saturating_sub(started) <= limit {
            continue;
        }
        if reported.insert(key, started) == Some(started) {
            continue;
        }
        let function = slot.function.load(Ordering::Relaxed);
        let function = if function.is_null() {
            "an FMI function"
        } else {
            // SAFETY: only `call` stores here, always a `&'static &'static str`.
            unsafe { *function }
        };
        found.push(Overrun {
            function,
            seconds: (now - started) as f64 * tick.as_secs_f64(),
            context: lock(&slot.context).clone(),
        });
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    #[test]
    fn a_call_that_hangs_is_reported_once_with_its_context() {
        let (tx, rx) = mpsc::channel();
        start(Duration::from_millis(200), move |o| {
            let _ = tx.send(o);
        })
        .unwrap();
        assert!(
            start(Duration::from_secs(1), |_| {}).is_err(),
            "one per process"
        );
        assert!(running());
        for _ in 0..1000 {
            let _c = call(&"fmi2GetReal");
        }
        set_context("law `reset`, case 12");
        // A name no other test's call has (they may run in this process meanwhile).
        let hung = call(&"testHangingCall");
        let mine = |rx: &mpsc::Receiver<Overrun>, wait| {
            std::iter::from_fn(|| rx.recv_timeout(wait).ok())
                .find(|o| o.function == "testHangingCall")
        };
        let o = mine(&rx, Duration::from_secs(10)).expect("reported");
        assert_eq!(o.context, "law `reset`, case 12");
        assert!(o.seconds >= 0.2, "{o:?}");
        assert!(o.to_string().contains("did not return within"), "{o}");
        assert!(
            mine(&rx, Duration::from_millis(600)).is_none(),
            "reported once"
        );
        drop(hung);
    }
}
