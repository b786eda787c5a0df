//! Jogging one slider: a single-axis move in joint space, checked pose by pose against the
//! workspace before anything is sent, as protocol segments.
//!
//! Owns the slider-jog profile and its check. Cartesian jogs are not here: they are one-line
//! programs (`G91 G1 X…`) and go through the interpreter, the preflight and the planner like
//! any other move. A slider jog moves the platform along a curve that no G-code describes, so
//! it gets its own profile: the quintic smooth step s(τ) = d·(10τ³ − 15τ⁴ + 6τ⁵), whose speed,
//! acceleration and jerk peak at 1.875·d/T, 5.7735·d/T² and 60·d/T³ (at τ = ½, τ = ½ ± √3/6
//! and τ = 0), so T is the smallest duration that keeps all three within the joint's limits.
//! Every pose along the move is solved by forward kinematics (warm-started from the previous
//! one) and checked against every limit of the machine (travel, carriage distance, cones,
//! singularity margins), and the slider's own soft limit on the MCU.

use kinematics::{Joints, Kinematics, Pose, Violation};
use machine::Machine;
use protocol::{Knot as WireKnot, PerAxis, Segment};

/// Why a jog is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JogError {
    /// Not a slider, a zero or non-finite distance, or a non-positive speed.
    #[error("jog refused: {0}")]
    Input(String),
    /// A pose along the move violates a limit.
    #[error("jog refused: slider {slider} at {q:.3} mm: {violation}")]
    Workspace {
        /// 1-based slider.
        slider: usize,
        /// Where the slider would be (mm).
        q: f64,
        /// What is violated.
        violation: Violation,
    },
    /// The slider would pass its soft limit (the MCU would refuse the segment).
    #[error("jog refused: slider {slider} to {q:.3} mm passes its soft limit {limit:.3} mm")]
    SoftLimit {
        /// 1-based slider.
        slider: usize,
        /// Target (mm).
        q: f64,
        /// The limit (mm).
        limit: f64,
    },
    /// Forward kinematics found no pose (a singular configuration on the way).
    #[error("jog refused: slider {slider} at {q:.3} mm: no platform pose ({reason})")]
    NoPose {
        /// 1-based slider.
        slider: usize,
        /// Where (mm).
        q: f64,
        /// The FK error.
        reason: String,
    },
}

/// Time between knots of a jog (s): fine enough for the MCU's Hermite interpolation to follow
/// the quintic within a fraction of a count.
const KNOT_S: f64 = 0.004;
/// Largest slider step between two checked poses (mm).
const CHECK_MM: f64 = 0.5;

/// The segments that move slider `axis` (0-based) by `distance` mm from the joints `from`
/// (where the machine stands, platform pose `pose`) at up to `speed` mm/s, for an MCU clocked
/// at `tick_hz`; the first segment starts at trajectory time 0 (a job of its own).
pub fn slider_move(
    machine: &Machine,
    from: &Joints,
    pose: &Pose,
    axis: usize,
    distance: f64,
    speed: f64,
    tick_hz: u32,
) -> Result<Vec<Segment>, JogError> {
    if axis >= 6 {
        return Err(JogError::Input(format!("no slider {}", axis + 1)));
    }
    if !distance.is_finite() || distance == 0.0 || distance.abs() > 1.0e4 {
        return Err(JogError::Input(format!("distance {distance} mm")));
    }
    if !(speed.is_finite() && speed > 0.0) {
        return Err(JogError::Input(format!("speed {speed} mm/s")));
    }
    let slider = axis + 1;
    let target = from[axis] + distance;
    let (lo, hi) = machine.kinematics.limits().travel[axis];
    // The MCU's soft limits sit 5 mm inside the travel (hardware::mcu_config).
    let (lo, hi) = (lo + 5.0, hi - 5.0);
    if target < lo || target > hi {
        let limit = if target < lo { lo } else { hi };
        return Err(JogError::SoftLimit {
            slider,
            q: target,
            limit,
        });
    }
    check_path(machine, from, pose, axis, distance)?;

    let j = machine.joint_limits;
    let d = distance.abs();
    let v = speed.min(j.velocity);
    let t = (1.875 * d / v)
        .max((5.773_502_7 * d / j.acceleration).sqrt())
        .max((60.0 * d / j.jerk).cbrt());
    let n = (t / KNOT_S).ceil().max(1.0) as usize;
    let cpm = 1.0 / machine.encoder.resolution;
    let mut segs = Vec::with_capacity(n);
    let mut last_tick = 0u64;
    for k in 1..=n {
        let tau = k as f64 / n as f64;
        let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / t;
        let tick = (tau * t * tick_hz as f64).round() as u64;
        let ends: [WireKnot; 6] = core::array::from_fn(|i| {
            let (q, qd) = if i == axis {
                (from[i] + distance * s, distance * ds)
            } else {
                (from[i], 0.0)
            };
            WireKnot {
                pos: (q * cpm).round() as i32,
                vel: (qd * cpm).round() as i32,
            }
        });
        if tick > last_tick {
            segs.push(Segment {
                start: last_tick as u32,
                duration: (tick - last_tick) as u32,
                flags: if k == n { Segment::END } else { 0 },
                end: PerAxis::from_slice(&ends),
            });
            last_tick = tick;
        }
    }
    Ok(segs)
}

