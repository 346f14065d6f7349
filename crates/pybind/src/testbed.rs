//! `opspace.Testbed`: the rapier testbed, the same model simulated under joint torques.
//! Shared between threads behind a mutex (a call from another thread waits, or fails
//! with an `opspace.Error` if the testbed is in use); pickled as its model, options and
//! state.

use std::sync::Mutex;

use numpy::PyArray1;
use opspace::sim::{Testbed, TestbedOptions};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{to_np1, vec1};
use crate::errors::sim_err;
use crate::model::PyModel;

/// The rapier testbed: the same model simulated under joint torques.
#[pyclass(name = "Testbed", module = "opspace")]
pub struct PyTestbed {
    tb: Mutex<Testbed>,
    model: PyModel,
    limits: bool,
}

impl PyTestbed {
    /// The testbed, or an `opspace.Error` when another thread holds it.
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Testbed>> {
        match self.tb.try_lock() {
            Ok(g) => Ok(g),
            Err(std::sync::TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(std::sync::TryLockError::WouldBlock) => Err(crate::errors::Error::new_err(
                "this Testbed is being stepped by another thread; give each thread its own Testbed",
            )),
        }
    }
}

#[pymethods]
impl PyTestbed {
    /// `limits`: enforce the model's joint limits in rapier.
    #[new]
    #[pyo3(signature = (model, dt=1e-3, limits=false))]
    fn new(model: &PyModel, dt: f64, limits: bool) -> PyResult<Self> {
        crate::errors::guard(|| {
            let options = if limits {
                TestbedOptions::with_limits(dt)
            } else {
                TestbedOptions::free(dt)
            };
            Ok(Self {
                tb: Mutex::new(Testbed::new(&model.model, options).map_err(sim_err)?),
                model: model.share(),
                limits,
            })
        })
    }

    /// Sets joint positions (length `nq`) and velocities (length `nv`; child-frame
    /// twists for free-flyer and planar joints, as everywhere).
    fn set_state(&self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let mut tb = self.lock()?;
            let (nq, n) = (tb.nq(), tb.dof());
            tb.set_state(&vec1(q, "q", nq)?, &vec1(v, "v", n)?)
                .map_err(sim_err)
        })
    }

    /// One step under joint torques (length `nv`).
    fn step(&self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let mut tb = self.lock()?;
            let n = tb.dof();
            tb.step(&vec1(tau, "tau", n)?).map_err(sim_err)
        })
    }

    /// Joint positions (length `nq`).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(to_np1(py, self.lock()?.q()))
    }

    /// Joint velocities (length `nv`).
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(to_np1(py, self.lock()?.v()))
    }

    /// Deprecated: the joint velocities `v` (the old spelling).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::deprecated(py, c"Testbed.qd is deprecated: use Testbed.v")?;
        self.v(py)
    }

    /// Simulated time.
    #[getter]
    fn time(&self) -> PyResult<f64> {
        Ok(self.lock()?.time())
    }

    /// The time step.
    #[getter]
    fn dt(&self) -> PyResult<f64> {
        Ok(self.lock()?.dt())
    }

    /// Pickling: the model, the options and the state `(q, v, time)`; the unpickled
    /// testbed continues from that state (rapier keeps no other state for a multibody
    /// without contacts).
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let tb = self.lock()?;
        let ctor = py
            .import("opspace._native")?
            .getattr("_testbed_from_state")?;
        let args = (
            Py::new(py, self.model.share())?,
            tb.dt(),
            self.limits,
            tb.q().to_vec(),
            tb.v().to_vec(),
            tb.time(),
        )
            .into_pyobject(py)?;
        Ok((ctor, args))
    }
}

/// A testbed from its pickle: the model, the options and the state.
#[pyfunction]
pub fn _testbed_from_state(
    model: &PyModel,
    dt: f64,
    limits: bool,
    q: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
    time: f64,
) -> PyResult<PyTestbed> {
    let tb = PyTestbed::new(model, dt, limits)?;
    tb.set_state(q, v)?;
    crate::errors::guard(|| tb.lock()?.set_time(time).map_err(sim_err))?;
    Ok(tb)
}
