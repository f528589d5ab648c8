//! Grasp analysis on its own: force closure and epsilon quality of contacts given as
//! arrays, and the planner's grasp sampling (thesis 2.1.4 and 3.2.2).

use dexcore::config::Configuration;
use dexcore::grasp::{Contact, ContactModel, GraspAnalyzer};
use dexcore::manipulation::solve::{endpoint_configuration, ENDPOINT_ATTEMPTS};
use dexcore::manipulation::GraspGenerator;
use dexcore::math::{Point3, Real, Vector3};
use dexcore::path::{Scratch, World};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::convert::{self, FloatArg};
use crate::errors::{scene_error, Details};
use crate::scene::PyScene;

/// Parses a contact-model name.
pub(crate) fn contact_model(
    model: &str,
    mu: Real,
    mu_t: Real,
    cone_edges: usize,
    torque_scale: Real,
) -> PyResult<ContactModel> {
    let m = match model {
        "point_friction" => ContactModel::point_friction(mu, cone_edges, torque_scale),
        "soft_finger" => ContactModel::soft_finger(mu, mu_t, cone_edges, torque_scale),
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown contact model `{other}`, expected point_friction or soft_finger"
            )))
        }
    };
    m.validate().map_err(crate::errors::py_err)?;
    Ok(m)
}

/// Force closure of a grasp and its Ferrari-Canny epsilon quality.
///
/// `points` and `normals` are `(n, 3)` arrays in the object frame, normals OUTWARD (any
/// length but zero). Friction cones are linearized with `cone_edges` edges (inscribed, so the
/// test is conservative); `model` is `"point_friction"` or `"soft_finger"` (which also uses
/// `mu_t`, a length in metres). Torques are taken about `centre` (default the origin) and
/// divided by `torque_scale` (default the largest distance of a contact from `centre`).
///
/// Returns `(force_closure, epsilon)`; epsilon is 0 when the grasp is not force closure, and
/// fewer contacts than the model needs (3 point contacts, 2 soft fingers) is simply not
/// force closure.
#[pyfunction]
#[pyo3(signature = (points, normals, mu, cone_edges = 8, model = "point_friction", mu_t = 0.0, centre = None, torque_scale = None))]
#[allow(clippy::too_many_arguments)]
pub fn force_closure(
    py: Python<'_>,
    points: FloatArg<'_>,
    normals: FloatArg<'_>,
    mu: Real,
    cone_edges: usize,
    model: &str,
    mu_t: Real,
    centre: Option<FloatArg<'_>>,
    torque_scale: Option<Real>,
) -> PyResult<(bool, Real)> {
    let p = convert::rows(&points, "points", 3)?;
    let n = convert::rows(&normals, "normals", 3)?;
    if p.len() != n.len() {
        return Err(PyValueError::new_err(format!(
            "points and normals must have the same length, got {} and {}",
            p.len(),
            n.len()
        )));
    }
    if let Some(i) = n.iter().position(|v| Vector3::from(*v).norm() < 1e-12) {
        return Err(PyValueError::new_err(format!("normals[{i}] is zero")));
    }
    let centre = match centre {
        Some(c) => convert::point(&c, "centre")?,
        None => Point3::origin(),
    };
    let scale = match torque_scale {
        Some(s) => s,
        None => p.iter().map(|q| (Point3::from(*q) - centre).norm()).fold(0.0, Real::max),
    };
    if !(scale.is_finite() && scale > 0.0) {
        return Err(PyValueError::new_err(format!(
            "torque_scale must be a finite number > 0, got {scale} (with the default, the contacts must not all lie at `centre`)"
        )));
    }
    let model = contact_model(model, mu, mu_t, cone_edges, scale)?;
    let contacts: Vec<Contact> =
        p.iter().zip(&n).map(|(p, n)| Contact::new(Point3::from(*p), Vector3::from(*n))).collect();
    Ok(py.detach(|| {
        let mut analyzer = GraspAnalyzer::new();
        let closure = analyzer.is_force_closure(&model, &centre, &contacts);
        let epsilon = if closure { analyzer.epsilon_quality(&model, &centre, &contacts) } else { 0.0 };
        (closure, epsilon)
    }))
}

/// A whole-hand grasp: the object pose, which fingers hold it where, and every joint.
#[pyclass(name = "Grasp", module = "dexcore", frozen)]
pub struct PyGrasp {
    config: Configuration,
    /// Joints per finger, padded with NaN to the largest finger.
    joints: Vec<Vec<Real>>,
    max_dof: usize,
    force_closure: bool,
    epsilon: Real,
}

impl PyGrasp {
    pub(crate) fn new(world: &World, config: Configuration) -> Self {
        let joints: Vec<Vec<Real>> =
            (0..world.finger_count()).map(|f| world.finger_joints(&config.joints, f).to_vec()).collect();
        let max_dof = joints.iter().map(Vec::len).max().unwrap_or(0);
        let contacts: Vec<Contact> =
            config.contacts.iter().flatten().map(|c| Contact::new(c.point, c.normal)).collect();
        let centre = world.surface.centroid();
        let mut analyzer = GraspAnalyzer::new();
        let force_closure = analyzer.is_force_closure(&world.contact_model, &centre, &contacts);
        let epsilon =
            if force_closure { analyzer.epsilon_quality(&world.contact_model, &centre, &contacts) } else { 0.0 };
        PyGrasp { config, joints, max_dof, force_closure, epsilon }
    }

