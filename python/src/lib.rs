//! `blurlab._native`: the library's entry points for Python, on numpy arrays. The package
//! `blurlab` (`python/blurlab/__init__.py`) wraps them: it turns what a user passes (any dtype,
//! order or stride) into float64 planes, and the dicts returned here into result objects.
//!
//! Every function that can take long runs its work on a thread of its own while the calling
//! thread waits without the GIL, checking for signals: Ctrl-C stops the work
//! ([`blurlab::progress::interrupt`]) and raises `KeyboardInterrupt`. A bad input raises
//! `ValueError` with the message the command line prints; a file that cannot be read or written,
//! `OSError`.

mod arrays;
mod calls;
mod measure;
mod models;
mod scenes;

use pyo3::prelude::*;

/// The module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(models::psf, m)?)?;
    m.add_function(wrap_pyfunction!(models::transfer, m)?)?;
    m.add_function(wrap_pyfunction!(models::mtf_section, m)?)?;
    m.add_function(wrap_pyfunction!(models::blur, m)?)?;
    m.add_function(wrap_pyfunction!(measure::sfr, m)?)?;
    m.add_function(wrap_pyfunction!(measure::check, m)?)?;
    m.add_function(wrap_pyfunction!(scenes::render, m)?)?;
    m.add_function(wrap_pyfunction!(scenes::scenes, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::decode_codes, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::read_picture, m)?)?;
    m.add_function(wrap_pyfunction!(calls::set_memory_budget, m)?)?;
    m.add_function(wrap_pyfunction!(calls::memory_budget, m)?)?;
    Ok(())
}
