//! `Scene` and its read-only views: hand, fingers (with FK and IK), object, obstacles,
//! start and goal.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use dexcore::collision::BodyShape;
use dexcore::geometry::SurfacePoint;
use dexcore::kinematics::Finger;
use dexcore::manipulation::PlanningWorld;
use dexcore::math::{Isometry3, Point3, Real};
use dexcore::scene::{AlphaSchedule, Endpoint, EndpointContacts, Guide};
use dexcore::trajectory::export::{link_mesh, BODY_MESH_TOLERANCE};
use dexcore::trajectory::format::MeshJson;
use dexcore::Scene;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{self, FloatArg};
use crate::errors::py_err;

/// A validated task loaded from a scene file (TOML): hand, object, obstacles, contact
/// model, start, goal and planner parameters. Read-only.
#[pyclass(name = "Scene", module = "dexcore", frozen)]
pub struct PyScene {
    pub(crate) scene: Arc<Scene>,
    world: OnceLock<Arc<PlanningWorld>>,
}

impl PyScene {
    pub(crate) fn new(scene: Scene) -> Self {
        PyScene { scene: Arc::new(scene), world: OnceLock::new() }
    }

    /// The collision world of the scene, built once on first use.
    pub(crate) fn world(&self, py: Python<'_>) -> Arc<PlanningWorld> {
        if let Some(w) = self.world.get() {
            return w.clone();
        }
        let scene = self.scene.clone();
        let built = py.detach(move || Arc::new(PlanningWorld::new(&scene)));
        self.world.get_or_init(|| built).clone()
    }
}

fn mesh_json(body: &BodyShape) -> PyResult<MeshJson> {
    let m = body.export_mesh(BODY_MESH_TOLERANCE).map_err(py_err)?;
    Ok(MeshJson { vertices: m.vertices.iter().map(|v| [v.x, v.y, v.z]).collect(), triangles: m.triangles.clone() })
}

