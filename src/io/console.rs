//! Standard output and error that never panic. `println!` panics when stdout is closed (`blurlab paths
//! fig7 | head -1`) or full (`> /dev/full`); [`outln!`](crate::outln) instead drops text quietly
//! once the reader has gone (a broken pipe is the reader's choice, not a failure) and records
//! any other failure, which the CLI reports as an I/O error (exit 1) when the command ends.
//! [`errln!`](crate::errln) writes to stderr and drops what a closed or full stderr cannot take:
//! there is nowhere left to report that failure.

use crate::error::Error;
use std::io::Write;
use std::sync::Mutex;

/// The first stdout failure other than a broken pipe, if any.
static FAILURE: Mutex<Option<String>> = Mutex::new(None);

/// Writes `args` to stdout and flushes; see the module's note for what happens on failure.
pub fn write_stdout(args: std::fmt::Arguments) {
    let mut out = std::io::stdout().lock();
    let result = out.write_fmt(args).and_then(|_| out.flush());
    if let Err(e) = result {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            let mut failure = FAILURE.lock().unwrap_or_else(|p| p.into_inner());
            failure.get_or_insert_with(|| e.to_string());
        }
    }
}

/// The first stdout failure (not a broken pipe) since the program started, as an I/O error.
pub fn stdout_failure() -> Option<Error> {
    let failure = FAILURE.lock().unwrap_or_else(|p| p.into_inner());
    failure.as_ref().map(|message| Error::Io {
        path: "stdout".into(),
        message: message.clone(),
    })
}

/// Writes `args` to stderr, ignoring failure (see the module's note).
pub fn write_stderr(args: std::fmt::Arguments) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_fmt(args).and_then(|_| err.flush());
}

/// `println!` to stdout without panicking (see [`write_stdout`]).
#[macro_export]
macro_rules! outln {
    () => { $crate::io::write_stdout(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::io::write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `print!` to stdout without panicking (see [`write_stdout`]).
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => { $crate::io::write_stdout(format_args!($($arg)*)) };
}

/// `eprintln!` to stderr without panicking (see [`write_stderr`]).
#[macro_export]
macro_rules! errln {
    () => { $crate::io::write_stderr(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::io::write_stderr(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `blurlab::err!` to stderr without panicking (see [`write_stderr`]).
#[macro_export]
macro_rules! err {
    ($($arg:tt)*) => { $crate::io::write_stderr(format_args!($($arg)*)) };
}
