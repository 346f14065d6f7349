//! The batch methods of `opspace.Model`: one call over the N rows of configuration
//! (and velocity, acceleration, torque) arrays, with the GIL released and the rows
//! spread over all cores (rayon), each worker with its own workspace. Every result has
//! a leading N axis on the single call's; each is written straight into its NumPy
//! array, which may be the caller's (`out=`, reused across calls). A failing row is
//! named in the error.

use std::mem::MaybeUninit;

use numpy::ndarray::Array2;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use opspace::control::OpSpace;
use opspace::nalgebra::{Dim, Matrix, RawStorage};
use opspace::{self as ops, Data, Error};
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedStr;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::convert::{batch_rows, check_batch_size, point, regularization};
use crate::errors::{dim_err, map_err, map_row_err};
use crate::model::PyModel;
use crate::pool;
use crate::task_cache::task;

/// The result array: a new one of `shape` (`true`: made here, not yet written), or the
/// caller's `out` (`false`), which must be a writeable, C-contiguous float64 array of
/// exactly that shape.
///
/// A new array is made uninitialized, like `numpy.empty`: its memory is then usually a
/// block the allocator had already mapped, where zeroed memory (`numpy.zeros`) is fresh
/// pages, each faulted in by the first worker that writes it, which costs a batch of
/// small matrices a tenth of its time. [`for_rows`] writes every number before the
/// array is returned.
pub(crate) fn output<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    shape: &[usize],
) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, bool)> {
    check_batch_size(shape)?;
    let Some(o) = out.filter(|o| !o.is_none()) else {
        // SAFETY: the elements are uninitialized; nothing reads them or makes a reference
        // to them before they are written (`for_rows`, `uninit`).
        return Ok((unsafe { PyArrayDyn::<f64>::new(py, shape, false) }, true));
    };
    // Not a float64 array at all (a list, a complex or integer array): the wrong type.
    let a = o.cast::<PyArrayDyn<f64>>().map_err(|_| {
        crate::errors::type_err(format!(
            "argument 'out' must be a float64 NumPy array of shape {shape:?}, got {}",
            match o.getattr("dtype") {
                Ok(d) => format!("an array of {d}"),
                Err(_) => o
                    .get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_else(|_| "another type".into()),
            }
        ))
    })?;
    if a.shape() != shape {
        return Err(dim_err(format!(
            "argument 'out' must have shape {shape:?}, got {:?}",
            a.shape()
        )));
    }
    if !a.is_c_contiguous() {
        return Err(dim_err("argument 'out' must be C-contiguous".into()));
    }
    Ok((a.clone(), false))
}

/// The numbers of a new array of [`output`] (`arr.data()`, `arr.len()`), as
/// possibly-uninitialized memory.
///
/// # Safety
/// `data` must point to `len` allocated numbers to which nothing else refers while the
/// slice lives (one call per array, before the array is handed to Python).
unsafe fn uninit<'a>(data: *mut f64, len: usize) -> &'a mut [MaybeUninit<f64>] {
    if len == 0 {
        return &mut [];
    }
    // SAFETY: the caller's promise; `MaybeUninit` needs no initialization.
    unsafe { std::slice::from_raw_parts_mut(data.cast::<MaybeUninit<f64>>(), len) }
}

/// `dst` written with zeros, as initialized numbers.
fn zeroed(dst: &mut [MaybeUninit<f64>]) -> &mut [f64] {
    for x in dst.iter_mut() {
        x.write(0.0);
    }
    // SAFETY: every element was just written; `MaybeUninit<f64>` has `f64`'s layout.
    unsafe { &mut *(dst as *mut [MaybeUninit<f64>] as *mut [f64]) }
}

