//! The world as the manipulation planners see it: the validity layer's [`World`] (what is a
//! valid configuration or motion), the sampling structures built from it on first use and
//! shared by every solve in it, and the planner's policies from the scene.
//!
//! The validity layer knows nothing of the planners (as OMPL keeps its space information
//! below them); this is where the two meet. It dereferences to its [`World`], so a planning
//! world goes wherever a world is asked for.

use std::sync::OnceLock;

use crate::manipulation::sampling::grasp_first::GraspFirstMap;
use crate::manipulation::sampling::pose_zone::PoseZone;
use crate::manipulation::sampling::reach::ReachMap;
use crate::path::World;
use crate::scene::{RollingLanding, Scene};

/// A [`World`] with the planners' sampling structures and policies.
pub struct PlanningWorld {
    world: World,
    /// Where finger gaits re-land a finger whose contact rolled (thesis 5.3); `None` when
    /// the contacts do not roll.
    pub rolling_landing: Option<RollingLanding>,
    /// The zone of object positions for grasp generation, built on first use (about 0.2 s).
    pose_zone: OnceLock<PoseZone>,
    /// Where each finger can touch the object, built on first use.
    reach_map: OnceLock<ReachMap>,
    /// Stable contact sets and fingertip voxels for grasp-first generation, built on first use.
    grasp_first: OnceLock<GraspFirstMap>,
}

impl PlanningWorld {
    /// The planning world of a scene.
    #[must_use]
    pub fn new(scene: &Scene) -> Self {
        PlanningWorld {
            world: World::new(scene),
            rolling_landing: scene.rolling.then_some(scene.rolling_landing),
            pose_zone: OnceLock::new(),
            reach_map: OnceLock::new(),
            grasp_first: OnceLock::new(),
        }
    }

    /// The validity layer.
    #[must_use]
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The zone where grasp generation draws object positions (thesis 3.2.2).
    pub fn pose_zone(&self) -> &PoseZone {
        self.pose_zone.get_or_init(|| PoseZone::new(&self.world))
    }

    /// The fingers' voxel workspaces against the object's surface samples.
    pub fn reach_map(&self) -> &ReachMap {
        self.reach_map.get_or_init(|| ReachMap::new(&self.world))
    }

    /// The stable contact sets and fingertip voxels grasp-first generation draws from.
    pub fn grasp_first(&self) -> &GraspFirstMap {
        self.grasp_first.get_or_init(|| GraspFirstMap::new(self))
    }

    /// Builds the sampling structures a solve is about to use when it may use `threads`
    /// threads: the reach map (and the grasp-first map, which is built on it) on a second
    /// thread while this one builds the pose zone. Each structure is the same whichever
    /// thread builds it, so a solve's results do not depend on this; with one thread, or
    /// nothing to build beside the pose zone, they are built on first use as before.
    pub fn prepare(&self, threads: usize, reach_map: bool, grasp_first: bool) {
        if threads < 2 || !(reach_map || grasp_first) {
            return;
        }
        std::thread::scope(|s| {
            s.spawn(|| {
                self.reach_map();
                if grasp_first {
                    self.grasp_first();
                }
            });
            self.pose_zone();
        });
    }
}

impl std::ops::Deref for PlanningWorld {
    type Target = World;

    fn deref(&self) -> &World {
        &self.world
    }
}
