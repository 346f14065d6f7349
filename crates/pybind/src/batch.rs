//! The batch methods of `opspace.Model`: one call over the N rows of a configuration
//! array, the GIL released and the rows spread over all cores (rayon), each worker with
//! its own workspace; results are written into one buffer per output array.

use numpy::ndarray::{Array3, ArrayD};
use numpy::{IntoPyArray, PyArray3};
use opspace::control::OpSpace;
use opspace::nalgebra::{Dim, Matrix, RawStorage};
use opspace::{self as ops, Data, Error};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::convert::{mat2, point};
use crate::errors::dim_err;
use crate::errors::{map_err, map_row_err};
use crate::model::PyModel;
use crate::opspace::task;
use crate::pool;

#[pymethods]
impl PyModel {
    /// A(q) for each row of `qs` (N, dof) → (N, dof, dof); the GIL is released and the
    /// rows are spread over all cores.
    fn mass_matrix_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let qs = mat2(qs, "qs", n)?;
            let count = qs.nrows();
            let flat_q: Vec<f64> = qs.iter().copied().collect();
            let model = &*self.model;
            let mut out = vec![0.0; count * n * n];
            if n > 0 {
                let res: Result<(), (usize, Error)> = py.detach(|| {
                    pool::install(|| {
                        out.par_chunks_mut(n * n)
                            .zip(flat_q.par_chunks(n))
                            .enumerate()
                            .with_min_len(64)
                            .try_for_each_init(
                                || Data::new(model),
                                |data, (row, (dst, q))| {
                                    let a = ops::crba(model, data, q).map_err(|e| (row, e))?;
                                    // A is symmetric: its column-major storage is its row-major one.
                                    dst.copy_from_slice(a.as_slice());
                                    Ok(())
                                },
                            )
                    })
                });
                res.map_err(map_row_err)?;
            }
            Ok(Array3::from_shape_vec((count, n, n), out)
                .map_err(|e| PyValueError::new_err(e.to_string()))?
                .into_pyarray(py))
        })
    }

    /// The `operational_space` dict for each row of `qs`, `vs` (N, dof): the same keys,
    /// stacked arrays with a leading N axis. GIL released, rows spread over all cores.
    #[pyo3(signature = (qs, vs, frame, position_only=false, offset=None))]
    fn operational_space_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        vs: &Bound<'py, PyAny>,
        frame: &str,
        position_only: bool,
        offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let qs = mat2(qs, "qs", n)?;
            let vs = mat2(vs, "vs", n)?;
            if qs.nrows() != vs.nrows() {
                return Err(dim_err(format!(
                    "qs has {} rows but vs has {}",
                    qs.nrows(),
                    vs.nrows()
                )));
            }
            let p = point(&self.model, frame, offset)?;
            let proto = OpSpace::new(&self.model, task(p, position_only)).map_err(map_err)?;
            let m = proto.dim();
            let shapes: [(&str, Vec<usize>); 10] = [
                ("A", vec![n, n]),
                ("J", vec![m, n]),
                ("Lambda", vec![m, m]),
                ("Jbar", vec![n, m]),
                ("NT", vec![n, n]),
                ("b", vec![n]),
                ("g", vec![n]),
                ("jdot_qdot", vec![m]),
                ("mu", vec![m]),
                ("p", vec![m]),
            ];
            let row_len: usize = shapes
                .iter()
                .map(|(_, s)| s.iter().product::<usize>())
                .sum();
            let count = qs.nrows();
            let model = &*self.model;
            let mut rows = vec![0.0; count * row_len];
            let (flat_q, flat_v): (Vec<f64>, Vec<f64>) =
                (qs.iter().copied().collect(), vs.iter().copied().collect());
            let res: Result<(), (usize, Error)> = py.detach(|| {
                pool::install(|| {
                    rows.par_chunks_mut(row_len.max(1))
                        .zip(flat_q.par_chunks(n.max(1)).zip(flat_v.par_chunks(n.max(1))))
                        .enumerate()
                        .with_min_len(16)
                        .try_for_each_init(
                            || (Data::new(model), proto.clone()),
                            |(data, os), (row, (dst, (q, v)))| {
                                os.compute(model, data, q, v).map_err(|e| (row, e))?;
                                let mut w = RowWriter { dst, at: 0 };
                                w.matrix(data.mass_matrix());
                                w.matrix(os.jacobian());
                                w.matrix(&os.lambda());
                                w.matrix(os.jbar());
                                w.matrix(os.null_space_transpose());
                                w.slice(os.bias().as_slice());
                                w.slice(os.gravity().as_slice());
                                w.slice(os.jdot_qdot());
                                w.slice(os.mu());
                                w.slice(os.p());
                                Ok(())
                            },
                        )
                })
            });
            res.map_err(map_row_err)?;
            let d = PyDict::new(py);
            let mut offset_in_row = 0;
            for (name, shape) in shapes {
                let size: usize = shape.iter().product();
                let mut flat = Vec::with_capacity(count * size);
                for row in rows.chunks(row_len.max(1)).take(count) {
                    flat.extend_from_slice(&row[offset_in_row..offset_in_row + size]);
                }
                offset_in_row += size;
                let mut full = vec![count];
                full.extend(shape);
                let arr = ArrayD::from_shape_vec(full, flat)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                d.set_item(name, arr.into_pyarray(py))?;
            }
            Ok(d)
        })
    }
}

/// Writes matrices (row-major) and vectors one after the other into a row of the batch
/// buffer.
struct RowWriter<'a> {
    dst: &'a mut [f64],
    at: usize,
}

impl RowWriter<'_> {
    fn matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(&mut self, m: &Matrix<f64, R, C, S>) {
        let (r, c) = m.shape();
        for i in 0..r {
            for j in 0..c {
                self.dst[self.at + i * c + j] = m[(i, j)];
            }
        }
        self.at += r * c;
    }

    fn slice(&mut self, s: &[f64]) {
        self.dst[self.at..self.at + s.len()].copy_from_slice(s);
        self.at += s.len();
    }
}
