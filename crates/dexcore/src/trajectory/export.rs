//! Writing a solution as a self-contained `dexcore-trajectory/1` file.

use super::format::{
    ContactJson, ContactModelJson, EndpointJson, FingerJson, LinkJson, MeshJson, ObjectJson, PlacedMeshJson, PoseJson,
    SegmentJson, TrajectoryFile, WaypointJson, FORMAT,
};
use crate::geometry::BodyShape;
use crate::geometry::{primitives, TriangleMesh};
use crate::grasp::ContactKind;
use crate::kinematics::LinkGeometry;
use crate::manipulation::timing::time_stamps;
use crate::manipulation::{quality, SegmentKind, Solution};
use crate::math::{Isometry3, Point3, Real, UnitQuaternion, Vector3};

use crate::path::World;
use crate::scene::{Endpoint, EndpointContacts, Scene};

/// Deviation of exported link meshes from the capsules checked (m), inscribed; within the
/// format's 2e-4 m allowance for exported meshes.
pub const LINK_MESH_TOLERANCE: Real = 1e-4;
pub use crate::geometry::body_shape::BODY_MESH_TOLERANCE;

/// Export settings.
#[derive(Clone, Copy, Debug, Default)]
pub struct ExportOptions {
    /// Write zeros for the wall-clock times, so that files of the same scene and seed are
    /// identical byte for byte.
    pub reproducible: bool,
}

/// A pose in the file's convention.
#[must_use]
pub fn pose_json(p: &Isometry3) -> PoseJson {
    let q = p.rotation.quaternion();
    let t = p.translation.vector;
    PoseJson { position: [t.x, t.y, t.z], quaternion: [q.w, q.i, q.j, q.k] }
}

fn mesh_json(m: &TriangleMesh) -> MeshJson {
    MeshJson { vertices: m.vertices.iter().map(|v| [v.x, v.y, v.z]).collect(), triangles: m.triangles.clone() }
}

/// The mesh of a link capsule in its link frame.
///
/// # Errors
/// When the tolerance would need too many triangles.
pub fn link_mesh(g: &LinkGeometry) -> crate::Result<TriangleMesh> {
    let axis = g.b - g.a;
    let length = axis.norm();
    if length < 1e-12 {
        let mut m = primitives::sphere(g.radius, LINK_MESH_TOLERANCE)?;
        for v in &mut m.vertices {
            *v += g.a.coords;
        }
        return Ok(m);
    }
    let mut m = primitives::capsule(g.radius, 0.5 * length, LINK_MESH_TOLERANCE)?;
    let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    let centre = nalgebra::center(&g.a, &g.b);
    for v in &mut m.vertices {
        *v = centre + rotation * v.coords;
    }
    Ok(m)
}

fn placed(body: &BodyShape, pose: &Isometry3) -> crate::Result<PlacedMeshJson> {
    Ok(PlacedMeshJson { mesh: mesh_json(&body.export_mesh(BODY_MESH_TOLERANCE)?), pose: pose_json(pose) })
}

fn endpoint_json(e: &Endpoint) -> EndpointJson {
    let contacts = match &e.contacts {
        EndpointContacts::Auto => None,
        EndpointContacts::Explicit(list) => Some(
            list.iter()
                .map(|(f, c)| ContactJson { finger: *f, point: c.point.coords.into(), normal: c.normal.into() })
                .collect(),
        ),
    };
    EndpointJson { object_pose: pose_json(&e.object_pose), contacts }
}

