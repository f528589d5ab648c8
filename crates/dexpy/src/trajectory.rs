//! `Trajectory` (a `dexcore-trajectory/1` file in memory), its numpy views, and `verify`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use dexcore::math::Real;
use dexcore::trajectory::format::{PoseJson, TrajectoryFile};
use dexcore::trajectory::{verify, Encoding, Rule, Violation};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayDyn};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{self, json_to_py, mesh_dict, pose_json_values};
use crate::errors::{trajectory_error, Details};

/// The waypoint arrays of a trajectory file, shared by `Trajectory` and `Solution`.
pub(crate) struct Arrays<'a> {
    pub file: &'a TrajectoryFile,
}

impl Arrays<'_> {
    fn n(&self) -> usize {
        self.file.waypoints.len()
    }

    fn fingers(&self) -> usize {
        self.file.fingers.len()
    }

    fn max_dof(&self) -> usize {
        self.file.fingers.iter().map(|f| f.joint_limits.len()).max().unwrap_or(0)
    }

    fn max_links(&self) -> usize {
        self.file.fingers.iter().map(|f| f.links.len()).max().unwrap_or(0)
    }

    pub fn object_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        let flat: Vec<Real> = self.file.waypoints.iter().flat_map(|w| pose_json_values(&w.object_pose)).collect();
        Array2::from_shape_vec((self.n(), 7), flat).expect("n x 7").into_pyarray(py)
    }

    pub fn joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<Real>> {
        let (n, f, d) = (self.n(), self.fingers(), self.max_dof());
        let w = &self.file.waypoints;
        Array3::from_shape_fn((n, f, d), |(i, k, j)| {
            w[i].joints.get(k).and_then(|q| q.get(j)).copied().unwrap_or(Real::NAN)
        })
        .into_pyarray(py)
    }

    pub fn contact_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        let mut a = Array2::from_elem((self.n(), self.fingers()), false);
        for (i, w) in self.file.waypoints.iter().enumerate() {
            for c in &w.contacts {
                if c.finger < self.fingers() {
                    a[(i, c.finger)] = true;
                }
            }
        }
        a.into_pyarray(py)
    }

    /// Contact points (`normals == false`) or normals, `(n, fingers, 3)`, NaN for free fingers.
    pub fn contact_vectors<'py>(&self, py: Python<'py>, normals: bool) -> Bound<'py, PyArray3<Real>> {
        let mut a = Array3::from_elem((self.n(), self.fingers(), 3), Real::NAN);
        for (i, w) in self.file.waypoints.iter().enumerate() {
            for c in &w.contacts {
                if c.finger < self.fingers() {
                    let v = if normals { c.normal } else { c.point };
                    for k in 0..3 {
                        a[(i, c.finger, k)] = v[k];
                    }
                }
            }
        }
        a.into_pyarray(py)
    }

    pub fn segment_index<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        Array1::from(self.file.waypoints.iter().map(|w| w.segment as i64).collect::<Vec<_>>()).into_pyarray(py)
    }

    /// Per waypoint, the finger moving in its segment (regrasp), or -1 (transfer).
    pub fn moving_finger<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let s = &self.file.segments;
        let v: Vec<i64> = self
            .file
            .waypoints
            .iter()
            .map(|w| s.get(w.segment).and_then(|s| s.finger).map_or(-1, |f| f as i64))
            .collect();
        Array1::from(v).into_pyarray(py)
    }

    pub fn segment_kinds(&self) -> Vec<String> {
        self.file.segments.iter().map(|s| s.kind.clone()).collect()
    }

    pub fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for s in &self.file.segments {
            let d = PyDict::new(py);
            d.set_item("kind", &s.kind)?;
            d.set_item("first", s.first)?;
            d.set_item("last", s.last)?;
            d.set_item("finger", s.finger)?;
            list.append(d)?;
        }
        Ok(list)
    }

    pub fn link_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<Real>> {
        let (n, f, l) = (self.n(), self.fingers(), self.max_links());
        let mut data = vec![Real::NAN; n * f * l * 7];
        for (i, w) in self.file.waypoints.iter().enumerate() {
            for (k, links) in w.link_poses.iter().enumerate().take(f) {
                for (j, p) in links.iter().enumerate().take(l) {
                    let at = ((i * f + k) * l + j) * 7;
                    data[at..at + 7].copy_from_slice(&pose_json_values(p));
                }
            }
        }
        convert::float_array(py, &[n, f, l, 7], data)
    }

    pub fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.file.stats)
    }

    /// The waypoints' time stamps, `None` unless every waypoint has one.
    pub fn times<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<Real>>> {
        let t: Option<Vec<Real>> = self.file.waypoints.iter().map(|w| w.t).collect();
        t.map(|t| Array1::from(t).into_pyarray(py))
    }

    /// `stats["quality"]`, `None` when the file has none.
    pub fn quality<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.file.stats.get("quality").filter(|q| q.is_object()).map(|q| json_to_py(py, q)).transpose()
    }
}

