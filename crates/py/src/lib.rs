//! The `pbd` Python module. Each submodule mirrors one Rust crate with the same names.

use pyo3::prelude::*;

mod convert;
mod dmp;
mod dualarm;
mod learn;
mod log;
mod quat;
mod skill;

#[pymodule]
fn _pbd(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    quat::register(m)?;
    dmp::register(m)?;
    log::register(m)?;
    dualarm::register(m)?;
    learn::register(m)?;
    Ok(())
}
