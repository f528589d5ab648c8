//! The serde schema of `dexcore-trajectory/1`.

use serde::{Deserialize, Serialize};

use crate::math::Real;

/// The format's name, as written in `format`.
pub const FORMAT: &str = "dexcore-trajectory/1";

/// A pose: position and unit quaternion `[w, x, y, z]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseJson {
    /// Position (m).
    pub position: [Real; 3],
    /// Quaternion `[w, x, y, z]`.
    pub quaternion: [Real; 4],
}

/// A closed triangle mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshJson {
    /// Vertices.
    pub vertices: Vec<[Real; 3]>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Start or goal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EndpointJson {
    /// Object pose as the scene gives it.
    pub object_pose: PoseJson,
    /// Explicit contacts of the scene, if any (extra field).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts: Option<Vec<ContactJson>>,
}

/// Contact model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactModelJson {
    /// `point_friction` or `soft_finger`.
    pub kind: String,
    /// Friction coefficient.
    pub mu: Real,
    /// Torsional coefficient (m).
    pub mu_t: Real,
    /// Edges per linearized cone.
    pub cone_edges: usize,
    /// Length dividing torques.
    pub torque_scale: Real,
    /// Rolling contacts (extra field, written only when true): in transfer segments the
    /// contact points may move continuously on the object and on the fingertips.
    #[serde(default, skip_serializing_if = "is_false")]
    pub rolling: bool,
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_false(b: &bool) -> bool {
    !*b
}

/// The object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectJson {
    /// Mesh in the object frame.
    pub mesh: MeshJson,
    /// Wrench centre G (object frame).
    pub centre: [Real; 3],
}

/// A placed body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacedMeshJson {
    /// Mesh in the body frame.
    pub mesh: MeshJson,
    /// Pose in the world.
    pub pose: PoseJson,
}

/// One link's geometry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkJson {
    /// Mesh in the link frame.
    pub mesh: MeshJson,
}

/// One finger.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FingerJson {
    /// Links, base to tip.
    pub links: Vec<LinkJson>,
    /// Index of the link that may touch the object.
    pub tip_link: usize,
    /// Tip radius (0 for sharp).
    pub tip_radius: Real,
    /// Joint limits.
    pub joint_limits: Vec<[Real; 2]>,
    /// Tip centre in the tip link frame (extra field).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_centre: Option<[Real; 3]>,
}

/// A contact at a waypoint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactJson {
    /// Finger index.
    pub finger: usize,
    /// Object-frame point.
    pub point: [Real; 3],
    /// Object-frame outward normal.
    pub normal: [Real; 3],
}

/// A waypoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WaypointJson {
    /// Index into `segments`.
    pub segment: usize,
    /// Object pose.
    pub object_pose: PoseJson,
    /// Joints per finger.
    pub joints: Vec<Vec<Real>>,
    /// Link poses per finger per link (world).
    pub link_poses: Vec<Vec<PoseJson>>,
    /// Fingers holding the object.
    pub contacts: Vec<ContactJson>,
}

/// A segment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentJson {
    /// `transfer` or `regrasp`.
    pub kind: String,
    /// First waypoint.
    pub first: usize,
    /// Last waypoint.
    pub last: usize,
    /// Moving finger of a regrasp.
    pub finger: Option<usize>,
}

/// A whole file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// Scene name.
    pub scene: String,
    /// Seed.
    pub seed: u64,
    /// Whether solved.
    pub solved: bool,
    /// Start.
    pub start: EndpointJson,
    /// Goal.
    pub goal: EndpointJson,
    /// Contact model.
    pub contact_model: ContactModelJson,
    /// Object.
    pub object: ObjectJson,
    /// Obstacles.
    pub obstacles: Vec<PlacedMeshJson>,
    /// Palm.
    pub palm: PlacedMeshJson,
    /// Fingers.
    pub fingers: Vec<FingerJson>,
    /// Waypoints.
    pub waypoints: Vec<WaypointJson>,
    /// Segments.
    pub segments: Vec<SegmentJson>,
    /// Statistics of the solve.
    pub stats: serde_json::Value,
}
