//! One error type for the library. Input errors name the field, the value and what was
//! expected; the CLI maps them to exit status 2 (the project's rule for bad input).

use std::path::PathBuf;

/// Errors raised by blurlab.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter is out of its domain (NaN, negative, zero, inconsistent).
    #[error("invalid `{field}` = {value}: expected {expected}")]
    Invalid {
        /// Dotted path of the field, e.g. `motion.period`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What the field accepts.
        expected: String,
    },
    /// A spec string could not be parsed (syntax, unknown kind or key).
    #[error("cannot parse spec `{spec}`: {message}")]
    Parse {
        /// The spec as given.
        spec: String,
        /// What went wrong, naming the key where known.
        message: String,
    },
    /// A file's text does not parse as what it should hold: where (`file:line:column`), the
    /// field's dotted path when known, and what was wrong.
    #[error("{at}: {}{message}", if field.is_empty() { String::new() } else { format!("`{field}`: ") })]
    Syntax {
        /// `file:line:column`.
        at: String,
        /// Dotted path of the field, e.g. `camera.width` (empty where the text broke before
        /// any field).
        field: String,
        /// What went wrong.
        message: String,
    },
    /// The PSF's bounding box is larger than the configured cap.
    #[error("PSF extent {} px along {axis} exceeds the cap `max-extent` = {cap} px", number_text(*extent))]
    TooLarge {
        /// Extent in pixels, as computed (`inf` when it overflows).
        extent: f64,
        /// "x" or "y".
        axis: &'static str,
        /// The cap in force.
        cap: usize,
    },
    /// An operation was asked of a model that has no closed form for it.
    #[error("{0}")]
    Unsupported(String),
    /// Reading or writing a file failed.
    #[error("cannot write {path}: {message}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        message: String,
    },
    /// The job was stopped by [`crate::progress::interrupt`] (a binding's Ctrl-C) before it
    /// finished; what it had computed is dropped.
    #[error("interrupted")]
    Interrupted,
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(field: impl Into<String>, value: impl ToString, expected: impl Into<String>) -> Self {
        Error::Invalid {
            field: field.into(),
            value: short_number(value.to_string()),
            expected: expected.into(),
        }
    }

    /// Whether the error is the caller's input (exit status 2) rather than the environment's.
    pub fn is_input_error(&self) -> bool {
        !matches!(self, Error::Io { .. } | Error::Interrupted)
    }
}

/// A number as a reader wants it: whole numbers below 10¹⁵ in full, others in scientific notation.
fn number_text(x: f64) -> String {
    if x.is_finite() && x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{x:.0}")
    } else {
        format!("{x:e}")
    }
}

/// A value as a user writes it: `f64`'s `Display` spells 1e-320 and 1e300 with hundreds of
/// digits, so a number longer than 24 characters is shown in scientific notation instead.
fn short_number(text: String) -> String {
    match text.parse::<f64>() {
        Ok(x) if text.len() > 24 => number_text(x),
        _ => text,
    }
}

/// Result alias.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite, naming `field` otherwise.
pub fn finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(field, value, "a finite number"))
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(field, value, "a finite number > 0"))
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(field, value, "a finite number >= 0"))
    }
}
