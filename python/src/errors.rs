//! Errors as Python exceptions: bad input (what the CLI exits with code 2 for,
//! [`apps::failure::exit_code`]) is `ValueError`, a failure at run time `RuntimeError`; the
//! message is the CLI's one line (without its `snwfc: error: ` prefix).

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// The Python exception of `e`, classified and worded as the CLI does.
pub fn to_py(e: impl Into<anyhow::Error>) -> PyErr {
    let e: anyhow::Error = e.into();
    let msg = format!("{e:#}").replace('\n', " ");
    if apps::failure::exit_code(&e) == apps::failure::BAD_INPUT {
        PyValueError::new_err(msg)
    } else {
        PyRuntimeError::new_err(msg)
    }
}

/// `Result<T, E>` to `PyResult<T>` through [`to_py`].
pub trait IntoPy<T> {
    /// The value, or its error as a Python exception.
    fn py(self) -> pyo3::PyResult<T>;
}

impl<T, E: Into<anyhow::Error>> IntoPy<T> for Result<T, E> {
    fn py(self) -> pyo3::PyResult<T> {
        self.map_err(to_py)
    }
}