#[pymethods]
impl PyScene {
    /// Loads and validates a scene file.
    ///
    /// Raises `SceneError` (a `ValueError`) naming the file, the line and column or the
    /// field, and the reason; `FileNotFoundError` when the file does not exist.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let scene = py.detach(|| Scene::load(&path)).map_err(py_err)?;
        Ok(PyScene::new(scene))
    }

    /// The scene file a name or path designates, resolved as `dex` resolves it (the core's
    /// `dexcore::scene::resolve`): the path as given if anything is there, else for a bare
    /// name `scenes/NAME[.toml]` under the current directory, then under `$DEXCORE_SCENES`,
    /// then the bundled scenes. Raises `FileNotFoundError` naming the places looked in.
    #[staticmethod]
    fn resolve(name: &str) -> PyResult<PathBuf> {
        dexcore::scene::resolve(name).map_err(|e| match e {
            dexcore::Error::NoSuchScene { .. } => PyFileNotFoundError::new_err(e.to_string()),
            other => PyValueError::new_err(other.to_string()),
        })
    }

    /// Builds a scene from the text of a scene file. `path` names the text in error messages
    /// and anchors relative paths (hand and mesh files); default `<string>` in the current
    /// directory.
    #[staticmethod]
    #[pyo3(signature = (text, path = None))]
    fn from_toml(py: Python<'_>, text: &str, path: Option<PathBuf>) -> PyResult<Self> {
        let path = path.unwrap_or_else(|| PathBuf::from("<string>"));
        let scene = py.detach(|| Scene::from_toml(text, &path)).map_err(py_err)?;
        Ok(PyScene::new(scene))
    }

    /// The scene's name (the file stem unless the file gives one).
    #[getter]
    fn name(&self) -> String {
        self.scene.name.clone()
    }

    /// What the scene reproduces, if the file says.
    #[getter]
    fn description(&self) -> Option<String> {
        self.scene.description.clone()
    }

    /// The file the scene came from.
    #[getter]
    fn file(&self) -> PathBuf {
        self.scene.file.clone()
    }

    /// The hand.
    #[getter]
    fn hand(&self) -> PyHand {
        PyHand { scene: self.scene.clone() }
    }

    /// The object to manipulate.
    #[getter]
    fn object(&self) -> PySceneObject {
        PySceneObject { scene: self.scene.clone() }
    }

    /// The fixed obstacles, each a `Body` (mesh in its own frame and world pose).
    #[getter]
    fn obstacles(&self) -> PyResult<Vec<PyBody>> {
        self.scene
            .obstacles
            .iter()
            .map(|(b, p)| Ok(PyBody { mesh: mesh_json(b)?, pose: *p, description: describe_kind(b) }))
            .collect()
    }

    /// The contact model: `{"kind": "point_friction" | "soft_finger", "mu", "mu_t",
    /// "cone_edges", "torque_scale", "rolling"}` (torque_scale: the length dividing torques,
    /// the object's bounding radius about its centroid; rolling: `[contact] rolling`).
    #[getter]
    fn contact_model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = contact_model_dict(py, &self.scene.contact_model)?;
        d.set_item("rolling", self.scene.rolling)?;
        Ok(d)
    }

    /// The start: object pose and contacts.
    #[getter]
    fn start(&self) -> PyEndpoint {
        PyEndpoint::from_core(&self.scene.start)
    }

    /// The goal: object pose and contacts.
    #[getter]
    fn goal(&self) -> PyEndpoint {
        PyEndpoint::from_core(&self.scene.goal)
    }

    /// The planner parameters: `{"alpha": float | {"start", "step", "min"}, "time_limit",
    /// "node_limit", "seed", "guide", "sampler"}` (`guide`: `"object_path"` or `"none"`;
    /// `sampler`: `"grasp_first"` or `"pose_first"`, by default the latter with the object
    /// path and the former without).
    #[getter]
    fn planner<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.scene.planner;
        let d = PyDict::new(py);
        match p.alpha {
            AlphaSchedule::Fixed(a) => d.set_item("alpha", a)?,
            AlphaSchedule::Decreasing { start, step, min } => {
                let a = PyDict::new(py);
                a.set_item("start", start)?;
                a.set_item("step", step)?;
                a.set_item("min", min)?;
                d.set_item("alpha", a)?;
            }
            // Future schedules are shown by their debug form.
            #[allow(unreachable_patterns)]
            other => d.set_item("alpha", format!("{other:?}"))?,
        }
        d.set_item("time_limit", p.time_limit)?;
        d.set_item("node_limit", p.node_limit)?;
        d.set_item("seed", p.seed)?;
        d.set_item("guide", if p.guide == Guide::None { "none" } else { "object_path" })?;
        d.set_item("sampler", p.sampler().name())?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(name={:?}, hand={:?}, fingers={}, object={:?}, obstacles={})",
            self.scene.name,
            self.scene.hand.name,
            self.scene.hand.finger_count(),
            self.scene.object.description,
            self.scene.obstacles.len()
        )
    }
}

pub(crate) fn contact_model_dict<'py>(
    py: Python<'py>,
    m: &dexcore::grasp::ContactModel,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "kind",
        match m.kind {
            dexcore::grasp::ContactKind::PointFriction => "point_friction",
            dexcore::grasp::ContactKind::SoftFinger => "soft_finger",
        },
    )?;
    d.set_item("mu", m.mu)?;
    d.set_item("mu_t", m.mu_t)?;
    d.set_item("cone_edges", m.cone_edges)?;
    d.set_item("torque_scale", m.torque_scale)?;
    Ok(d)
}

fn describe_kind(b: &BodyShape) -> String {
    use dexcore::collision::ShapeKind;
    match &b.kind {
        ShapeKind::Sphere { radius } => format!("sphere r={radius}"),
        ShapeKind::Box { half_extents: h } => format!("box {}x{}x{}", 2.0 * h[0], 2.0 * h[1], 2.0 * h[2]),
        ShapeKind::Cylinder { radius, half_height } => format!("cylinder r={radius} length={}", 2.0 * half_height),
        ShapeKind::Capsule { radius, half_height } => format!("capsule r={radius} length={}", 2.0 * half_height),
        ShapeKind::Torus { major_radius, minor_radius } => format!("torus R={major_radius} r={minor_radius}"),
        ShapeKind::Mesh(m) => format!("mesh, {} triangles", m.triangles.len()),
        #[allow(unreachable_patterns)]
        _ => "body".into(),
    }
}

/// A rigid body of the scene (palm or obstacle): its mesh in its own frame and its pose in
/// the world.
#[pyclass(name = "Body", module = "dexcore", frozen)]
pub struct PyBody {
    mesh: MeshJson,
    pose: Isometry3,
    description: String,
}