/// The trajectory file of `solution`.
///
/// # Errors
/// When a body cannot be meshed finely enough.
pub fn export(
    scene: &Scene,
    world: &World,
    solution: &Solution,
    seed: u64,
    options: ExportOptions,
) -> crate::Result<TrajectoryFile> {
    let m = &scene.contact_model;
    let fingers = scene
        .hand
        .fingers
        .iter()
        .map(|f| {
            Ok(FingerJson {
                links: f
                    .links
                    .iter()
                    .map(|g| Ok(LinkJson { mesh: mesh_json(&link_mesh(g)?) }))
                    .collect::<crate::Result<_>>()?,
                tip_link: f.tip_link(),
                tip_radius: f.tip_radius,
                joint_limits: f.joints.iter().map(|j| j.limits).collect(),
                tip_centre: Some(f.tip.coords.into()),
                velocity_limits: Some(vec![world.hand.dynamics.velocity_limit; f.dof()]),
            })
        })
        .collect::<crate::Result<_>>()?;
    // The timing of the hand's joint limits, one stamp per waypoint in the order written.
    let times = time_stamps(world, &solution.segments);
    let mut waypoints = Vec::new();
    let mut segments = Vec::new();
    let mut link_poses = Vec::new();
    for (si, s) in solution.segments.iter().enumerate() {
        let first = waypoints.len();
        for c in &s.configurations {
            world.link_poses(&c.joints, &mut link_poses);
            waypoints.push(WaypointJson {
                segment: si,
                object_pose: pose_json(&c.object_pose),
                joints: (0..world.finger_count()).map(|f| world.finger_joints(&c.joints, f).to_vec()).collect(),
                link_poses: (0..world.finger_count())
                    .map(|f| {
                        let o = world.link_offsets[f];
                        link_poses[o..o + scene.hand.fingers[f].links.len()].iter().map(pose_json).collect()
                    })
                    .collect(),
                contacts: c
                    .contacts
                    .iter()
                    .enumerate()
                    .filter_map(|(f, c)| {
                        c.map(|c| ContactJson { finger: f, point: c.point.coords.into(), normal: c.normal.into() })
                    })
                    .collect(),
                t: times.get(waypoints.len()).copied(),
            });
        }
        let (kind, finger) = match s.kind {
            SegmentKind::Transfer => ("transfer", None),
            SegmentKind::Regrasp { finger } => ("regrasp", Some(finger)),
        };
        segments.push(SegmentJson { kind: kind.into(), first, last: waypoints.len() - 1, finger });
    }
    let mut stats = solution.stats.clone();
    if solution.solved() && stats.quality.is_none() {
        stats.quality = Some(quality::measure(world, &solution.segments));
    }
    if options.reproducible {
        stats.time_s = Default::default();
        for point in stats.optimize.iter_mut().flat_map(|o| o.curve.iter_mut()) {
            point.t_s = 0.0;
        }
    }
    let centre: Point3 = world.surface.centroid();
    let object_mesh = MeshJson {
        vertices: world.surface.shape().vertices().iter().map(|v| [v.x, v.y, v.z]).collect(),
        triangles: world.surface.shape().indices().to_vec(),
    };
    Ok(TrajectoryFile {
        format: FORMAT.into(),
        scene: scene.name.clone(),
        seed,
        solved: solution.solved(),
        start: endpoint_json(&scene.start),
        goal: endpoint_json(&scene.goal),
        contact_model: ContactModelJson {
            kind: match m.kind {
                ContactKind::PointFriction => "point_friction".into(),
                ContactKind::SoftFinger => "soft_finger".into(),
            },
            mu: m.mu,
            mu_t: m.mu_t,
            cone_edges: m.cone_edges,
            torque_scale: m.torque_scale,
            rolling: world.rolling,
        },
        object: ObjectJson { mesh: object_mesh, centre: centre.coords.into() },
        obstacles: scene.obstacles.iter().map(|(b, p)| placed(b, p)).collect::<crate::Result<_>>()?,
        palm: placed(&scene.hand.palm.shape, &scene.hand.palm.pose)?,
        fingers,
        collision_exclusions: scene.hand.exclusions.iter().filter_map(exclusion_json).collect(),
        waypoints,
        segments,
        stats: serde_json::to_value(&stats).unwrap_or(serde_json::Value::Null),
    })
}

/// A collision exclusion of the hand in the file's form (the palm last).
fn exclusion_json(pair: &[crate::kinematics::HandBody; 2]) -> Option<super::format::ExclusionJson> {
    use crate::kinematics::HandBody;
    let link = |b: &HandBody| match *b {
        HandBody::Link { finger, link } => Some([finger, link]),
        HandBody::Palm => None,
    };
    match (link(&pair[0]), link(&pair[1])) {
        (Some(a), b) => Some(super::format::ExclusionJson { a, b }),
        (None, Some(a)) => Some(super::format::ExclusionJson { a, b: None }),
        (None, None) => None,
    }
}
