//! Time stamps for a planned path under the hand's joint speed and acceleration limits
//! ([`crate::kinematics::JointDynamics`]). The thesis plans geometric paths (2.2); a robot
//! needs a timing, and the plan's execution time is a measure of its quality.
//!
//! The model. Between consecutive waypoints the joints move along the straight joint-space
//! step. The path is parameterised by `s`, the time the step would take at full speed, so
//! that a step's length is `max_j |dq_j| / v_j` (s) and its joints move at `ds/dt` times their
//! limits at most: `ds/dt <= 1` keeps every joint within its speed limit. Within a step the
//! path acceleration `d2s/dt2` is bounded so that no joint exceeds its acceleration limit
//! (a trapezoidal profile of `s`: accelerate, cruise, decelerate). At a waypoint where the
//! step direction turns, the path speed is capped so that the joints' change of velocity
//! over the two half steps around it stays within their acceleration limits, estimated with
//! the half steps at that speed. The hand comes to rest at the first and last waypoint of
//! every segment (a contact is made or broken there) and around any waypoint repeated
//! unchanged, which takes [`REPEATED_WAYPOINT_INTERVAL`]. The object moves with the fingers
//! that hold it, so its speed follows.
//!
//! Two passes over the waypoints (the speed each waypoint can be reached with from the
//! previous rest, then the speed each can stop from by the next) give the fastest profile
//! of this model; each step's duration is then the time-optimal trapezoid between its end
//! speeds. A checker sees the steps' average velocities only, so the finite-difference
//! acceleration at each waypoint (the change of its two steps' velocities over the mean of
//! their durations) is then computed, and wherever it exceeds a limit by more than 0.1% the
//! waypoint and its neighbours are capped lower and the profile made again (up to 40 rounds).
//! Every step's speed (its joint change over its duration) is within the limits exactly,
//! which `dex verify` checks (rule 8 with time stamps).

use super::solution::Segment;
use crate::math::Real;
use crate::path::World;

/// Duration given to a step in which no joint moves (s): time stamps strictly increase.
pub const REPEATED_WAYPOINT_INTERVAL: Real = 1e-3;

/// Time stamps (s from the first waypoint) of every waypoint of `segments`, in order
/// (segment after segment, each segment's configurations first to last), under the
/// limits of `world.hand.dynamics`.
#[must_use]
pub fn time_stamps(world: &World, segments: &[Segment]) -> Vec<Real> {
    let joints: Vec<&[Real]> =
        segments.iter().flat_map(|s| s.configurations.iter().map(|c| c.joints.as_slice())).collect();
    let mut rest = Vec::with_capacity(joints.len());
    for s in segments {
        let n = s.configurations.len();
        rest.extend((0..n).map(|i| i == 0 || i + 1 == n));
    }
    let d = world.hand.dynamics;
    let dof = joints.first().map_or(0, |q| q.len());
    time_stamps_of(&joints, &rest, &vec![d.velocity_limit; dof], &vec![d.acceleration_limit; dof])
}