    fn per_finger<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&dexcore::geometry::SurfacePoint) -> [Real; 3],
    ) -> Bound<'py, PyArray2<Real>> {
        let n = self.config.contacts.len();
        Array2::from_shape_fn((n, 3), |(i, k)| self.config.contacts[i].as_ref().map_or(Real::NAN, |c| f(c)[k]))
            .into_pyarray(py)
    }
}

#[pymethods]
impl PyGrasp {
    /// Object pose in the world, `(7,)`: `[x, y, z, qw, qx, qy, qz]`.
    #[getter]
    fn object_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        convert::pose_array(py, &self.config.object_pose)
    }

    /// Joints, `(fingers, dof)` float64 (NaN-padded when fingers differ in dof).
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        let n = self.joints.len();
        Array2::from_shape_fn((n, self.max_dof), |(f, j)| self.joints[f].get(j).copied().unwrap_or(Real::NAN))
            .into_pyarray(py)
    }

    /// Which fingers hold the object, `(fingers,)` bool.
    #[getter]
    fn holding<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        Array1::from(self.config.holding()).into_pyarray(py)
    }

    /// Object-frame contact points, `(fingers, 3)` (NaN rows for free fingers).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        self.per_finger(py, |c| c.point.coords.into())
    }

    /// Object-frame outward unit normals, `(fingers, 3)` (NaN rows for free fingers).
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        self.per_finger(py, |c| c.normal.into())
    }

    /// Whether the held contacts are force closure under the scene's contact model.
    #[getter]
    fn force_closure(&self) -> bool {
        self.force_closure
    }

    /// Epsilon quality under the scene's contact model (0 when not force closure).
    #[getter]
    fn epsilon(&self) -> Real {
        self.epsilon
    }

    fn __repr__(&self) -> String {
        format!("Grasp(holding={}, epsilon={:.4})", self.config.holding_count(), self.epsilon)
    }
}

/// Samples up to `n` valid grasps with every finger on the object, as the planner does
/// (thesis 3.2.2: contacts in each finger's reach, facing it, the antipodal heuristic; IK,
/// collision and every sub-grasp force closure checked).
///
/// With `pose` (`(7,)`), the object stays at that pose; without it, each attempt also draws a
/// random object pose in the hand's reach (the planner's GS_n samples away from its object
/// path, drawn by the scene's `[planner] sampler`: `grasp_first`, a stable contact set then
/// a pose, or the thesis's `pose_first`). At most `attempts`
/// attempts are made in all (default 5000 per grasp asked), so fewer than `n` grasps may come
/// back. Deterministic for a given seed.
#[pyfunction]
#[pyo3(signature = (scene, pose = None, n = 1, seed = 0, attempts = None))]
pub fn sample_grasps(
    py: Python<'_>,
    scene: &PyScene,
    pose: Option<FloatArg<'_>>,
    n: usize,
    seed: u64,
    attempts: Option<usize>,
) -> PyResult<Vec<PyGrasp>> {
    let pose = pose.map(|p| convert::pose(&p, "pose")).transpose()?;
    let attempts = attempts.unwrap_or(ENDPOINT_ATTEMPTS.saturating_mul(n));
    let world = scene.world(py);
    let sampler = scene.scene.planner.sampler();
    let configs = py.detach(|| {
        let mut generator = GraspGenerator::new(&world);
        generator.set_sampler(sampler);
        let mut scratch = Scratch::default();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::new();
        for _ in 0..attempts {
            if out.len() >= n {
                break;
            }
            let got = match &pose {
                Some(p) => generator.attempt_at(p, &mut rng, &mut scratch),
                None => generator.attempt(&mut rng, &mut scratch),
            };
            out.extend(got);
        }
        out
    });
    Ok(configs.into_iter().map(|c| PyGrasp::new(&world, c)).collect())
}

/// The grasp the planner starts (`which="start"`) or ends (`"goal"`) with for `seed`
/// (default the scene's): explicit contacts placed and checked, or `auto` contacts sampled
/// from the seed's endpoint stream, exactly as a solve does. An `auto` goal asks only for the
/// pose: the regrasp reduction may end the plan on another valid grasp there (a solve with
/// `keep_regrasps=True` ends on this one).
///
/// Raises `SceneError` (`field` `start` or `goal`) when the endpoint is infeasible, with the
/// message `dex` gives.
#[pyfunction]
#[pyo3(signature = (scene, which = "start", seed = None))]
pub fn endpoint_grasp(py: Python<'_>, scene: &PyScene, which: &str, seed: Option<u64>) -> PyResult<PyGrasp> {
    let (endpoint, stream) = match which {
        "start" => (&scene.scene.start, 1),
        "goal" => (&scene.scene.goal, 2),
        other => return Err(PyValueError::new_err(format!("which must be \"start\" or \"goal\", got {other:?}"))),
    };
    let seed = seed.unwrap_or(scene.scene.planner.seed);
    let world = scene.world(py);
    let result = py.detach(|| {
        let mut generator = GraspGenerator::new(&world);
        let mut scratch = Scratch::default();
        endpoint_configuration(&world, endpoint, &mut generator, &mut scratch, seed, stream)
    });
    match result {
        Ok(c) => Ok(PyGrasp::new(&world, c)),
        Err(why) => Err(endpoint_error(&scene.scene.file, which, &why)),
    }
}

/// The error of an infeasible endpoint, worded as `dex solve` words it.
pub(crate) fn endpoint_error(file: &std::path::Path, which: &str, why: &str) -> PyErr {
    scene_error(
        format!("{}: {which}: {why}", file.display()),
        &Details { file: Some(file), field: Some(which), reason: Some(why), ..Details::default() },
    )
}
