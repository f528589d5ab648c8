//! Where a regrasped finger lands in a finger gait: the one landing policy of the
//! decomposition's gait ([`super::decompose`]) and of the gait along the object path
//! (`graph::guided`).
//!
//! A gait regrasps the finger that blocks a transfer onto one of a few targets, contacts the
//! coming motion will carry across the finger's room, tried in order. With rolling contacts
//! and `rolling_landing = "against_rolling"` (thesis 5.3: "chaque repositionnement de doigt
//! doit donc se faire de sorte que la nouvelle position du contact soit le plus loin possible
//! dans la direction opposée à celle du mouvement dû au roulement"), the landings around
//! those targets that put the contact farthest against the way it was rolling across the
//! fingertip come first, so that the transfers that follow roll it across the whole
//! hemisphere before it reaches the rim.

use rand_chacha::ChaCha8Rng;

use crate::config::Configuration;
use crate::contact::rolling;
use crate::geometry::SurfacePoint;
use crate::manipulation::local::local_planner::LocalPlanner;
use crate::manipulation::solution::Segment;
use crate::math::{Real, Vector3};
use crate::path::{Scratch, World};
use crate::scene::RollingLanding;

/// Regrasps `finger` of `station` onto the first of `targets` (best first) where it lands on a
/// grasp whose every sub-grasp is stable, so that any finger may lift next. With rolling
/// contacts and the against-rolling policy, when `rolled` (the transfer that brought the
/// finger to `station`) shows which way its contact was rolling, first onto the best few of
/// the landings around the targets against that direction.
pub fn regrasp_onto_targets(
    local: &LocalPlanner,
    scratch: &mut Scratch,
    station: &Configuration,
    finger: usize,
    targets: &[SurfacePoint],
    rolled: Option<&[Configuration]>,
    rng: &mut ChaCha8Rng,
) -> Option<Segment> {
    let world = local.world;
    if world.rolling_landing == Some(RollingLanding::AgainstRolling) {
        if let Some(direction) = rolled.and_then(|t| rolling_direction(world, finger, t)) {
            let landings = landings_against_rolling(world, station, finger, &direction, targets);
            if let Some(segment) = landings
                .iter()
                .take(AGAINST_ROLLING_TRIES)
                .find_map(|t| local.regrasp_onto_stable(scratch, station, finger, t, rng))
            {
                return Some(segment);
            }
        }
    }
    targets.iter().find_map(|t| local.regrasp_onto_stable(scratch, station, finger, t, rng))
}

/// Landing contacts tried, best first, when a finger gait re-lands a finger against the
/// rolling ([`landings_against_rolling`]) before the GS_n path's own contacts.
const AGAINST_ROLLING_TRIES: usize = 4;
/// How far from each of the gait's targets (along the object surface, m) the candidate
/// landings lie, in [`LANDING_DIRECTIONS`] directions.
pub const LANDING_SHIFTS: [Real; 2] = [3e-3, 6e-3];
/// Directions around each target in which candidates are placed.
pub const LANDING_DIRECTIONS: usize = 8;
/// Samples back from a transfer's end over which the rolling direction is measured.
const ROLLING_DIRECTION_SAMPLES: usize = 20;

/// The direction (unit, in the last link's frame) in which finger `f`'s contact was rolling
/// across its fingertip at the end of `transfer` (its samples); `None` when the contact
/// barely moved on the fingertip or the finger was not holding.
#[must_use]
pub fn rolling_direction(world: &World, f: usize, transfer: &[Configuration]) -> Option<Vector3> {
    let end = transfer.last()?;
    let before = &transfer[transfer.len().saturating_sub(ROLLING_DIRECTION_SAMPLES + 1)];
    let (cb, ce) = (before.contacts[f].as_ref()?, end.contacts[f].as_ref()?);
    let moved = world.fingertip_point(f, &end.object_pose, ce, &end.joints)
        - world.fingertip_point(f, &before.object_pose, cb, &before.joints);
    (moved.norm() > 1e-6).then(|| moved.normalize())
}

/// Where to re-land finger `f` of `station` so that its contact lands on the fingertip as
/// far as possible against `direction`, the way it was rolling (thesis 5.3: "chaque
/// repositionnement de doigt doit donc se faire de sorte que la nouvelle position du contact
/// soit le plus loin possible dans la direction opposée à celle du mouvement dû au
/// roulement"), so that the transfers that follow roll it across the whole hemisphere
/// before it reaches the rim. Candidates: each of `targets` and the surface points around
/// it ([`LANDING_SHIFTS`]); kept when the finger reaches them with the contact on its
/// hemisphere; best first (deterministic order for equal scores).
#[must_use]
pub fn landings_against_rolling(
    world: &World,
    station: &Configuration,
    f: usize,
    direction: &Vector3,
    targets: &[SurfacePoint],
) -> Vec<SurfacePoint> {
    let finger = &world.hand.fingers[f];
    let mut scored: Vec<(Real, SurfacePoint)> = Vec::new();
    for t in targets {
        let (t1, t2) = crate::math::orthonormal_basis(&t.normal);
        let mut candidates = vec![*t];
        for &shift in &LANDING_SHIFTS {
            for k in 0..LANDING_DIRECTIONS {
                let a = std::f64::consts::TAU * k as Real / LANDING_DIRECTIONS as Real;
                candidates.push(world.surface.project(&(t.point + (t1 * a.cos() + t2 * a.sin()) * shift)));
            }
        }
        for c in candidates {
            let mut joints = station.joints.clone();
            if !world.place_finger(&station.object_pose, f, &c, &mut joints) {
                continue;
            }
            let on_tip = world.fingertip_point(f, &station.object_pose, &c, &joints);
            if !rolling::on_hemisphere(finger, &on_tip) {
                continue;
            }
            let upstream = -((on_tip - finger.tip) / finger.tip_radius).dot(direction);
            scored.push((upstream, c));
        }
    }
    scored.sort_by(|x, y| y.0.total_cmp(&x.0));
    scored.into_iter().map(|(_, c)| c).collect()
}
