//! The planner's input: canonical moves in machine coordinates.
//!
//! Owns [`Move`] (line, arc/helix, dwell), its feed ([`Feed`]) and its corner mode
//! ([`Corner`]). Poses are TCP poses, mm and radians (`kinematics::Pose`); the G-code adapter
//! converts degrees at the edge (architecture invariant 8). Does not know G-code text.

use kinematics::{Pose, Vec3};

/// How fast a move may go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feed {
    /// `G0`: as fast as the limits allow along the straight line.
    Rapid,
    /// `G94`: TCP speed in mm/min (for a move of the angles only: degrees/min, as LinuxCNC).
    PerMinute(f64),
    /// `G93`: the move should take 1/F minutes (a speed cap of length·F/60).
    InverseTime(f64),
}

/// What happens at the end of a move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Corner {
    /// `G61`: stop exactly at the end point.
    ExactStop,
    /// `G64 P… Q…`: blend within `tolerance` mm (`None`: the machine default) and merge runs
    /// of near-collinear lines within `merge` mm (`G64 Q`; 0 disables).
    Blend {
        /// `P`, mm.
        tolerance: Option<f64>,
        /// `Q`, mm.
        merge: f64,
    },
}

/// The geometry of a move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MoveKind {
    /// A straight line of the TCP to `end`, A/B/C interpolated linearly.
    Line {
        /// TCP end pose.
        end: Pose,
    },
    /// An arc or helix counter-clockwise about `normal` (unit), around `centre` (its
    /// component along `normal` is ignored), making `turns − 1` extra full turns; the
    /// displacement along `normal` is spread evenly (helix). A/B/C interpolated linearly.
    Arc {
        /// TCP end pose.
        end: Pose,
        /// Centre (mm).
        centre: Vec3,
        /// Rotation axis; a clockwise arc (G2 in XY) has normal −Z.
        normal: Vec3,
        /// ≥ 1.
        turns: u32,
    },
    /// Stand still for `seconds`.
    Dwell {
        /// Seconds ≥ 0.
        seconds: f64,
    },
}

/// One canonical move with its feed, corner mode and source line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// Geometry.
    pub kind: MoveKind,
    /// Feed.
    pub feed: Feed,
    /// Corner mode at the end of this move.
    pub corner: Corner,
    /// 1-based source line (for errors and reports).
    pub line: u32,
}

impl Move {
    /// A `G1` line in `G64` with the machine tolerance.
    pub fn line(end: Pose, feed_mm_min: f64, line: u32) -> Move {
        Move {
            kind: MoveKind::Line { end },
            feed: Feed::PerMinute(feed_mm_min),
            corner: Corner::Blend {
                tolerance: None,
                merge: 0.0,
            },
            line,
        }
    }

    /// A `G0` rapid (exact stop at both ends).
    pub fn rapid(end: Pose, line: u32) -> Move {
        Move {
            kind: MoveKind::Line { end },
            feed: Feed::Rapid,
            corner: Corner::ExactStop,
            line,
        }
    }

    /// The same move with another corner mode.
    pub fn with_corner(mut self, corner: Corner) -> Move {
        self.corner = corner;
        self
    }
}
