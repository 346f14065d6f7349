//! `opspace.Testbed`: the rapier testbed, the same model simulated under joint torques.

use numpy::PyArray1;
use opspace::sim::{Testbed, TestbedOptions};
use pyo3::prelude::*;

use crate::convert::{to_np1, vec1};
use crate::errors::sim_err;
use crate::model::PyModel;

/// The rapier testbed: the same model simulated under joint torques.
#[pyclass(name = "Testbed", module = "opspace", unsendable)]
pub struct PyTestbed {
    tb: Testbed,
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
                tb: Testbed::new(&model.model, options).map_err(sim_err)?,
            })
        })
    }

    /// Sets joint positions (length `nq`) and velocities (length `nv`; child-frame
    /// twists for free-flyer and planar joints, as everywhere).
    fn set_state(&mut self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let (nq, n) = (self.tb.nq(), self.tb.dof());
            self.tb
                .set_state(&vec1(q, "q", nq)?, &vec1(v, "v", n)?)
                .map_err(sim_err)
        })
    }

    /// One step under joint torques.
    fn step(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let n = self.tb.dof();
            self.tb.step(&vec1(tau, "tau", n)?).map_err(sim_err)
        })
    }

    /// Joint positions (length `nq`).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, self.tb.q())
    }

    /// Joint velocities.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, self.tb.qd())
    }

    /// Simulated time.
    #[getter]
    fn time(&self) -> f64 {
        self.tb.time()
    }
}
