//! Array arguments in, arrays out: shapes checked; values copied into owned Rust values, except C-contiguous float64 batches, which are read in place.

use numpy::{
    AllowTypeChange, PyArrayDescrMethods, PyArrayLikeDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyFloat, PyInt, PyList, PyString, PyTuple};
use rprkin_kin::JointLimits;
use rprkin_kin::nalgebra::{Isometry3, Point3};

use crate::errors::{Error, Result};

/// A real-number array argument: a list, tuple or array of ints and floats,
/// converted to float64. Strings, bytes, booleans, complex numbers, dates and
/// objects are a `TypeError`, never silently converted.
pub(crate) struct Input<'py>(PyArrayLikeDyn<'py, f64, AllowTypeChange>);

impl<'py> std::ops::Deref for Input<'py> {
    type Target = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Input<'py> {
    type Error = PyErr;

    fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        check_real(&ob, 0)?;
        Ok(Input(ob.extract()?))
    }
}

/// A whole-number argument (a count, a seed, a pixel size): a negative or too
/// large int is a `KinematicsError` (a `ValueError`), not an `OverflowError`.
pub(crate) struct Count(pub(crate) u64);

impl<'a, 'py> FromPyObject<'a, 'py> for Count {
    type Error = PyErr;

    fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if ob.is_instance_of::<PyBool>() || !ob.is_instance_of::<PyInt>() {
            return Err(PyTypeError::new_err(format!(
                "expected a whole number (int), got a {}",
                ob.get_type().name()?
            )));
        }
        ob.extract::<u64>().map(Count).map_err(|_| {
            Error::Input(format!(
                "{} must be a whole number from 0 to {}",
                ob.repr()
                    .map_or_else(|_| "the value".into(), |r| r.to_string()),
                u64::MAX
            ))
            .into()
        })
    }
}

impl Count {
    /// As a `usize` (saturating: a count this large is refused by its range check anyway).
    pub(crate) fn get(&self) -> usize {
        usize::try_from(self.0).unwrap_or(usize::MAX)
    }
}

/// Whether a numpy dtype kind is a real number (signed, unsigned, float).
fn real_kind(kind: u8) -> bool {
    matches!(kind, b'i' | b'u' | b'f')
}

fn not_real(what: &str) -> PyErr {
    PyTypeError::new_err(format!("expected real numbers (int or float), got {what}"))
}

/// Checks that `ob` holds real numbers only (see [`Input`]).
fn check_real(ob: &Bound<'_, PyAny>, depth: usize) -> PyResult<()> {
    if let Ok(arr) = ob.cast::<PyUntypedArray>() {
        let dtype = arr.dtype();
        return if real_kind(dtype.kind()) {
            Ok(())
        } else {
            Err(not_real(&format!("an array of dtype {}", dtype.str()?)))
        };
    }
    if ob.is_instance_of::<PyBool>() {
        return Err(not_real("a bool"));
    }
    if ob.is_instance_of::<PyString>() || ob.is_instance_of::<PyBytes>() {
        return Err(not_real(&format!("a {}", ob.get_type().name()?)));
    }
    if ob.is_instance_of::<PyFloat>() || ob.is_instance_of::<PyInt>() {
        return Ok(());
    }
    if depth < 4 {
        if let Ok(list) = ob.cast::<PyList>() {
            return list.iter().try_for_each(|x| check_real(&x, depth + 1));
        }
        if let Ok(tuple) = ob.cast::<PyTuple>() {
            return tuple.iter().try_for_each(|x| check_real(&x, depth + 1));
        }
    }
    // Anything else (numpy scalars, other sequences): ask numpy what it holds.
    let arr = ob.py().import("numpy")?.call_method1("asarray", (ob,))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind.len() == 1 && real_kind(kind.as_bytes()[0]) {
        Ok(())
    } else {
        Err(not_real(&format!("a {}", ob.get_type().name()?)))
    }
}

pub(crate) fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A 1-D input of length `n`, copied.
pub(crate) fn vec1(x: &Input<'_>, n: usize, what: &str) -> Result<Vec<f64>> {
    let a = x.as_array();
    if a.shape() != [n] {
        return Err(Error::Input(format!(
            "{what} must have shape ({n},), got {}",
            shape_str(a.shape())
        )));
    }
    Ok(a.iter().copied().collect())
}

/// A (3,) point, metres.
pub(crate) fn point3(x: &Input<'_>, what: &str) -> Result<Point3<f64>> {
    let v = vec1(x, 3, what)?;
    Ok(Point3::new(v[0], v[1], v[2]))
}

/// A 2-D input with `cols` columns, copied row-major; returns the rows.
pub(crate) fn mat2<'a>(
    x: &'a Input<'_>,
    cols: usize,
    what: &str,
) -> Result<(std::borrow::Cow<'a, [f64]>, usize)> {
    let a = x.as_array();
    if a.ndim() != 2 || a.shape()[1] != cols {
        return Err(Error::Input(format!(
            "{what} must have shape (N, {cols}), got {}",
            shape_str(a.shape())
        )));
    }
    let rows = a.shape()[0];
    // A C-contiguous float64 array is read where it lies (no copy); any
    // other layout or dtype is copied once, row after row.
    // (`to_slice` is `Some` for row-major order only; a Fortran-ordered
    // array is contiguous too, but in the other order.)
    if let Some(s) = x.as_array().to_slice() {
        return Ok((std::borrow::Cow::Borrowed(s), rows));
    }
    let mut flat = zeros(0)?;
    flat.try_reserve_exact(a.len())
        .map_err(|_| Error::Memory(a.len() * 8))?;
    flat.extend(a.iter().copied());
    Ok((std::borrow::Cow::Owned(flat), rows))
}