#[pymethods]
impl PyBody {
    /// Mesh vertices in the body frame, `(V, 3)` float64 (m).
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        convert::rows_array(py, self.mesh.vertices.iter().copied())
    }

    /// Mesh triangles, `(T, 3)` uint32, counter-clockwise seen from outside.
    #[getter]
    fn triangles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u32>> {
        convert::triangles_array(py, &self.mesh.triangles)
    }

    /// Pose in the world, `(7,)`: `[x, y, z, qw, qx, qy, qz]`.
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        convert::pose_array(py, &self.pose)
    }

    /// What the body was made from.
    #[getter]
    fn description(&self) -> String {
        self.description.clone()
    }

    fn __repr__(&self) -> String {
        format!("Body({:?}, {} triangles)", self.description, self.mesh.triangles.len())
    }
}

/// The object: its surface mesh (object frame), centroid and size.
#[pyclass(name = "SceneObject", module = "dexcore", frozen)]
pub struct PySceneObject {
    scene: Arc<Scene>,
}

#[pymethods]
impl PySceneObject {
    /// What the object is (`sphere r=0.035, 4500 triangles`).
    #[getter]
    fn description(&self) -> String {
        self.scene.object.description.clone()
    }

    /// Surface vertices in the object frame, `(V, 3)` float64.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        let s = self.scene.object.surface.shape();
        convert::rows_array(py, s.vertices().iter().map(|v| [v.x, v.y, v.z]))
    }

    /// Surface triangles, `(T, 3)` uint32, counter-clockwise seen from outside.
    #[getter]
    fn triangles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u32>> {
        convert::triangles_array(py, self.scene.object.surface.shape().indices())
    }

    /// Centroid of the enclosed volume (object frame): the centre of the wrenches.
    #[getter]
    fn centroid<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        convert::vec3_array(py, self.scene.object.surface.centroid().coords.into())
    }

    /// Radius of the smallest ball about the centroid holding the object (m).
    #[getter]
    fn characteristic_length(&self) -> Real {
        self.scene.object.surface.characteristic_length()
    }

    /// Surface area (m^2).
    #[getter]
    fn area(&self) -> Real {
        self.scene.object.surface.total_area()
    }

    /// Enclosed volume (m^3).
    #[getter]
    fn volume(&self) -> Real {
        self.scene.object.surface.volume()
    }

    /// Signed distance of object-frame points to the surface (negative inside), `(n,)`.
    fn signed_distance<'py>(&self, py: Python<'py>, points: FloatArg<'py>) -> PyResult<Bound<'py, PyArray1<Real>>> {
        let pts = convert::rows(&points, "points", 3)?;
        let s = &self.scene.object.surface;
        Ok(Array1::from(pts.iter().map(|p| s.signed_distance(&Point3::from(*p))).collect::<Vec<_>>()).into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        format!("SceneObject({:?})", self.scene.object.description)
    }
}

/// The hand: a fixed palm (its frame is the world frame) and its fingers.
#[pyclass(name = "Hand", module = "dexcore", frozen)]
pub struct PyHand {
    scene: Arc<Scene>,
}

#[pymethods]
impl PyHand {
    /// The hand's name (`thesis4`).
    #[getter]
    fn name(&self) -> String {
        self.scene.hand.name.clone()
    }

    /// The palm as a `Body`.
    #[getter]
    fn palm(&self) -> PyResult<PyBody> {
        let p = &self.scene.hand.palm;
        Ok(PyBody { mesh: mesh_json(&p.shape)?, pose: p.pose, description: describe_kind(&p.shape) })
    }

    /// The fingers, in file order.
    #[getter]
    fn fingers(&self) -> Vec<PyFinger> {
        (0..self.scene.hand.finger_count()).map(|index| PyFinger { scene: self.scene.clone(), index }).collect()
    }

    /// Total number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.scene.hand.dof()
    }

    fn __len__(&self) -> usize {
        self.scene.hand.finger_count()
    }

    fn __repr__(&self) -> String {
        format!(
            "Hand({:?}, {} fingers, {} joints)",
            self.scene.hand.name,
            self.scene.hand.finger_count(),
            self.scene.hand.dof()
        )
    }
}

/// One finger: a serial chain of revolute joints with capsule links and a hemispherical
/// tip. Forward and inverse kinematics work in the world (palm) frame.
#[pyclass(name = "Finger", module = "dexcore", frozen)]
pub struct PyFinger {
    scene: Arc<Scene>,
    index: usize,
}

