//! The serde schema of `dexcore-trajectory/1`.

use serde::{Deserialize, Serialize};

use crate::math::Real;

/// The format's name, as written in `format`.
pub const FORMAT: &str = "dexcore-trajectory/1";

/// A pose: position and unit quaternion `[w, x, y, z]`.
///
/// Fields it does not know are skipped, as everywhere in a file: the format lets writers add
/// fields.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseJson {
    /// Position (m).
    pub position: [Real; 3],
    /// Quaternion `[w, x, y, z]`.
    pub quaternion: [Real; 4],
}

/// A closed triangle mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Joint speed limits (rad/s), one per joint (extension: time stamps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_limits: Option<Vec<Real>>,
}

/// A pair of bodies the hand excludes from collision tests: link `a` (`[finger, link]`)
/// against link `b`, or against the palm when `b` is `None` (extension: collision exclusions).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ExclusionJson {
    /// `[finger, link]`.
    pub a: [usize; 2],
    /// `[finger, link]`, or `None` for the palm.
    pub b: Option<[usize; 2]>,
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
    /// Seconds from the first waypoint (extension: time stamps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<Real>,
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
    /// Pairs of bodies not tested against each other (extension: collision exclusions;
    /// written only when the hand has some).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub collision_exclusions: Vec<ExclusionJson>,
    /// Waypoints.
    pub waypoints: Vec<WaypointJson>,
    /// Segments.
    pub segments: Vec<SegmentJson>,
    /// Statistics of the solve.
    pub stats: serde_json::Value,
}

/// Why a text is not a `dexcore-trajectory/1` file: where, which field, what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// Line of the error (1-based).
    pub line: usize,
    /// Column of the error (1-based).
    pub column: usize,
    /// The JSON path of the field at the error (`waypoints[3].object_pose.position`), empty
    /// at the top level.
    pub field: String,
    /// What is wrong, in serde's words.
    pub message: String,
}

impl std::fmt::Display for ParseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let field = if self.field.is_empty() { "the file" } else { &self.field };
        write!(f, "line {} column {}: {field}: {}", self.line, self.column, self.message)
    }
}

impl std::error::Error for ParseError {}

/// Parses a file's text, naming the field where it fails.
///
/// # Errors
/// When the text is not JSON or does not have the format's fields and types.
pub fn parse(text: &str) -> Result<TrajectoryFile, ParseError> {
    serde_json::from_str(text).map_err(|e| {
        let full = e.to_string();
        let message = full.rsplit_once(" at line ").map_or(full.as_str(), |(m, _)| m).to_string();
        let offset = byte_offset(text, e.line(), e.column());
        let (mut path, innermost_is_array) = path_at(text, offset);
        let message = if message.starts_with("missing field") {
            // serde reports a missing field at the object's end: name the object, not its last key.
            drop_last_key(&mut path);
            message
        } else if message == "trailing characters" && innermost_is_array {
            // The error points at the first element too many: name the array.
            drop_last_index(&mut path);
            "too many elements".to_string()
        } else {
            message
        };
        ParseError { line: e.line(), column: e.column(), field: path, message }
    })
}

/// The byte offset of a serde_json (line, column) position, both 1-based.
fn byte_offset(text: &str, line: usize, column: usize) -> usize {
    let line_start: usize = text.split_inclusive('\n').take(line.saturating_sub(1)).map(str::len).sum();
    (line_start + column.saturating_sub(1)).min(text.len())
}

fn drop_last_key(path: &mut String) {
    if path.ends_with(']') {
        return;
    }
    match path.rfind('.') {
        Some(dot) => path.truncate(dot),
        None => path.clear(),
    }
}

fn drop_last_index(path: &mut String) {
    if path.ends_with(']') {
        if let Some(open) = path.rfind('[') {
            path.truncate(open);
        }
    }
}

/// One open JSON container while scanning.
enum Frame {
    Object { key: Option<String> },
    Array { index: usize },
}

/// The JSON path of the innermost value open at `offset` in `text` (scanned as JSON up to
/// there), and whether that innermost container is an array.
fn path_at(text: &str, offset: usize) -> (String, bool) {
    let bytes = &text.as_bytes()[..offset.min(text.len())];
    let mut stack: Vec<Frame> = Vec::new();
    let mut expecting_key = false;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'{' => {
                stack.push(Frame::Object { key: None });
                expecting_key = true;
            }
            b'[' => stack.push(Frame::Array { index: 0 }),
            b'}' | b']' => {
                stack.pop();
                expecting_key = false;
            }
            b',' => match stack.last_mut() {
                Some(Frame::Array { index }) => *index += 1,
                Some(Frame::Object { .. }) => expecting_key = true,
                None => {}
            },
            b'"' => {
                let start = i + 1;
                i = start;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                if expecting_key {
                    if let Some(Frame::Object { key }) = stack.last_mut() {
                        *key = Some(String::from_utf8_lossy(&bytes[start..i.min(bytes.len())]).into_owned());
                    }
                    expecting_key = false;
                }
            }
            _ => {}
        }
        i += 1;
    }
    let mut path = String::new();
    for frame in &stack {
        match frame {
            Frame::Object { key: Some(k) } => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Frame::Object { key: None } => {}
            Frame::Array { index } => path.push_str(&format!("[{index}]")),
        }
    }
    (path, matches!(stack.last(), Some(Frame::Array { .. })))
}