fn pose_array<'py>(py: Python<'py>, p: &PoseJson) -> Bound<'py, PyArray1<Real>> {
    Array1::from(pose_json_values(p).to_vec()).into_pyarray(py)
}

/// One broken rule of the trajectory format, as `dex verify` reports it.
#[pyclass(name = "Violation", module = "dexcore", frozen)]
pub struct PyViolation {
    v: Violation,
}

pub(crate) fn rule_name(r: Rule) -> &'static str {
    r.name()
}

#[pymethods]
impl PyViolation {
    /// The waypoint, when the violation is at one.
    #[getter]
    fn waypoint(&self) -> Option<usize> {
        self.v.waypoint
    }

    /// The rule's number in TRAJECTORY.md (0 for the file's structure).
    #[getter]
    fn rule(&self) -> u8 {
        self.v.rule.number()
    }

    /// The rule's name (`collision`, `stability`, ...).
    #[getter]
    fn rule_name(&self) -> &'static str {
        rule_name(self.v.rule)
    }

    /// What is wrong.
    #[getter]
    fn message(&self) -> String {
        self.v.message.clone()
    }

    /// By how much, in the quantity's unit, when known.
    #[getter]
    fn amount(&self) -> Option<Real> {
        self.v.amount
    }

    fn __str__(&self) -> String {
        self.v.to_string()
    }

    fn __repr__(&self) -> String {
        format!("Violation({:?})", self.v.to_string())
    }
}

/// Verifies a file with the GIL released.
pub(crate) fn verify_file(py: Python<'_>, file: &Arc<TrajectoryFile>) -> Vec<PyViolation> {
    let file = file.clone();
    py.detach(move || verify(&file)).into_iter().map(|v| PyViolation { v }).collect()
}

/// Writes a file as `dex solve` does.
pub(crate) fn write_file(py: Python<'_>, file: &TrajectoryFile, path: &Path) -> PyResult<()> {
    py.detach(|| {
        let out = std::fs::File::create(path).map_err(|e| io_error(path, "cannot write", &e))?;
        dexcore::trajectory::io::write_to(file, out, Encoding::for_path(path))
            .map_err(|e| io_error(path, "cannot write", &e))
    })
}

fn io_error(path: &Path, what: &str, e: &std::io::Error) -> PyErr {
    let message = format!("{}: {what}: {e}", path.display());
    let err = if e.kind() == std::io::ErrorKind::NotFound {
        PyFileNotFoundError::new_err(message)
    } else {
        PyOSError::new_err(message)
    };
    Python::attach(|py| {
        let _ = err.value(py).setattr("file", path.display().to_string());
    });
    err
}

fn parse(text: &str, path: &Path) -> PyResult<TrajectoryFile> {
    serde_json::from_str(text).map_err(|e| {
        let reason = format!("not a dexcore-trajectory/1 file: {e}");
        trajectory_error(
            format!("{}:{}:{}: {reason}", path.display(), e.line(), e.column()),
            &Details {
                file: Some(path),
                line: Some(e.line()),
                column: Some(e.column()),
                reason: Some(&reason),
                ..Details::default()
            },
        )
    })
}

/// A trajectory in the `dexcore-trajectory/1` format (TRAJECTORY.md): every body as a mesh,
/// every waypoint's object pose, joints, link poses and contacts. Read-only.
///
/// Poses are `[x, y, z, qw, qx, qy, qz]`; per-waypoint arrays have one row per waypoint.
#[pyclass(name = "Trajectory", module = "dexcore", frozen)]
pub struct PyTrajectory {
    pub(crate) file: Arc<TrajectoryFile>,
}