/// `n` zeros, or a `MemoryError` when they cannot be allocated.
///
/// Written on all cores: a batch's output is fresh memory, and its first
/// write (the zeros) takes the page faults, which on one thread came before
/// the batch's parallel work (with the zeroing, about a quarter of a
/// Jacobian batch's `perf` samples).
pub(crate) fn zeros(n: usize) -> Result<Vec<f64>> {
    use rayon::prelude::*;
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| Error::Memory(n.saturating_mul(8)))?;
    v.par_extend(rayon::iter::repeat_n(0.0, n));
    Ok(v)
}

/// Joint limits from a (n, 2) array of [lower, upper].
pub(crate) fn limits_arg(limits: Option<&Input<'_>>, n: usize) -> Result<Option<Vec<JointLimits>>> {
    let Some(l) = limits else { return Ok(None) };
    let (flat, rows) = mat2(l, 2, "limits")?;
    if rows != n {
        return Err(Error::Input(format!(
            "limits must have shape ({n}, 2), got ({rows}, 2)"
        )));
    }
    Ok(Some(
        flat.chunks(2)
            .map(|c| JointLimits {
                lower: c[0],
                upper: c[1],
            })
            .collect(),
    ))
}

/// A pose as the 16 values of its C-ordered (4, 4) homogeneous matrix.
pub(crate) fn pose_rows(iso: &Isometry3<f64>) -> Vec<f64> {
    let m = iso.to_homogeneous();
    (0..4)
        .flat_map(|r| (0..4).map(move |c| (r, c)))
        .map(|(r, c)| m[(r, c)])
        .collect()
}

/// Rows per parallel task of the batch calls.
pub(crate) const BATCH_CHUNK: usize = 4096;

/// A batch call's failure: the first failing row and its error, or no memory for the result.
pub(crate) enum BatchError {
    /// Row `0` failed with this error.
    Row(usize, rprkin_kin::KinError),
    /// The result could not be allocated.
    Memory(Error),
}

/// Applies `f` to chunks of the `rows` rows of `input` (`in_cols` values a
/// row, possibly none; `out_cols` out) on all cores: `f(rows_in, rows_out)`
/// returns the index within its chunk of a row that failed. On failure returns
/// the first failing row (by index) and its error.
pub(crate) fn batch<F>(
    input: &[f64],
    rows: usize,
    in_cols: usize,
    out_cols: usize,
    f: F,
) -> std::result::Result<Vec<f64>, BatchError>
where
    F: Fn(&[f64], &mut [f64]) -> std::result::Result<(), (usize, rprkin_kin::KinError)> + Sync,
{
    use rayon::prelude::*;
    let mut out = zeros(rows * out_cols).map_err(BatchError::Memory)?;
    let run = |(k, dst): (usize, &mut [f64])| {
        let first = k * BATCH_CHUNK;
        let count = dst.len() / out_cols.max(1);
        let src = &input[first * in_cols..(first + count) * in_cols];
        f(src, dst).map_err(|(r, e)| (first + r, e))
    };
    let errors: Vec<(usize, rprkin_kin::KinError)> = out
        .par_chunks_mut(BATCH_CHUNK * out_cols)
        .enumerate()
        .filter_map(|job| run(job).err())
        .collect();
    match errors.into_iter().min_by_key(|(row, _)| *row) {
        Some((row, e)) => Err(BatchError::Row(row, e)),
        None => Ok(out),
    }
}

/// Solves `rows` IK problems on all cores: `solve(scratch, row, out)` fills
/// `out` (`n` values) and says whether row `row` has a solution; rows without
/// one stay NaN. `scratch` is one reusable buffer per parallel task.
pub(crate) fn ik_rows<S, F>(rows: usize, n: usize, solve: F) -> (Vec<f64>, Vec<bool>)
where
    S: Default,
    F: Fn(&mut S, usize, &mut [f64]) -> bool + Sync,
{
    let chunk = |first: usize, qc: &mut [f64], okc: &mut [bool]| {
        let mut scratch = S::default();
        for (r, (out, flag)) in qc.chunks_exact_mut(n).zip(okc.iter_mut()).enumerate() {
            if !solve(&mut scratch, first + r, out) {
                out.fill(f64::NAN);
            } else {
                *flag = true;
            }
        }
        Ok::<(), std::convert::Infallible>(())
    };
    match ik_chunks(rows, n, chunk) {
        Ok(result) => result,
        Err(never) => match never {},
    }
}

/// Solves `rows` IK problems on all cores, a chunk of rows at a time:
/// `solve(first, q, ok)` is given the chunk's first row, its `n` values a
/// row (NaN) and its flags (false) to fill. The first error of a chunk is
/// the result.
pub(crate) fn ik_chunks<E, F>(
    rows: usize,
    n: usize,
    solve: F,
) -> std::result::Result<(Vec<f64>, Vec<bool>), E>
where
    E: Send,
    F: Fn(usize, &mut [f64], &mut [bool]) -> std::result::Result<(), E> + Sync,
{
    use rayon::prelude::*;
    // Filled on all cores, as in `zeros`.
    let mut q = Vec::with_capacity(rows * n);
    q.par_extend(rayon::iter::repeat_n(f64::NAN, rows * n));
    let mut ok = vec![false; rows];
    if n == 0 {
        return Ok((q, ok));
    }
    q.par_chunks_mut(BATCH_CHUNK * n)
        .zip(ok.par_chunks_mut(BATCH_CHUNK))
        .enumerate()
        .try_for_each(|(chunk, (qc, okc))| solve(chunk * BATCH_CHUNK, qc, okc))?;
    Ok((q, ok))
}
