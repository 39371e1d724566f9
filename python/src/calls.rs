//! How a call into the library runs: on a thread of its own while the caller waits without the
//! GIL, stopped by Ctrl-C, its errors turned into Python's exceptions with the CLI's messages.

use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The Python exception for a library error: the CLI's message, as `ValueError` for the
/// caller's input and `OSError` for the file system's refusals. A field the CLI names by its
/// flag is named by the keyword a Python caller wrote (`--kernel-origin` is `kernel_origin`,
/// `--relative-error` is `tolerance`).
pub(crate) fn to_py(e: blurlab::Error) -> PyErr {
    let e = match e {
        blurlab::Error::Invalid { field, value, expected } => blurlab::Error::Invalid {
            field: match field.as_str() {
                "relative-error" => "tolerance".to_string(),
                // The flags that are keywords here; a scene file's own keys (`max-depth`) stay.
                "kernel-origin" | "max-extent" => field.replace('-', "_"),
                _ => field,
            },
            value,
            // The budget is set from Python by a function, not a flag.
            expected: expected.replace("`--max-memory` changes", "`blurlab.set_memory_budget` changes"),
        },
        e => e,
    };
    match e {
        blurlab::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        blurlab::Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
        e => PyValueError::new_err(e.to_string()),
    }
}

/// How often the waiting thread takes the GIL back to look for a signal.
const SIGNALS: Duration = Duration::from_millis(50);

/// How soon, at most, the waiting thread notices that the work is done.
const WAKE: Duration = Duration::from_millis(1);

/// Runs `work` on a thread of its own while this one waits without the GIL; a signal handler
/// that raises (Ctrl-C's `KeyboardInterrupt`) interrupts the work, which ends at its next check,
/// and its exception is raised here.
pub(crate) fn run<T: Send>(py: Python<'_>, work: impl FnOnce() -> blurlab::Result<T> + Send) -> PyResult<T> {
    let done = AtomicBool::new(false);
    std::thread::scope(|s| {
        let job = s.spawn(|| {
            let out = work();
            done.store(true, Ordering::Release);
            out
        });
        loop {
            let finished = py.detach(|| {
                let start = std::time::Instant::now();
                while !done.load(Ordering::Acquire) && start.elapsed() < SIGNALS {
                    std::thread::sleep(WAKE);
                }
                done.load(Ordering::Acquire)
            });
            if finished {
                return match job.join() {
                    Ok(out) => out.map_err(to_py),
                    Err(_) => Err(PyRuntimeError::new_err(
                        "blurlab: internal error (a panic); please report it",
                    )),
                };
            }
            if let Err(signal) = py.check_signals() {
                blurlab::progress::interrupt();
                let _ = py.detach(|| job.join());
                blurlab::progress::clear_interrupt();
                return Err(signal);
            }
        }
    })
}

/// Sets the memory budget every large allocation is checked against (`--max-memory`): a number
/// of bytes, or a size such as `"512MiB"` or `"8GiB"`; at least 1 MiB.
#[pyfunction]
pub(crate) fn set_memory_budget(size: &Bound<'_, PyAny>) -> PyResult<()> {
    let bytes = match size.extract::<u64>() {
        Ok(b) => b,
        Err(_) => {
            let text: String = size.extract().map_err(|_| {
                PyValueError::new_err("invalid `size`: expected bytes (an int) or a size such as \"512MiB\"")
            })?;
            blurlab::budget::parse_size(&text).map_err(to_py)?
        }
    };
    if bytes < 1 << 20 {
        return Err(to_py(blurlab::Error::invalid(
            "size",
            bytes,
            "a budget of at least 1 MiB (1048576 bytes)",
        )));
    }
    blurlab::budget::set_memory_budget(bytes);
    Ok(())
}

/// The memory budget in bytes: what `set_memory_budget` set, else half the machine's memory.
#[pyfunction]
pub(crate) fn memory_budget() -> u64 {
    blurlab::budget::memory_budget()
}
