//! Long work off the GIL and stoppable by Ctrl-C: the work runs on a worker thread while
//! the calling thread, with the GIL released, waits for it and every 50 ms lets Python run
//! its signal handlers. A `KeyboardInterrupt` (or any exception a handler raises) sets the
//! interrupt flag the libraries poll, and the work then stops within a second keeping what
//! it has, which the caller hands back on the exception.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use pyo3::prelude::*;

use crate::error::error;

/// How often the waiting thread lets Python handle signals: well within the second that a
/// Ctrl-C may take, and rare enough to cost nothing.
const POLL: Duration = Duration::from_millis(50);

/// How the work ended.
pub struct Finished<T> {
    /// What the work returned (partial if it was interrupted).
    pub value: T,
    /// The exception a signal handler raised while the work ran (a `KeyboardInterrupt` for
    /// Ctrl-C), after which the work was asked to stop.
    pub signal: Option<PyErr>,
}

/// Runs `work` on a worker thread with the GIL released; see the module's documentation.
/// `interrupt` is the flag `work` polls. A panic in the work becomes a `tandem.Error`.
pub fn interruptible<T, F>(
    py: Python<'_>,
    interrupt: &Arc<AtomicBool>,
    work: F,
) -> PyResult<Finished<T>>
where
    T: Send,
    F: FnOnce() -> T + Send,
{
    // Set when the work ends, even by a panic, so that the wait ends at once (no sleeping
    // out the poll interval after a short solve).
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let mark_done = MarkDone(&done);
            let value = work();
            drop(mark_done);
            value
        });
        let mut signal: Option<PyErr> = None;
        loop {
            let finished = py.detach(|| {
                let (lock, cvar) = &done;
                let guard = lock.lock().unwrap_or_else(|p| p.into_inner());
                let (guard, _) = cvar
                    .wait_timeout_while(guard, POLL, |finished| !*finished)
                    .unwrap_or_else(|p| p.into_inner());
                *guard
            });
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                interrupt.store(true, Ordering::SeqCst);
                // A second Ctrl-C while the work winds down changes nothing: the first
                // exception is the one raised.
                signal.get_or_insert(e);
            }
        }
        match worker.join() {
            Ok(value) => Ok(Finished { value, signal }),
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "a panic".to_string());
                Err(error(format!(
                    "internal error (a bug in tandem, please report it): {what}"
                )))
            }
        }
    })
}

/// Marks the work done when dropped, which a panic does too.
struct MarkDone<'a>(&'a (Mutex<bool>, Condvar));

impl Drop for MarkDone<'_> {
    fn drop(&mut self) {
        let (lock, cvar) = self.0;
        *lock.lock().unwrap_or_else(|p| p.into_inner()) = true;
        cvar.notify_all();
    }
}
