//! A manipulation path (eq. 2.14): alternating transfer and regrasp segments, each a dense
//! list of configurations, and the statistics of the solve that produced it.

use crate::config::Configuration;
use crate::math::Real;

/// Kind of a segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SegmentKind {
    /// Grasp fixed, object moving.
    Transfer,
    /// Object fixed, one finger moving from one contact to another.
    Regrasp {
        /// The moving finger.
        finger: usize,
    },
}

/// One segment: its kind and its configurations, first and last included.
#[derive(Clone, Debug)]
pub struct Segment {
    /// Transfer or regrasp.
    pub kind: SegmentKind,
    /// Configurations at the path resolution.
    pub configurations: Vec<Configuration>,
}

/// The regrasps of `segments`.
#[must_use]
pub fn regrasp_count(segments: &[Segment]) -> usize {
    segments.iter().filter(|s| matches!(s.kind, SegmentKind::Regrasp { .. })).count()
}

/// Wall-clock time spent in each phase (s).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PhaseTimes {
    /// Exploring GS_n (including endpoint grasps).
    pub explore: Real,
    /// Merging components (Algorithm 4).
    pub merge: Real,
    /// Decomposing GS_n paths (Algorithm 5).
    pub decompose: Real,
    /// Smoothing.
    pub smooth: Real,
    /// Planning the object alone (object-path guidance).
    pub object_path: Real,
    /// Planning the fingers again along the solution's object path, for fewer regrasps.
    pub reduce: Real,
    /// Improving the plan after the first solution ([`crate::manipulation::optimize`]).
    pub optimize: Real,
    /// Everything.
    pub total: Real,
}

/// Statistics of one solve.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SolveStats {
    /// Time per phase.
    pub time_s: PhaseTimes,
    /// Valid GS_n configurations generated (the thesis's "nodes generated").
    pub nodes_generated: usize,
    /// Nodes in the manipulation graph.
    pub graph_nodes: usize,
    /// Connected components at the end.
    pub components: usize,
    /// Transfer segments in the solution.
    pub transfers: usize,
    /// Regrasp segments in the solution.
    pub regrasps: usize,
    /// Object path length (eq. 3.11 metric, summed over waypoints).
    pub object_path_length: Real,
    /// Merge attempts (Algorithm 4 calls).
    pub merge_attempts: usize,
    /// Graph paths whose decomposition failed (their edge dropped, the search resumed).
    pub decomposition_failures: usize,
    /// Final alpha.
    pub alpha: Real,
    /// Grasp-generation attempts and rejections.
    pub generation: crate::manipulation::GenerationStats,
    /// The object planned alone to guide GS_n sampling.
    pub object_path: ObjectPathStats,
    /// The solution's quality ([`Solution::measure_quality`]); absent until measured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quality: Option<crate::manipulation::Quality>,
    /// Why an `auto` endpoint grasp was not found in the time (`start: ...` or `goal: ...`),
    /// when that ended the solve; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub endpoint_search: Option<String>,
    /// What the regrasp reduction did, when it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reduction: Option<crate::manipulation::local::fewer_regrasps::Reduction>,
    /// What an optimising solve did after its first solution, when it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimize: Option<crate::manipulation::optimize::OptimizeStats>,
    /// The general method's statistics (3.4), when it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub general: Option<crate::manipulation::general::GeneralStats>,
}

/// How planning the object alone went (see [`crate::manipulation::sampling::object_path`]).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ObjectPathStats {
    /// The RRT's status (`ExactSolution` when a path guides sampling; empty when the scene
    /// asks for no guide).
    pub status: String,
    /// RRT iterations run.
    pub iterations: usize,
    /// Nodes in both RRT trees.
    pub tree_nodes: usize,
    /// Waypoints of the path after shortcuts (0: no path).
    pub waypoints: usize,
    /// Its length (eq. 3.11 metric).
    pub length: Real,
    /// Transfers along it added to the graph (along the later paths too).
    pub transfers: usize,
    /// Object paths planned again where the graph stalled along the last one.
    pub replans: usize,
}

/// How a solve ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SolveStatus {
    /// Solved.
    Solved,
    /// Start invalid (with the reason).
    InvalidStart(String),
    /// Goal invalid (with the reason).
    InvalidGoal(String),
    /// Time or node limit reached.
    NoSolutionWithinLimits,
    /// Interrupted by the caller.
    Interrupted,
}

/// The result of a solve.
#[derive(Clone, Debug)]
pub struct Solution {
    /// How it ended.
    pub status: SolveStatus,
    /// The segments, when solved.
    pub segments: Vec<Segment>,
    /// Statistics.
    pub stats: SolveStats,
}

impl Solution {
    /// Whether a path was found.
    #[must_use]
    pub fn solved(&self) -> bool {
        self.status == SolveStatus::Solved
    }

    /// Measures the solution's quality into `stats.quality` ([`crate::manipulation::quality`]),
    /// once; nothing when unsolved.
    pub fn measure_quality(&mut self, world: &crate::path::World) {
        if self.solved() && self.stats.quality.is_none() {
            self.stats.quality = Some(crate::manipulation::quality::measure(world, &self.segments));
        }
    }
}