impl PyTrajectory {
    fn arrays(&self) -> Arrays<'_> {
        Arrays { file: &self.file }
    }
}

#[pymethods]
impl PyTrajectory {
    /// Reads a trajectory file, plain JSON or gzip-compressed (told by its bytes, not its
    /// name). Raises `TrajectoryError` (a `ValueError`, with `file`, `line`, `column`) when it
    /// is not one, `FileNotFoundError` when it does not exist, `OSError` when it is not a
    /// regular file, over the size cap, a broken gzip stream or not text.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let text = py.detach(|| dexcore::trajectory::io::read_text(&path)).map_err(crate::errors::py_err)?;
        let file = py.detach(|| parse(&text, &path))?;
        Ok(PyTrajectory { file: Arc::new(file) })
    }

    /// Parses the JSON text of a trajectory file (`path` names it in messages).
    #[staticmethod]
    #[pyo3(signature = (text, path = None))]
    fn from_json(py: Python<'_>, text: &str, path: Option<PathBuf>) -> PyResult<Self> {
        let path = path.unwrap_or_else(|| PathBuf::from("<string>"));
        let file = py.detach(|| parse(text, &path))?;
        Ok(PyTrajectory { file: Arc::new(file) })
    }

    /// Writes the file (compact JSON, as `dex solve --out`; gzip-compressed when `path` ends
    /// in `.gz`).
    fn to_json(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        write_file(py, &self.file, &path)
    }

    /// The file as a JSON string.
    fn dumps(&self, py: Python<'_>) -> PyResult<String> {
        py.detach(|| serde_json::to_string(&*self.file))
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    /// Re-checks every rule of the format (as `dex verify`); returns the violations, an
    /// empty list when the trajectory is valid. The GIL is released while it runs.
    fn verify(&self, py: Python<'_>) -> Vec<PyViolation> {
        verify_file(py, &self.file)
    }

    /// The format's name, `dexcore-trajectory/1`.
    #[getter]
    fn format(&self) -> String {
        self.file.format.clone()
    }

    /// The scene's name.
    #[getter]
    fn scene(&self) -> String {
        self.file.scene.clone()
    }

    /// The seed of the solve.
    #[getter]
    fn seed(&self) -> u64 {
        self.file.seed
    }

    /// Whether the solve found a path.
    #[getter]
    fn solved(&self) -> bool {
        self.file.solved
    }

    /// Statistics of the solve (dict: `time_s`, `nodes_generated`, ...).
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.arrays().stats(py)
    }

    /// The contact model (dict: `kind`, `mu`, `mu_t`, `cone_edges`, `torque_scale`,
    /// `rolling`: whether the file's contacts roll, thesis chapter 5).
    #[getter]
    fn contact_model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.file.contact_model;
        let d = PyDict::new(py);
        d.set_item("kind", &m.kind)?;
        d.set_item("mu", m.mu)?;
        d.set_item("mu_t", m.mu_t)?;
        d.set_item("cone_edges", m.cone_edges)?;
        d.set_item("torque_scale", m.torque_scale)?;
        d.set_item("rolling", m.rolling)?;
        Ok(d)
    }

    /// The scene's start object pose, `(7,)`.
    #[getter]
    fn start_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        pose_array(py, &self.file.start.object_pose)
    }

    /// The scene's goal object pose, `(7,)`.
    #[getter]
    fn goal_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        pose_array(py, &self.file.goal.object_pose)
    }

    /// The object: `{"vertices": (V, 3), "triangles": (T, 3) uint32, "centre": (3,)}` in the
    /// object frame.
    #[getter]
    fn object<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = mesh_dict(py, &self.file.object.mesh)?;
        d.set_item("centre", convert::vec3_array(py, self.file.object.centre))?;
        Ok(d)
    }

    /// The obstacles: a list of `{"vertices", "triangles", "pose"}` (mesh in the body frame,
    /// pose in the world).
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.file
            .obstacles
            .iter()
            .map(|o| {
                let d = mesh_dict(py, &o.mesh)?;
                d.set_item("pose", pose_array(py, &o.pose))?;
                Ok(d)
            })
            .collect()
    }

    /// The palm: `{"vertices", "triangles", "pose"}`.
    #[getter]
    fn palm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = mesh_dict(py, &self.file.palm.mesh)?;
        d.set_item("pose", pose_array(py, &self.file.palm.pose))?;
        Ok(d)
    }

    /// The fingers: a list of `{"links": [{"vertices", "triangles"}, ...] (link frames),
    /// "tip_link": int, "tip_radius": float, "joint_limits": (dof, 2), "tip_centre": (3,) or
    /// None}`.
    #[getter]
    fn fingers<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.file
            .fingers
            .iter()
            .map(|f| {
                let d = PyDict::new(py);
                let links = f.links.iter().map(|l| mesh_dict(py, &l.mesh)).collect::<PyResult<Vec<_>>>()?;
                d.set_item("links", links)?;
                d.set_item("tip_link", f.tip_link)?;
                d.set_item("tip_radius", f.tip_radius)?;
                let lim = &f.joint_limits;
                d.set_item("joint_limits", Array2::from_shape_fn((lim.len(), 2), |(i, k)| lim[i][k]).into_pyarray(py))?;
                d.set_item("tip_centre", f.tip_centre.map(|c| convert::vec3_array(py, c)))?;
                d.set_item("velocity_limits", f.velocity_limits.clone().map(|v| Array1::from(v).into_pyarray(py)))?;
                Ok(d)
            })
            .collect()
    }

    /// Object pose per waypoint, `(N, 7)` float64.
    #[getter]
    fn object_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        self.arrays().object_poses(py)
    }

    /// Joints per waypoint, `(N, fingers, dof)` float64 (NaN-padded when fingers differ).
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<Real>> {
        self.arrays().joints(py)
    }

    /// Which fingers hold the object at each waypoint, `(N, fingers)` bool.
    #[getter]
    fn contact_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        self.arrays().contact_mask(py)
    }

    /// Object-frame contact points, `(N, fingers, 3)` float64, NaN for free fingers.
    #[getter]
    fn contact_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<Real>> {
        self.arrays().contact_vectors(py, false)
    }

    /// Object-frame outward contact normals, `(N, fingers, 3)` float64, NaN for free fingers.
    #[getter]
    fn contact_normals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<Real>> {
        self.arrays().contact_vectors(py, true)
    }

    /// World pose of every link, `(N, fingers, links, 7)` float64 (NaN-padded).
    #[getter]
    fn link_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<Real>> {
        self.arrays().link_poses(py)
    }

    /// Segment of each waypoint, `(N,)` int64 (an index into `segments`).
    #[getter]
    fn segment_index<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.arrays().segment_index(py)
    }

    /// The finger moving at each waypoint (its segment's regrasp finger), or -1 in a
    /// transfer, `(N,)` int64.
    #[getter]
    fn moving_finger<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.arrays().moving_finger(py)
    }

    /// Kind of each segment: `"transfer"` or `"regrasp"`.
    #[getter]
    fn segment_kinds(&self) -> Vec<String> {
        self.arrays().segment_kinds()
    }

    /// The segments: a list of `{"kind", "first", "last", "finger"}` (waypoint indices,
    /// inclusive; `finger` None for a transfer).
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        self.arrays().segments(py)
    }

    /// Time stamps (s from the first waypoint), `(N,)` float64, from the waypoints' `t`
    /// (the timing of the hand's joint limits in dexcore's files); `None` when the file
    /// has none.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<Real>>> {
        self.arrays().times(py)
    }

    /// The solution's quality as the file stores it (`stats["quality"]`: `regrasps`,
    /// `regrasp_bound`, `regrasp_ratio`, `execution_time_s`, ...), `None` when absent.
    #[getter]
    fn quality<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.arrays().quality(py)
    }

    fn __len__(&self) -> usize {
        self.file.waypoints.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Trajectory(scene={:?}, seed={}, solved={}, waypoints={}, segments={})",
            self.file.scene,
            self.file.seed,
            self.file.solved,
            self.file.waypoints.len(),
            self.file.segments.len()
        )
    }
}