/// Runs `f(workspace, row, dst)` for each of the `count` rows, `dst` being row `row`'s
/// `width` numbers of `out`: GIL released, rows spread over this process's pool in
/// chunks of at least `min_len`, one workspace per worker made by `init`. A new `out`
/// (`fresh`) has each row zeroed by its worker (in cache, just before `f` writes it).
pub(crate) fn for_rows<W, I, F>(
    py: Python<'_>,
    res: &(Bound<'_, PyArrayDyn<f64>>, bool),
    count: usize,
    min_len: usize,
    init: I,
    f: F,
) -> PyResult<()>
where
    W: Send,
    I: Fn() -> W + Send + Sync,
    F: Fn(&mut W, usize, &mut [f64]) -> Result<(), Error> + Send + Sync,
{
    for_row_groups(py, res, count, 1, min_len, init, |w, row, _, dst| {
        f(w, row, dst)
    })
}

/// [`for_rows`] by groups of `group` consecutive rows: `f(workspace, first_row, rows,
/// dst)` with `dst` the `rows` rows from `first_row` (`rows` = `group` but for the last
/// group), for the batch kernels that take several rows at once.
pub(crate) fn for_row_groups<W, I, F>(
    py: Python<'_>,
    (out, fresh): &(Bound<'_, PyArrayDyn<f64>>, bool),
    count: usize,
    group: usize,
    min_len: usize,
    init: I,
    f: F,
) -> PyResult<()>
where
    W: Send,
    I: Fn() -> W + Send + Sync,
    F: Fn(&mut W, usize, usize, &mut [f64]) -> Result<(), Error> + Send + Sync,
{
    let mut rw;
    let buf: &mut [MaybeUninit<f64>] = if *fresh {
        // SAFETY: made by `output` for this call, not yet shared; the one view of it.
        unsafe { uninit(out.data(), out.len()) }
    } else {
        rw = out.try_readwrite().map_err(|e| {
            dim_err(format!(
                "argument 'out' cannot be written (read-only or in use): {e}"
            ))
        })?;
        let s = rw
            .as_slice_mut()
            .map_err(|e| dim_err(format!("argument 'out': {e}")))?;
        // SAFETY: the same layout; nothing below writes an uninitialized value.
        unsafe { &mut *(s as *mut [f64] as *mut [MaybeUninit<f64>]) }
    };
    if count == 0 {
        return Ok(());
    }
    let width = buf.len() / count;
    let fresh = *fresh;
    let group_of = move |w: &mut W, row: usize, rows: usize, dst: &mut [MaybeUninit<f64>]| {
        let dst = if fresh {
            zeroed(dst)
        } else {
            // SAFETY: the caller's array, initialized; the same layout.
            unsafe { &mut *(dst as *mut [MaybeUninit<f64>] as *mut [f64]) }
        };
        f(w, row, rows, dst).map_err(|e| match e {
            Error::InRow { row, source } => (row, *source),
            e => (row, e),
        })
    };
    if width == 0 {
        // A model without joints: nothing to write, but every row still checked.
        let res: Result<(), (usize, Error)> = py.detach(|| {
            let mut w = init();
            (0..count).try_for_each(|row| group_of(&mut w, row, 1, &mut []))
        });
        return res.map_err(map_row_err);
    }
    // Blocks of rows, the GIL released for each, and Ctrl-C (any pending signal) seen
    // between them: a long batch stops within a block's time.
    let block = SIGNAL_BLOCK_ROWS.max(min_len).next_multiple_of(group);
    let mut start = 0;
    for chunk in buf.chunks_mut(block * width) {
        let res: Result<(), (usize, Error)> = py.detach(|| {
            pool::install(|| {
                chunk
                    .par_chunks_mut(group * width)
                    .enumerate()
                    .with_min_len(min_len.div_ceil(group))
                    .try_for_each_init(&init, |w, (i, dst)| {
                        group_of(w, start + i * group, dst.len() / width, dst)
                    })
            })
        });
        if res.is_err() {
            // The workers stop at the first refusal any of them meets, which need not
            // be the block's lowest, and may leave rows before it unwritten: the block
            // again in order on this thread, which names the lowest refused row and
            // writes every row before it.
            let again: Result<(), (usize, Error)> = py.detach(|| {
                let mut w = init();
                chunk
                    .chunks_mut(group * width)
                    .enumerate()
                    .try_for_each(|(i, dst)| {
                        group_of(&mut w, start + i * group, dst.len() / width, dst)
                    })
            });
            again.map_err(map_row_err)?;
        }
        res.map_err(map_row_err)?;
        start += chunk.len() / width;
        py.check_signals()?;
    }
    Ok(())
}

/// A core batch kernel of rows `(q, v, x)`: `rnea_batch` or `aba_batch`.
type QvxKernel =
    fn(&ops::Model, &mut ops::BatchData, &[f64], &[f64], &[f64], &mut [f64]) -> ops::Result<()>;

/// The core batch kernel of rows `(q, v, x)` (`rnea_batch`, `aba_batch`: four
/// configurations side by side) over the (N, nq), (N, nv), (N, nv) arrays `qs`, `vs`,
/// `xs` (`x_name` in messages) → (N, nv), the rows spread over the pool by groups of 4.
fn qvx_rows<'py>(
    py: Python<'py>,
    model: &ops::Model,
    (qs, vs, xs): (&Bound<'py, PyAny>, &Bound<'py, PyAny>, &Bound<'py, PyAny>),
    x_name: &str,
    out: Option<&Bound<'py, PyAny>>,
    kernel: QvxKernel,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let x = same_rows(model, &[("qs", qs), ("vs", vs), (x_name, xs)])?;
    let (count, n, nq) = (x[0].nrows(), model.dof(), model.nq());
    let res = output(py, out, &[count, n])?;
    let flat = |i: usize| x[i].as_slice().expect("inputs are made contiguous");
    let (qs, vs, xs) = (flat(0), flat(1), flat(2));
    for_row_groups(
        py,
        &res,
        count,
        4,
        128,
        || ops::BatchData::new(model),
        |batch, r, rows, dst| {
            let (q, v) = (&qs[r * nq..(r + rows) * nq], r * n..(r + rows) * n);
            kernel(model, batch, q, &vs[v.clone()], &xs[v], dst).map_err(|e| shift_row(e, r))
        },
    )?;
    Ok(res.0)
}

/// A batch kernel's error on rows from `first`: its row counted in the whole batch.
pub(crate) fn shift_row(e: Error, first: usize) -> Error {
    match e {
        Error::InRow { row, source } => Error::InRow {
            row: first + row,
            source,
        },
        e => e,
    }
}

/// Rows computed between two checks for a pending signal (Ctrl-C): some milliseconds of
/// work on a large robot.
const SIGNAL_BLOCK_ROWS: usize = 16_384;

/// Row `row` of an (N, n) input.
fn row(a: &Array2<f64>, row: usize) -> &[f64] {
    let n = a.ncols();
    &a.as_slice().expect("inputs are made contiguous")[row * n..(row + 1) * n]
}

/// The inputs `(name, array)` with the same N: the first (N, nq) configurations, the
/// others (N, nv).
fn same_rows(
    model: &ops::Model,
    inputs: &[(&str, &Bound<'_, PyAny>)],
) -> PyResult<Vec<Array2<f64>>> {
    let arrays = inputs
        .iter()
        .enumerate()
        .map(|(i, (name, x))| batch_rows(x, name, if i == 0 { model.nq() } else { model.dof() }))
        .collect::<PyResult<Vec<_>>>()?;
    if let Some((first, rest)) = arrays.split_first() {
        for (a, (name, _)) in rest.iter().zip(&inputs[1..]) {
            if a.nrows() != first.nrows() {
                return Err(dim_err(format!(
                    "{} has {} rows but {name} has {}",
                    inputs[0].0,
                    first.nrows(),
                    a.nrows()
                )));
            }
        }
    }
    Ok(arrays)
}

/// Rows of new arrays that a batch's workers write besides `for_rows`' output: row `r`
/// of array `i` is the `size_i` numbers at `ptr_i + r·size_i`.
struct SideRows {
    parts: Vec<(*mut f64, usize)>,
}

// SAFETY: the pointers are only dereferenced by `row`, whose callers take each row of
// each array from one worker at a time.
unsafe impl Send for SideRows {}
unsafe impl Sync for SideRows {}

impl SideRows {
    /// # Safety
    /// Each `(ptr, size)` points to the `count · size` numbers of a new array (from
    /// [`output`]) to which nothing else refers while this lives.
    unsafe fn new(parts: impl Iterator<Item = (*mut f64, usize)>) -> Self {
        Self {
            parts: parts.collect(),
        }
    }

    /// Row `r` of array `i`, zeroed (the memory is new: written before it is read).
    ///
    /// # Safety
    /// `r < count`, and no other reference to this row of this array lives meanwhile
    /// (one worker per row).
    #[allow(clippy::mut_from_ref)]
    unsafe fn row(&self, i: usize, r: usize) -> &mut [f64] {
        let (ptr, size) = self.parts[i];
        if size == 0 {
            return &mut [];
        }
        // SAFETY: the caller's promises and `new`'s.
        zeroed(unsafe { uninit(ptr.add(r * size), size) })
    }
}

/// Writes a matrix row-major into `dst` from `at`, returning the position after it.
fn put<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    dst: &mut [f64],
    at: usize,
    m: &Matrix<f64, R, C, S>,
) -> usize {
    let (r, c) = m.shape();
    for i in 0..r {
        for j in 0..c {
            dst[at + i * c + j] = m[(i, j)];
        }
    }
    at + r * c
}

#[pymethods]
impl PyModel {
    /// A(q) for each row of `qs` (N, nq) → (N, nv, nv). Four rows are computed side by
    /// side: each is the single call's to rounding (≤ 1e-13 relative), not bit for bit.
    #[pyo3(signature = (qs, out=None))]
    fn mass_matrix_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            let model = &*self.model;
            ops::Data::check_dense(model).map_err(map_err)?;
            let n = model.dof();
            // The output's size is refused before the input is copied: a (N, nv, nv)
            // result outgrows its input by nv²/nq.
            if let Ok(rows) = qs.len() {
                check_batch_size(&[rows, n, n])?;
            }
            let qs = batch_rows(qs, "qs", model.nq())?;
            let res = output(py, out, &[qs.nrows(), n, n])?;
            let flat = qs.as_slice().expect("inputs are made contiguous");
            let nq = model.nq();
            // Groups of 4 rows: `crba_batch` computes four configurations side by side.
            for_row_groups(
                py,
                &res,
                qs.nrows(),
                4,
                64,
                || ops::BatchData::new(model),
                |batch, r, rows, dst| {
                    let q = &flat[r * nq..(r + rows) * nq];
                    ops::crba_batch(model, batch, q, dst).map_err(|e| shift_row(e, r))
                },
            )?;
            Ok(res.0)
        })
    }

    /// Deprecated: `gravity_forces_batch(qs, out)`.
    #[pyo3(signature = (qs, out=None))]
    fn gravity_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::deprecated(
            py,
            c"Model.gravity_batch is deprecated: use Model.gravity_forces_batch",
        )?;
        self.gravity_forces_batch(py, qs, out)
    }

    /// The gravity forces g(q) of `gravity_forces` for each row of `qs` (N, nq) → (N, nv).
    #[pyo3(signature = (qs, out=None))]
    fn gravity_forces_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            let model = &*self.model;
            let n = model.dof();
            let qs = batch_rows(qs, "qs", model.nq())?;
            let res = output(py, out, &[qs.nrows(), n])?;
            for_rows(
                py,
                &res,
                qs.nrows(),
                128,
                || Data::new(model),
                |data, r, dst| {
                    let g = ops::gravity_forces(model, data, row(&qs, r))?;
                    dst.copy_from_slice(g.as_slice());
                    Ok(())
                },
            )?;
            Ok(res.0)
        })
    }

    /// Inverse dynamics τ = A q̈ + b + g for each row of `qs` (N, nq), `vs`, `accs`
    /// (N, nv) → (N, nv). Four rows are computed side by side: each is the single call's
    /// to rounding, not bit for bit.
    #[pyo3(signature = (qs, vs, accs, out=None))]
    fn rnea_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        vs: &Bound<'py, PyAny>,
        accs: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            qvx_rows(
                py,
                &self.model,
                (qs, vs, accs),
                "accs",
                out,
                ops::rnea_batch,
            )
        })
    }

    /// Forward dynamics q̈ = A⁻¹(τ − b − g) (ABA) for each row of `qs`, `vs`, `taus`
    /// (N, nq; N, nv; N, nv) → (N, nv).
    /// Four rows are computed side by side: each is the single call's to rounding in the
    /// equation of motion, not bit for bit.
    #[pyo3(signature = (qs, vs, taus, out=None))]
    fn aba_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        vs: &Bound<'py, PyAny>,
        taus: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            qvx_rows(py, &self.model, (qs, vs, taus), "taus", out, ops::aba_batch)
        })
    }

    /// The (4, 4) pose of `frame` for each row of `qs` (N, nq) → (N, 4, 4).
    #[pyo3(signature = (qs, frame, out=None))]
    fn frame_pose_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            let model = &*self.model;
            let qs = batch_rows(qs, "qs", model.nq())?;
            let id = model.frame_id(&frame).map_err(map_err)?;
            let res = output(py, out, &[qs.nrows(), 4, 4])?;
            for_rows(
                py,
                &res,
                qs.nrows(),
                128,
                || Data::new(model),
                |data, r, dst| {
                    ops::forward_kinematics(model, data, row(&qs, r))?;
                    let (rot, p) = ops::frame_rotation_position(model, data, id)?;
                    let at = put(dst, 0, &rot.fixed_view::<3, 3>(0, 0));
                    debug_assert_eq!(at, 9);
                    // Rows of [R p; 0 0 0 1].
                    for i in (0..3).rev() {
                        dst.copy_within(3 * i..3 * i + 3, 4 * i);
                        dst[4 * i + 3] = p[i];
                    }
                    dst[12..16].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
                    Ok(())
                },
            )?;
            Ok(res.0)
        })
    }

    /// The (6, dof) Jacobian of `Model.jacobian` for each row of `qs` → (N, 6, dof).
    #[pyo3(
        signature = (qs, frame, offset=None, reference=opspace::ReferenceFrame::LocalWorldAligned, out=None),
        text_signature = "(self, qs, frame, offset=None, reference='world_aligned', out=None)"
    )]
    fn jacobian_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        offset: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::args::reference)] reference: opspace::ReferenceFrame,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            let model = &*self.model;
            let n = model.dof();
            let qs = batch_rows(qs, "qs", model.nq())?;
            let p = point(model, &frame, offset)?;
            let rf = reference;
            let res = output(py, out, &[qs.nrows(), 6, n])?;
            if n == 0 {
                return Ok(res.0); // no joint: every row's J is empty
            }
            let flat = qs.as_slice().expect("inputs are made contiguous");
            let nq = model.nq();
            // Groups of 4 rows: `jacobian_batch` computes four configurations side by
            // side, each J column-major into the scratch, then turned into the row's
            // (6, dof).
            let init = || (ops::BatchData::new(model), vec![0.0; 4 * 6 * n]);
            for_row_groups(
                py,
                &res,
                qs.nrows(),
                4,
                64,
                init,
                |(batch, js), r, rows, dst| {
                    let q = &flat[r * nq..(r + rows) * nq];
                    let js = &mut js[..rows * 6 * n];
                    let result = ops::jacobian_batch(model, batch, q, &p, rf, js);
                    // The rows before a refused one are written (the core wrote them
                    // into the scratch), as every batch's.
                    let done = match &result {
                        Ok(()) => rows,
                        Err(opspace::Error::InRow { row, .. }) => *row,
                        Err(_) => 0,
                    };
                    for (j, d) in js[..done * 6 * n]
                        .chunks_exact(6 * n)
                        .zip(dst.chunks_exact_mut(6 * n))
                    {
                        for (c, col) in j.chunks_exact(6).enumerate() {
                            for (i, &x) in col.iter().enumerate() {
                                d[i * n + c] = x;
                            }
                        }
                    }
                    result.map_err(|e| shift_row(e, r))
                },
            )?;
            Ok(res.0)
        })
    }

    /// The (3,) centre of mass of `Model.center_of_mass` for each row of `qs` (N, nq) →
    /// (N, 3).
    #[pyo3(signature = (qs, out=None))]
    fn center_of_mass_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            let model = &*self.model;
            let qs = batch_rows(qs, "qs", model.nq())?;
            let res = output(py, out, &[qs.nrows(), 3])?;
            for_rows(
                py,
                &res,
                qs.nrows(),
                128,
                || Data::new(model),
                |data, r, dst| {
                    let c = ops::center_of_mass(model, data, row(&qs, r))?;
                    dst.copy_from_slice(c.as_slice());
                    Ok(())
                },
            )?;
            Ok(res.0)
        })
    }

    /// The (3, dof) Jacobian of `Model.com_jacobian` for each row of `qs` → (N, 3, dof).
    #[pyo3(signature = (qs, out=None))]
    fn com_jacobian_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            let model = &*self.model;
            let qs = batch_rows(qs, "qs", model.nq())?;
            let res = output(py, out, &[qs.nrows(), 3, model.dof()])?;
            for_rows(
                py,
                &res,
                qs.nrows(),
                64,
                || Data::new(model),
                |data, r, dst| {
                    put(dst, 0, ops::com_jacobian(model, data, row(&qs, r))?);
                    Ok(())
                },
            )?;
            Ok(res.0)
        })
    }

    /// The (6, dof) A_g of `Model.centroidal_momentum_matrix` for each row of `qs` →
    /// (N, 6, dof).
    #[pyo3(signature = (qs, out=None))]
    fn centroidal_momentum_matrix_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            let model = &*self.model;
            let qs = batch_rows(qs, "qs", model.nq())?;
            let res = output(py, out, &[qs.nrows(), 6, model.dof()])?;
            for_rows(
                py,
                &res,
                qs.nrows(),
                64,
                || Data::new(model),
                |data, r, dst| {
                    put(
                        dst,
                        0,
                        ops::centroidal_momentum_matrix(model, data, row(&qs, r))?,
                    );
                    Ok(())
                },
            )?;
            Ok(res.0)
        })
    }

    /// Λ of `Model.task_inertia` (one frame) for each row of `qs` → (N, m, m). Four rows
    /// are computed side by side: each is the single call's to rounding magnified by the
    /// condition numbers of Λ and of A, not bit for bit (the truncated and selective
    /// regularizations, and rows near the singular bound, are the single call's exactly).
    /// `on_singular`: "raise" (default) names a singular row in a SingularError (the lowest, with
    /// any number of workers); "nan" fills a
    /// singular row's Λ with NaN and goes on (as `MacroMini.analyze_batch`).
    #[pyo3(
        signature = (qs, frame, position_only=false, offset=None, regularization=None, out=None, on_singular=false),
        text_signature = "(self, qs, frame, position_only=False, offset=None, regularization=None, out=None, on_singular='raise')"
    )]
    #[allow(clippy::too_many_arguments)]
    fn task_inertia_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        #[pyo3(from_py_with = crate::args::position_only)] position_only: bool,
        offset: Option<&Bound<'py, PyAny>>,
        regularization: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::args::on_singular)] on_singular: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard(|| {
            let nan_rows = on_singular;
            let model = &*self.model;
            ops::Data::check_dense(model).map_err(map_err)?;
            let qs = batch_rows(qs, "qs", model.nq())?;
            let p = point(model, &frame, offset)?;
            let proto = OpSpace::new(model, task(p, position_only))
                .map_err(map_err)?
                .with_regularization(self::regularization(regularization)?);
            let m = proto.dim();
            let res = output(py, out, &[qs.nrows(), m, m])?;
            let on_singular = if nan_rows {
                ops::OnSingular::Nan
            } else {
                ops::OnSingular::Raise
            };
            let (flat, nq) = (
                qs.as_slice().expect("inputs are made contiguous"),
                model.nq(),
            );
            // Groups of 4 rows: `task_inertia_batch` computes four configurations side by
            // side.
            for_row_groups(
                py,
                &res,
                qs.nrows(),
                4,
                64,
                || (ops::BatchData::new(model), proto.clone()),
                |(batch, os), r, rows, dst| {
                    let q = &flat[r * nq..(r + rows) * nq];
                    ops::task_inertia_batch(model, batch, os, q, on_singular, dst)
                        .map_err(|e| shift_row(e, r))
                },
            )?;
            Ok(res.0)
        })
    }

    /// The `operational_space` dict for each row of `qs` (N, nq), `vs` (N, nv): the same keys,
    /// each array with a leading N axis.
    #[pyo3(signature = (qs, vs, frame, position_only=false, offset=None, regularization=None))]
    #[allow(clippy::too_many_arguments)]
    fn operational_space_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        vs: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        #[pyo3(from_py_with = crate::args::position_only)] position_only: bool,
        offset: Option<&Bound<'py, PyAny>>,
        regularization: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard(|| {
            let model = &*self.model;
            ops::Data::check_dense(model).map_err(map_err)?;
            let n = model.dof();
            let x = same_rows(model, &[("qs", qs), ("vs", vs)])?;
            let count = x[0].nrows();
            let p = point(model, &frame, offset)?;
            let proto = OpSpace::new(model, task(p, position_only))
                .map_err(map_err)?
                .with_regularization(self::regularization(regularization)?);
            let m = proto.dim();
            let shapes: [(&str, &[usize]); 10] = [
                ("A", &[n, n]),
                ("J", &[m, n]),
                ("Lambda", &[m, m]),
                ("Jbar", &[n, m]),
                ("NT", &[n, n]),
                ("b", &[n]),
                ("g", &[n]),
                ("jdot_qdot", &[m]),
                ("mu", &[m]),
                ("p", &[m]),
            ];
            // The ten arrays made first; each worker writes its rows of all ten: `A`
            // as `for_rows`' output, the other nine through `SideRows` (no buffer of
            // every output side by side to split afterwards: that copy, as large as
            // the output, took a quarter of the batch's time).
            // The ten outputs together within the limit of one call's output.
            let row_len: usize = shapes
                .iter()
                .map(|(_, s)| s.iter().product::<usize>())
                .sum();
            check_batch_size(&[count, row_len])?;
            let mut arrays = Vec::with_capacity(shapes.len());
            for (name, shape) in shapes {
                let mut full = vec![count];
                full.extend_from_slice(shape);
                arrays.push((name, output(py, None, &full)?.0, shape.iter().product()));
            }
            // SAFETY: the nine arrays were just made, are not shared until returned
            // below, and each holds `count` rows of its size.
            let side =
                unsafe { SideRows::new(arrays[1..].iter().map(|(_, a, size)| (a.data(), *size))) };
            let res = (arrays[0].1.clone(), true);
            let init = || (Data::new(model), proto.clone());
            for_rows(py, &res, count, 16, init, |(data, os), r, dst| {
                os.compute(model, data, row(&x[0], r), row(&x[1], r))?;
                put(dst, 0, data.mass_matrix());
                // SAFETY: `for_rows` gives row r to this worker alone, r < count.
                let out = |i: usize| unsafe { side.row(i, r) };
                put(out(0), 0, os.jacobian());
                put(out(1), 0, &os.lambda());
                put(out(2), 0, os.jbar());
                put(out(3), 0, os.null_space_transpose());
                for (i, s) in [
                    os.bias().as_slice(),
                    os.gravity_forces().as_slice(),
                    os.jdot_qdot(),
                    os.mu(),
                    os.p(),
                ]
                .into_iter()
                .enumerate()
                {
                    out(4 + i).copy_from_slice(s);
                }
                Ok(())
            })?;
            drop(side);
            let d = PyDict::new(py);
            for (name, arr, _) in arrays {
                d.set_item(name, arr)?;
            }
            crate::convert::typed(d, "OperationalSpace")
        })
    }
}