impl PyFinger {
    fn finger(&self) -> &Finger {
        &self.scene.hand.fingers[self.index]
    }

    fn joints_arg(&self, q: &FloatArg<'_>, name: &str) -> PyResult<Vec<Real>> {
        convert::vector(q, name, Some(self.finger().dof()))
    }

    fn solve_ik(&self, target: &Point3, q0: Option<FloatArg<'_>>) -> PyResult<Option<Vec<Real>>> {
        let f = self.finger();
        let mut q = match q0 {
            Some(q0) => self.joints_arg(&q0, "q0")?,
            None => f.mid_range(),
        };
        Ok(f.inverse(target, &mut q).then_some(q))
    }
}

#[pymethods]
impl PyFinger {
    /// Index of the finger in the hand.
    #[getter]
    fn index(&self) -> usize {
        self.index
    }

    /// The finger's name (from the hand file).
    #[getter]
    fn name(&self) -> String {
        self.finger().name.clone()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.finger().dof()
    }

    /// Joint limits, `(dof, 2)` float64 (radians): lower, upper.
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        let j = &self.finger().joints;
        Array2::from_shape_fn((j.len(), 2), |(i, k)| j[i].limits[k]).into_pyarray(py)
    }

    /// Pose of the finger base in the world, `(7,)`.
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        convert::pose_array(py, &self.finger().base)
    }

    /// Fingertip ball radius (0 for a sharp tip).
    #[getter]
    fn tip_radius(&self) -> Real {
        self.finger().tip_radius
    }

    /// Tip-ball centre in the last link's frame, `(3,)`.
    #[getter]
    fn tip<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        convert::vec3_array(py, self.finger().tip.coords.into())
    }

    /// Link capsules in their link frames, `(links, 7)`: `[ax, ay, az, bx, by, bz, radius]`.
    #[getter]
    fn link_capsules<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        let l = &self.finger().links;
        Array2::from_shape_fn((l.len(), 7), |(i, k)| match k {
            0..=2 => l[i].a[k],
            3..=5 => l[i].b[k - 3],
            _ => l[i].radius,
        })
        .into_pyarray(py)
    }

    /// The link meshes, in each link's frame, as the trajectory file writes them: a list of
    /// `{"vertices": (V, 3), "triangles": (T, 3) uint32}`.
    fn link_meshes<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.finger()
            .links
            .iter()
            .map(|g| {
                let m = link_mesh(g).map_err(py_err)?;
                let json = MeshJson {
                    vertices: m.vertices.iter().map(|v| [v.x, v.y, v.z]).collect(),
                    triangles: m.triangles.clone(),
                };
                convert::mesh_dict(py, &json)
            })
            .collect()
    }

    /// Mid-range joint values, `(dof,)`: a neutral posture.
    fn mid_range<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        Array1::from(self.finger().mid_range()).into_pyarray(py)
    }

    /// Whether `q` respects every joint limit (with slack `tol`).
    #[pyo3(signature = (q, tol = 0.0))]
    fn within_limits(&self, q: FloatArg<'_>, tol: Real) -> PyResult<bool> {
        Ok(self.finger().within_limits(&self.joints_arg(&q, "q")?, tol))
    }

    /// Forward kinematics: the world pose of every link for joints `q`, `(dof, 7)`.
    fn forward<'py>(&self, py: Python<'py>, q: FloatArg<'py>) -> PyResult<Bound<'py, PyArray2<Real>>> {
        let q = self.joints_arg(&q, "q")?;
        let f = self.finger();
        let mut out = vec![Isometry3::identity(); f.dof()];
        f.forward(&q, &mut out);
        let flat: Vec<Real> = out.iter().flat_map(convert::pose_values).collect();
        Ok(Array2::from_shape_vec((out.len(), 7), flat).expect("dof x 7").into_pyarray(py))
    }

    /// World pose of the last link for joints `q`, `(7,)`.
    fn tip_frame<'py>(&self, py: Python<'py>, q: FloatArg<'py>) -> PyResult<Bound<'py, PyArray1<Real>>> {
        let q = self.joints_arg(&q, "q")?;
        Ok(convert::pose_array(py, &self.finger().tip_frame(&q)))
    }

    /// World position of the fingertip centre for joints `q`, `(3,)`.
    fn tip_centre<'py>(&self, py: Python<'py>, q: FloatArg<'py>) -> PyResult<Bound<'py, PyArray1<Real>>> {
        let q = self.joints_arg(&q, "q")?;
        Ok(convert::vec3_array(py, self.finger().tip_centre(&q).coords.into()))
    }

    /// Inverse kinematics: joints putting the tip centre at `target` (world, `(3,)`), or
    /// `None` when out of reach or outside the joint limits. `q0` is the warm start of the
    /// numerical solver (default mid-range); the closed-form solver ignores it.
    #[pyo3(signature = (target, q0 = None))]
    fn inverse<'py>(
        &self,
        py: Python<'py>,
        target: FloatArg<'py>,
        q0: Option<FloatArg<'py>>,
    ) -> PyResult<Option<Bound<'py, PyArray1<Real>>>> {
        let target = convert::point(&target, "target")?;
        Ok(self.solve_ik(&target, q0)?.map(|q| Array1::from(q).into_pyarray(py)))
    }

    /// Joints that put the fingertip on a contact: the tip centre at
    /// `point + tip_radius * normal` (world frame; `normal` outward from the object, made
    /// unit), or `None`.
    #[pyo3(signature = (point, normal, q0 = None))]
    fn inverse_contact<'py>(
        &self,
        py: Python<'py>,
        point: FloatArg<'py>,
        normal: FloatArg<'py>,
        q0: Option<FloatArg<'py>>,
    ) -> PyResult<Option<Bound<'py, PyArray1<Real>>>> {
        let p = convert::point(&point, "point")?;
        let n = convert::point(&normal, "normal")?.coords;
        let len = n.norm();
        if len < 1e-12 {
            return Err(PyValueError::new_err("normal must not be zero"));
        }
        let target = p + n / len * self.finger().tip_radius;
        Ok(self.solve_ik(&target, q0)?.map(|q| Array1::from(q).into_pyarray(py)))
    }

    fn __repr__(&self) -> String {
        format!("Finger({}, {:?}, dof={})", self.index, self.finger().name, self.finger().dof())
    }
}

