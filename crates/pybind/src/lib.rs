//! Python bindings of opspace, built by maturin into `opspace._native`. The bindings hold
//! no mathematics: every number comes from the `opspace` crate. One file per Python
//! class or concern:
//!
//! * `errors`: the exception hierarchy and the mapping of Rust errors onto it;
//! * `convert`: array-likes in (checked), NumPy arrays out, JSON summaries as dicts;
//! * `model`: `Model` (loading, names, limits, the rigid-body algorithms), holding the
//!   immutable model in an `Arc` shared with every object made from it;
//! * `dynamics`: `Model`'s kinematics and dynamics at one configuration;
//! * `centroidal`: `Model`'s centre of mass and centroidal momentum at one state;
//! * `derived`: variants of a model (`with_gravity`, `subtree`, `with_link_inertia`)
//!   recorded for its pickle, and the link and body inertias;
//! * `opspace`: `Model`'s operational-space methods and their task cache;
//! * `batch`: `Model`'s batch methods (GIL released, all cores);
//! * `visuals`: the geoms of an MJCF file, for the viewer;
//! * `macro_mini`, `controller`, `whole_body`, `priority`, `testbed`, `scenarios`: the
//!   other classes and functions.
//!
//! Arrays: inputs are 1-D/2-D float arrays or sequences (converted to contiguous
//! float64 once); outputs are new NumPy float64 arrays in C order.
#![allow(unsafe_code)] // pyo3's generated glue

use pyo3::prelude::*;

mod args;
mod batch;
mod centroidal;
mod controller;
mod convert;
mod derived;
mod dynamics;
mod edits;
mod errors;
mod macro_mini;
mod model;
mod opset;
mod opspace;
mod pool;
mod priority;
mod qp;
mod scenarios;
mod task_cache;
mod testbed;
mod visuals;
mod whole_body;

/// `True` when this process runs the vector kernels (the single calls' AVX2 sweeps and
/// the batches' four configurations side by side): an x86-64 CPU with AVX2 and FMA, and
/// `OPSPACE_SIMD` not `0` when opspace was imported. Results agree with the scalar code
/// to rounding either way.
#[pyfunction]
fn vector_kernels() -> bool {
    ::opspace::vector_kernels()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_function(wrap_pyfunction!(errors::_internal_panic_for_tests, m)?)?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<model::PyJoint>()?;
    m.add_function(wrap_pyfunction!(model::_model_from_recipe, m)?)?;
    m.add_class::<macro_mini::PyMacroMini>()?;
    m.add_class::<macro_mini::PyMacroMiniResult>()?;
    m.add_function(wrap_pyfunction!(macro_mini::_macro_mini_result, m)?)?;
    m.add_function(wrap_pyfunction!(macro_mini::stacked_macro_mini, m)?)?;
    m.add_class::<opset::PyOpSet>()?;
    m.add_function(wrap_pyfunction!(opset::_operational_space_result, m)?)?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<whole_body::PyWholeBody>()?;
    m.add_function(wrap_pyfunction!(whole_body::contact_macro_mini, m)?)?;
    m.add_function(wrap_pyfunction!(controller::_controller, m)?)?;
    m.add_class::<priority::PyPriorityController>()?;
    m.add_function(wrap_pyfunction!(priority::_priority_controller, m)?)?;
    m.add_class::<testbed::PyTestbed>()?;
    m.add_function(wrap_pyfunction!(testbed::_testbed_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(
        scenarios::scenario_dynamic_consistency,
        m
    )?)?;
    m.add_function(wrap_pyfunction!(
        scenarios::scenario_dextrous_coordination,
        m
    )?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_effective_mass, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_prismatic_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_priority, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_limits, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_standing, m)?)?;
    m.add_function(wrap_pyfunction!(qp::solve_qp, m)?)?;
    m.add_function(wrap_pyfunction!(visuals::mjcf_visual_geoms, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_mobile, m)?)?;
    m.add_function(wrap_pyfunction!(vector_kernels, m)?)?;
    Ok(())
}
