//! Conversions between core values and Python / numpy values.
//!
//! A pose crosses the boundary as 7 floats `[x, y, z, qw, qx, qy, qz]` (position, then the
//! unit quaternion in the trajectory file's `[w, x, y, z]` order). Arrays going out are
//! `float64` (`bool` for masks, `int64` for indices, `uint32` for triangles); arrays coming in
//! may be anything numpy can convert to `float64` (lists included), and their shapes are
//! checked with messages naming the argument.

use dexcore::math::{Isometry3, Point3, Quaternion, Real, UnitQuaternion, Vector3};
use dexcore::trajectory::format::{MeshJson, PoseJson};
use numpy::ndarray::{Array1, Array2, ArrayD};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// An array argument: anything numpy converts to `float64`.
pub type FloatArg<'py> = PyArrayLikeDyn<'py, Real, AllowTypeChange>;

/// The values of `arg` as an `(n, width)` matrix, or a `ValueError` naming `name`.
pub fn rows(arg: &FloatArg<'_>, name: &str, width: usize) -> PyResult<Vec<[Real; 3]>> {
    debug_assert_eq!(width, 3);
    let a = arg.as_array();
    let shape = a.shape();
    if shape.len() != 2 || shape[1] != width {
        return Err(PyValueError::new_err(format!("{name} must have shape (n, {width}), got {shape:?}")));
    }
    check_finite(a.iter().copied(), name)?;
    Ok(a.outer_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// The values of `arg` as a vector of length `len` (`None`: any length).
pub fn vector(arg: &FloatArg<'_>, name: &str, len: Option<usize>) -> PyResult<Vec<Real>> {
    let a = arg.as_array();
    let shape = a.shape();
    let ok = shape.len() == 1 && !matches!(len, Some(n) if shape[0] != n);
    if !ok {
        let want = len.map_or_else(|| "(n,)".to_string(), |n| format!("({n},)"));
        return Err(PyValueError::new_err(format!("{name} must have shape {want}, got {shape:?}")));
    }
    check_finite(a.iter().copied(), name)?;
    Ok(a.iter().copied().collect())
}

/// A point from a 3-vector argument.
pub fn point(arg: &FloatArg<'_>, name: &str) -> PyResult<Point3> {
    let v = vector(arg, name, Some(3))?;
    Ok(Point3::new(v[0], v[1], v[2]))
}

/// A pose from a 7-vector argument `[x, y, z, qw, qx, qy, qz]` (the quaternion normalized;
/// its norm must be within 1e-3 of 1, as in scene files).
pub fn pose(arg: &FloatArg<'_>, name: &str) -> PyResult<Isometry3> {
    let v = vector(arg, name, Some(7))?;
    let q = Quaternion::new(v[3], v[4], v[5], v[6]);
    let norm = q.norm();
    if (norm - 1.0).abs() > 1e-3 {
        return Err(PyValueError::new_err(format!(
            "{name}: the quaternion [qw, qx, qy, qz] must have unit norm, has norm {norm}"
        )));
    }
    Ok(Isometry3::from_parts(Vector3::new(v[0], v[1], v[2]).into(), UnitQuaternion::new_normalize(q)))
}

fn check_finite(values: impl Iterator<Item = Real>, name: &str) -> PyResult<()> {
    for (i, v) in values.enumerate() {
        if !v.is_finite() {
            return Err(PyValueError::new_err(format!("{name}: element {i} is {v}, not a finite number")));
        }
    }
    Ok(())
}

/// The 7 numbers of a pose.
#[must_use]
pub fn pose_values(p: &Isometry3) -> [Real; 7] {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    [t.x, t.y, t.z, q.w, q.i, q.j, q.k]
}

/// The 7 numbers of a file pose.
#[must_use]
pub fn pose_json_values(p: &PoseJson) -> [Real; 7] {
    let [x, y, z] = p.position;
    let [w, i, j, k] = p.quaternion;
    [x, y, z, w, i, j, k]
}

/// A pose as a `(7,)` array.
pub fn pose_array<'py>(py: Python<'py>, p: &Isometry3) -> Bound<'py, PyArray1<Real>> {
    Array1::from(pose_values(p).to_vec()).into_pyarray(py)
}

/// A 3-vector as a `(3,)` array.
pub fn vec3_array<'py>(py: Python<'py>, v: [Real; 3]) -> Bound<'py, PyArray1<Real>> {
    Array1::from(v.to_vec()).into_pyarray(py)
}

/// `(n, 3)` float array from rows.
pub fn rows_array<'py>(py: Python<'py>, rows: impl ExactSizeIterator<Item = [Real; 3]>) -> Bound<'py, PyArray2<Real>> {
    let n = rows.len();
    let flat: Vec<Real> = rows.flat_map(|r| r.into_iter()).collect();
    Array2::from_shape_vec((n, 3), flat).expect("n x 3").into_pyarray(py)
}

/// `(n, 3)` uint32 array of triangles.
pub fn triangles_array<'py>(py: Python<'py>, triangles: &[[u32; 3]]) -> Bound<'py, PyArray2<u32>> {
    let flat: Vec<u32> = triangles.iter().flatten().copied().collect();
    Array2::from_shape_vec((triangles.len(), 3), flat).expect("n x 3").into_pyarray(py)
}

/// A mesh as `{"vertices": (V, 3) float64, "triangles": (T, 3) uint32}`.
pub fn mesh_dict<'py>(py: Python<'py>, m: &MeshJson) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("vertices", rows_array(py, m.vertices.iter().copied()))?;
    d.set_item("triangles", triangles_array(py, &m.triangles))?;
    Ok(d)
}

/// An n-dimensional float array.
pub fn float_array<'py>(py: Python<'py>, shape: &[usize], data: Vec<Real>) -> Bound<'py, numpy::PyArrayDyn<Real>> {
    ArrayD::from_shape_vec(shape.to_vec(), data).expect("shape matches data").into_pyarray(py)
}

/// A JSON value as the Python value `json.loads` would give.
pub fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::types::{PyList, PyNone};
    use pyo3::IntoPyObjectExt;
    Ok(match value {
        serde_json::Value::Null => PyNone::get(py).to_owned().into_any(),
        serde_json::Value::Bool(b) => b.into_bound_py_any(py)?,
        serde_json::Value::Number(n) => {
            if let Some(i) = n.as_u64() {
                i.into_bound_py_any(py)?
            } else if let Some(i) = n.as_i64() {
                i.into_bound_py_any(py)?
            } else {
                n.as_f64().unwrap_or(Real::NAN).into_bound_py_any(py)?
            }
        }
        serde_json::Value::String(s) => s.into_bound_py_any(py)?,
        serde_json::Value::Array(a) => {
            let list = PyList::empty(py);
            for v in a {
                list.append(json_to_py(py, v)?)?;
            }
            list.into_any()
        }
        serde_json::Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, v) in o {
                d.set_item(k, json_to_py(py, v)?)?;
            }
            d.into_any()
        }
    })
}