/// Start or goal: the object pose and the grasp (`auto`, or explicit contacts).
#[pyclass(name = "Endpoint", module = "dexcore", frozen)]
pub struct PyEndpoint {
    pose: Isometry3,
    contacts: Option<Vec<(usize, SurfacePoint)>>,
}

impl PyEndpoint {
    fn from_core(e: &Endpoint) -> Self {
        let contacts = match &e.contacts {
            EndpointContacts::Auto => None,
            EndpointContacts::Explicit(list) => Some(list.clone()),
            #[allow(unreachable_patterns)]
            _ => None,
        };
        PyEndpoint { pose: e.object_pose, contacts }
    }
}

#[pymethods]
impl PyEndpoint {
    /// Object pose in the world, `(7,)`: `[x, y, z, qw, qx, qy, qz]`.
    #[getter]
    fn object_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        convert::pose_array(py, &self.pose)
    }

    /// Whether the grasp is sampled by the planner (`contacts = "auto"`).
    #[getter]
    fn auto(&self) -> bool {
        self.contacts.is_none()
    }

    /// Fingers of the explicit contacts, `(k,)` int64 (empty when auto).
    #[getter]
    fn contact_fingers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self.contacts.iter().flatten().map(|(f, _)| *f as i64).collect();
        Array1::from(v).into_pyarray(py)
    }

    /// Object-frame contact points, `(k, 3)` (on the surface; empty when auto).
    #[getter]
    fn contact_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        let rows: Vec<[Real; 3]> = self.contacts.iter().flatten().map(|(_, c)| c.point.coords.into()).collect();
        convert::rows_array(py, rows.into_iter())
    }

    /// Object-frame outward normals, `(k, 3)` (empty when auto).
    #[getter]
    fn contact_normals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        let rows: Vec<[Real; 3]> = self.contacts.iter().flatten().map(|(_, c)| c.normal.into()).collect();
        convert::rows_array(py, rows.into_iter())
    }

    fn __repr__(&self) -> String {
        let t = self.pose.translation.vector;
        let what = match &self.contacts {
            None => "auto".to_string(),
            Some(c) => format!("{} explicit contacts", c.len()),
        };
        format!("Endpoint(position=[{:.4}, {:.4}, {:.4}], contacts={what})", t.x, t.y, t.z)
    }
}