/// The time stamps of a joint-space polyline `joints` (one flat joint vector per waypoint),
/// at rest at the waypoints `rest` marks, under per-joint speed limits `v` (rad/s) and
/// acceleration limits `a` (rad/s^2), all > 0.
#[must_use]
pub fn time_stamps_of(joints: &[&[Real]], rest: &[bool], v: &[Real], a: &[Real]) -> Vec<Real> {
    let n = joints.len();
    if n == 0 {
        return Vec::new();
    }
    // Step i joins waypoints i and i + 1: its length in s, its direction scaled so that its
    // largest component is 1 (joint j moves at v_j * dir_j * ds/dt), its path acceleration
    // bound.
    let steps = n - 1;
    let mut length = vec![0.0; steps];
    let mut dir: Vec<Vec<Real>> = Vec::with_capacity(steps);
    let mut accel = vec![Real::INFINITY; steps];
    for i in 0..steps {
        let dq: Vec<Real> = joints[i + 1].iter().zip(joints[i]).map(|(b, a)| b - a).collect();
        let sigma = dq.iter().zip(v).map(|(d, v)| d.abs() / v).fold(0.0, Real::max);
        length[i] = sigma;
        let unit: Vec<Real> =
            if sigma > 0.0 { dq.iter().zip(v).map(|(d, v)| d / (v * sigma)).collect() } else { vec![0.0; dq.len()] };
        for ((u, v), a) in unit.iter().zip(v).zip(a) {
            if *u != 0.0 {
                accel[i] = accel[i].min(a / (v * u.abs()));
            }
        }
        dir.push(unit);
    }
    // The speed cap of every waypoint (ds/dt).
    let mut cap = vec![1.0; n];
    for k in 0..n {
        let still_before = k > 0 && length[k - 1] == 0.0;
        let still_after = k < steps && length[k] == 0.0;
        if rest[k] || k == 0 || k == steps || still_before || still_after {
            cap[k] = 0.0;
            continue;
        }
        // Joint j's velocity jumps by v_j |dir change| * speed over about (l_before + l_after)
        // / (2 speed) seconds.
        let span = 0.5 * (length[k - 1] + length[k]);
        for j in 0..v.len() {
            let change = v[j] * (dir[k][j] - dir[k - 1][j]).abs();
            if change > 0.0 {
                cap[k] = Real::min(cap[k], (a[j] * span / change).sqrt());
            }
        }
    }
    // The corner caps estimate the time around a waypoint from its own speed; the steps'
    // average speeds decide the finite differences, so where those still exceed an
    // acceleration limit, the waypoint and its neighbours are capped lower, and again.
    let mut t = profile(&length, &accel, &cap);
    for _ in 0..REPAIR_ROUNDS {
        let mut worst: Real = 1.0;
        let speed = path_speeds(&length, &accel, &cap);
        let mut lower = cap.clone();
        for k in 1..steps {
            let ratio = acceleration_ratio(joints, &t, k, a);
            if ratio > 1.0 + ACCELERATION_TOLERANCE {
                worst = worst.max(ratio);
                for m in k - 1..=k + 1 {
                    lower[m] = lower[m].min(speed[m] / ratio.sqrt());
                }
            }
        }
        if worst <= 1.0 + ACCELERATION_TOLERANCE {
            break;
        }
        cap = lower;
        t = profile(&length, &accel, &cap);
    }
    t
}

/// Rounds of lowering the caps where the finite-difference accelerations exceed the limits.
const REPAIR_ROUNDS: usize = 40;
/// Relative slack on an acceleration limit before a waypoint is capped lower.
const ACCELERATION_TOLERANCE: Real = 1e-3;