/// Checks every pose along the jog, [`CHECK_MM`] of slider travel apart, ends included.
fn check_path(
    machine: &Machine,
    from: &Joints,
    pose: &Pose,
    axis: usize,
    distance: f64,
) -> Result<(), JogError> {
    let kin: &dyn Kinematics = &machine.kinematics;
    let n = (distance.abs() / CHECK_MM).ceil().max(1.0) as usize;
    let mut guess = *pose;
    for k in 1..=n {
        let mut q = *from;
        q[axis] += distance * k as f64 / n as f64;
        let sol = kin.forward(&q, &guess).map_err(|e| JogError::NoPose {
            slider: axis + 1,
            q: q[axis],
            reason: e.to_string(),
        })?;
        guess = sol.pose;
        let mut first = None;
        kin.check(&sol.pose, &mut |v| {
            first.get_or_insert(v);
        });
        if let Some(violation) = first {
            return Err(JogError::Workspace {
                slider: axis + 1,
                q: q[axis],
                violation,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn home(m: &Machine) -> (Joints, Pose) {
        (m.kinematics.home_joints(), m.kinematics.home_pose())
    }

    #[test]
    fn a_jog_moves_one_slider_smoothly_to_the_target() {
        let m = machine::default_machine();
        let (q, p) = home(&m);
        let segs = slider_move(&m, &q, &p, 2, 10.0, 20.0, 1_000_000).unwrap();
        let cpm = 1.0 / m.encoder.resolution;
        let last = segs.last().unwrap();
        assert_ne!(last.flags & Segment::END, 0);
        let end = last.end.as_slice();
        assert_eq!(end[2].pos, ((q[2] + 10.0) * cpm).round() as i32);
        assert_eq!(end[2].vel, 0);
        for i in [0, 1, 3, 4, 5] {
            assert_eq!(end[i].pos, (q[i] * cpm).round() as i32);
        }
        // Contiguous in time, starting at 0; the peak speed is the requested one or less.
        let mut t = 0u32;
        let mut vmax = 0i32;
        for s in &segs {
            assert_eq!(s.start, t);
            t += s.duration;
            vmax = vmax.max(s.end.as_slice()[2].vel.abs());
        }
        assert!(vmax as f64 <= 20.0 * cpm * 1.0001, "{vmax}");
        assert!(vmax as f64 >= 20.0 * cpm * 0.9, "{vmax}");
    }

    #[test]
    fn jogs_out_of_the_workspace_are_refused_with_the_reason() {
        let m = machine::default_machine();
        let (q, p) = home(&m);
        let e = slider_move(&m, &q, &p, 0, 5000.0, 20.0, 1_000_000).unwrap_err();
        assert!(matches!(e, JogError::SoftLimit { slider: 1, .. }), "{e}");
        // Two carriages on one rail: driving slider 1 into its partner stops before contact.
        let partner = m.kinematics.limits().rails[0];
        let (a, b) = (partner.0.index(), partner.1.index());
        let gap = q[b] - q[a];
        let e = slider_move(&m, &q, &p, a, gap, 20.0, 1_000_000).unwrap_err();
        assert!(
            matches!(
                e,
                JogError::Workspace { .. } | JogError::NoPose { .. } | JogError::SoftLimit { .. }
            ),
            "{e}"
        );
        assert!(e.to_string().starts_with("jog refused: "), "{e}");
        let e = slider_move(&m, &q, &p, 6, 1.0, 20.0, 1_000_000).unwrap_err();
        assert!(matches!(e, JogError::Input(_)));
        let e = slider_move(&m, &q, &p, 1, f64::NAN, 20.0, 1_000_000).unwrap_err();
        assert!(matches!(e, JogError::Input(_)));
    }
}
