//! The hand: a fixed palm and its fingers (thesis 2.1.2, fig. 4.3).

use super::finger::Finger;
use crate::geometry::BodyShape;
use crate::math::{Isometry3, Real};

/// Most links a hand may have over all its fingers (hand files are checked against it; the
/// collision checker's buffers are sized by it).
pub const MAX_LINKS: usize = 64;

/// The fixed palm; its frame is the world frame of the whole problem.
#[derive(Clone, Debug)]
pub struct Palm {
    /// Collision shape.
    pub shape: BodyShape,
    /// Pose of the shape in the world frame.
    pub pose: Isometry3,
}

/// A body of the hand, for collision exclusions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum HandBody {
    /// The palm.
    Palm,
    /// Link `link` of finger `finger`.
    Link {
        /// Finger index.
        finger: usize,
        /// Link index within the finger.
        link: usize,
    },
}

/// A hand: a fixed palm and `n` fingers.
#[derive(Clone, Debug)]
pub struct Hand {
    /// Hand name (from the hand file, e.g. `thesis4`).
    pub name: String,
    /// The palm.
    pub palm: Palm,
    /// The fingers, in file order.
    pub fingers: Vec<Finger>,
    /// The joints' speed and acceleration limits (the hand file's `[dynamics]`).
    pub dynamics: super::JointDynamics,
    /// Pairs of bodies never tested against each other (the robot file's or the hand file's
    /// collision exclusions), each pair sorted and listed once, on top of the pairs every
    /// hand skips (a finger's first link and the palm, consecutive links of one finger).
    pub exclusions: Vec<[HandBody; 2]>,
}

impl Hand {
    /// Whether the pair `a`-`b` is excluded from collision tests by [`Hand::exclusions`].
    #[must_use]
    pub fn excluded(&self, a: HandBody, b: HandBody) -> bool {
        let pair = if a <= b { [a, b] } else { [b, a] };
        self.exclusions.contains(&pair)
    }

    /// Total number of joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.fingers.iter().map(Finger::dof).sum()
    }

    /// Number of fingers.
    #[must_use]
    pub fn finger_count(&self) -> usize {
        self.fingers.len()
    }

    /// A conservative ball containing every fingertip position (centre, radius), the union of
    /// the fingers' reachability spheres; the thesis's "reachable zone" of the object (3.2.2).
    #[must_use]
    pub fn reach_ball(&self) -> (crate::math::Point3, Real) {
        let spheres: Vec<_> = self.fingers.iter().map(Finger::reach_sphere).collect();
        let n = spheres.len() as Real;
        let centre = crate::math::Point3::from(spheres.iter().map(|(c, _)| c.coords).sum::<crate::math::Vector3>() / n);
        let radius = spheres.iter().map(|(c, r)| (c - centre).norm() + r).fold(0.0, Real::max);
        (centre, radius)
    }
}