/// The largest ratio, over joints, of the finite-difference acceleration at waypoint `k`
/// (the change of the steps' velocities over the mean of their durations) to its limit.
fn acceleration_ratio(joints: &[&[Real]], t: &[Real], k: usize, a: &[Real]) -> Real {
    let (d0, d1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
    let mut ratio: Real = 0.0;
    for (j, &limit) in a.iter().enumerate() {
        let v0 = (joints[k][j] - joints[k - 1][j]) / d0;
        let v1 = (joints[k + 1][j] - joints[k][j]) / d1;
        ratio = ratio.max((v1 - v0).abs() / (0.5 * (d0 + d1)) / limit);
    }
    ratio
}

/// The fastest path speed at every waypoint: within its cap, reachable from the previous
/// waypoints and able to stop by the next ones.
fn path_speeds(length: &[Real], accel: &[Real], cap: &[Real]) -> Vec<Real> {
    let mut speed = cap.to_vec();
    for i in 0..length.len() {
        if length[i] > 0.0 {
            speed[i + 1] = speed[i + 1].min((speed[i] * speed[i] + 2.0 * accel[i] * length[i]).sqrt());
        }
    }
    for i in (0..length.len()).rev() {
        if length[i] > 0.0 {
            speed[i] = speed[i].min((speed[i + 1] * speed[i + 1] + 2.0 * accel[i] * length[i]).sqrt());
        }
    }
    speed
}

/// The time stamps of the fastest profile within `cap`.
fn profile(length: &[Real], accel: &[Real], cap: &[Real]) -> Vec<Real> {
    let speed = path_speeds(length, accel, cap);
    let mut t = Vec::with_capacity(length.len() + 1);
    t.push(0.0);
    for i in 0..length.len() {
        let dt = if length[i] > 0.0 {
            step_duration(length[i], speed[i], speed[i + 1], accel[i])
        } else {
            REPEATED_WAYPOINT_INTERVAL
        };
        t.push(t[i] + dt);
    }
    t
}

/// The least time to cover `length` from speed `u` to speed `w` with speed at most 1 and
/// acceleration at most `accel` (`|w^2 - u^2| <= 2 accel length`): accelerate to the peak,
/// cruise, decelerate.
fn step_duration(length: Real, u: Real, w: Real, accel: Real) -> Real {
    let peak = Real::min(1.0, (accel * length + 0.5 * (u * u + w * w)).sqrt());
    let ramps = (2.0 * peak * peak - u * u - w * w) / (2.0 * accel);
    let cruise = (length - ramps).max(0.0) / peak;
    // Never faster than the step's full speed, whatever the rounding of the stamps' sums.
    ((peak - u) / accel + (peak - w) / accel + cruise).max(length) * (1.0 + 1e-11)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stamps(q: &[Real], rest: &[bool], v: Real, a: Real) -> Vec<Real> {
        let rows: Vec<[Real; 1]> = q.iter().map(|&x| [x]).collect();
        let joints: Vec<&[Real]> = rows.iter().map(|r| r.as_slice()).collect();
        time_stamps_of(&joints, rest, &[v], &[a])
    }

    #[test]
    fn a_long_straight_move_is_a_trapezoid() {
        // 1 rad in 1000 steps at v = 2, a = 10: 0.2 s ramps (0.2 rad each), 0.6 rad cruise
        // (0.3 s): 0.7 s.
        let q: Vec<Real> = (0..=1000).map(|i| Real::from(i) * 1e-3).collect();
        let mut rest = vec![false; q.len()];
        rest[0] = true;
        rest[1000] = true;
        let t = stamps(&q, &rest, 2.0, 10.0);
        assert!((t[1000] - 0.7).abs() < 1e-3, "{}", t[1000]);
        for i in 1..t.len() {
            let speed = (q[i] - q[i - 1]) / (t[i] - t[i - 1]);
            assert!(speed <= 2.0 * (1.0 + 1e-12), "step {i}: {speed}");
        }
        // At full speed in the middle.
        assert!(((q[500] - q[499]) / (t[500] - t[499]) - 2.0).abs() < 1e-9);
    }

    #[test]
    fn a_short_move_is_a_triangle_and_rest_points_stop() {
        // 0.1 rad, rest to rest, a = 10: 2 sqrt(0.1 / 10) = 0.2 s, whatever v above the peak 1 rad/s.
        let q: Vec<Real> = (0..=100).map(|i| Real::from(i) * 1e-3).collect();
        let mut rest = vec![false; q.len()];
        rest[0] = true;
        rest[100] = true;
        let t = stamps(&q, &rest, 2.0, 10.0);
        assert!((t[100] - 0.2).abs() < 2e-3, "{}", t[100]);
        // Resting halfway makes two triangles of 0.05 rad: 2 * 2 sqrt(0.005) = 0.283 s.
        rest[50] = true;
        let t = stamps(&q, &rest, 2.0, 10.0);
        assert!((t[100] - 4.0 * 0.005_f64.sqrt()).abs() < 2e-3, "{}", t[100]);
    }

    /// The largest finite-difference acceleration of a one-joint profile.
    fn largest_acceleration(q: &[Real], t: &[Real]) -> Real {
        (1..q.len() - 1)
            .map(|k| {
                let v0 = (q[k] - q[k - 1]) / (t[k] - t[k - 1]);
                let v1 = (q[k + 1] - q[k]) / (t[k + 1] - t[k]);
                (v1 - v0).abs() / (0.5 * (t[k + 1] - t[k - 1]))
            })
            .fold(0.0, Real::max)
    }

    #[test]
    fn a_reversal_slows_down_and_repeats_take_the_minimum_interval() {
        let mut q: Vec<Real> = (0..=200).map(|i| Real::from(i) * 1e-3).collect();
        q.extend((0..200).rev().map(|i| Real::from(i) * 1e-3));
        let mut rest = vec![false; q.len()];
        rest[0] = true;
        *rest.last_mut().unwrap() = true;
        let t = stamps(&q, &rest, 2.0, 10.0);
        // The turn at q = 0.2 stops (the direction reverses): two rest-to-rest moves of 0.2 rad.
        let one = 2.0 * (0.2_f64 / 10.0).sqrt();
        assert!((t[t.len() - 1] - 2.0 * one).abs() < 0.02, "{}", t[t.len() - 1]);
        // Around the turn too, the finite differences keep within the acceleration limit.
        let worst = largest_acceleration(&q, &t);
        assert!(worst <= 10.0 * (1.0 + 2e-3), "{worst}");
        let t = stamps(&[0.0, 0.0, 0.01], &[true, false, true], 2.0, 10.0);
        assert_eq!(t[1], REPEATED_WAYPOINT_INTERVAL);
        assert!(t[2] > t[1]);
    }
}
