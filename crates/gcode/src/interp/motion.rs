//! Motion: end-point computation (absolute, incremental, G53), G0/G1
//! straight moves and G2/G3 arcs (IJK and R forms, P turns, helices, any
//! plane, G90.1/G91.1 centres) with LinuxCNC's radius-mismatch tolerances.

use super::Core;
use crate::block::Block;
use crate::canon::{FeedMode, Op, Plane, Units};
use crate::error::{ErrorKind, Result};

/// Arc end and centre radii may differ by this much (program units)…
pub(crate) fn spiral_abs_tolerance(units: Units) -> f64 {
    match units {
        Units::Inch => 2.0 * 0.001 * std::f64::consts::SQRT_2,
        Units::Mm => 2.0 * 0.01 * std::f64::consts::SQRT_2,
    }
}
/// …or, when larger than that, by this fraction (but never by 100× the absolute).
const SPIRAL_RELATIVE_TOLERANCE: f64 = 0.001;
/// Smallest radius of an arc (LinuxCNC `RADIUS_TOLERANCE_*`).
fn radius_tolerance(units: Units) -> f64 {
    match units {
        Units::Inch => 0.00005,
        Units::Mm => 0.00005 * 25.4,
    }
}
/// Chord/radius slack for R-format arcs (`TOLERANCE_INCH`/`_MM`).
fn r_tolerance(units: Units) -> f64 {
    match units {
        Units::Inch => 0.0002,
        Units::Mm => 0.002,
    }
}

/// Indices of (first, second, axis) coordinates of a plane, as in `ARC_FEED`.
pub(crate) fn plane_axes(plane: Plane) -> (usize, usize, usize) {
    match plane {
        Plane::XY => (0, 1, 2),
        Plane::XZ => (2, 0, 1),
        Plane::YZ => (1, 2, 0),
    }
}

impl Core {
    /// End point of a move in program coordinates (LinuxCNC `find_ends`).
    pub(crate) fn find_ends(&self, block: &Block) -> [f64; 6] {
        let st = &self.st;
        let mut end = st.pos;
        if block.g(0) == Some(530) {
            // G53: the words are machine coordinates of the controlled point;
            // axes not given keep their machine position.
            let mut m = self.controlled(&st.pos);
            for (i, c) in b"xyzabc".iter().enumerate() {
                if let Some(v) = block.word(*c) {
                    m[i] = v;
                }
            }
            return self.program_of_controlled(&m);
        }
        for (i, c) in b"xyzabc".iter().enumerate() {
            if let Some(v) = block.word(*c) {
                end[i] = if st.absolute { v } else { st.pos[i] + v };
            }
        }
        end
    }

    /// G0/G1 with compensation moving the tool: its end and G93 rate start
    /// from the programmed point once the entry move is made. Out of line,
    /// so a plain move tests one flag.
    #[cold]
    #[inline(never)]
    fn straight_with_comp(&mut self, m: u16, block: &Block) -> Result<()> {
        let end = self.comp_find_ends(block);
        if m == 10 && self.st.feed_mode == FeedMode::InverseTime {
            let mut cur = self.st.pos;
            if !self.st.comp_first {
                cur[..3].copy_from_slice(&self.st.programmed);
            }
            self.inverse_time_straight(block, &cur, &end);
        }
        self.straight_comp(m, block, end)
    }

    /// G93: F is 1/minutes for this move; the rate is length × F (XYZ
    /// length, or ABC when only rotaries move), as LinuxCNC.
    fn inverse_time_straight(&mut self, block: &Block, cur: &[f64; 6], end: &[f64; 6]) {
        let d =
            |r: std::ops::Range<usize>| r.map(|i| (end[i] - cur[i]).powi(2)).sum::<f64>().sqrt();
        let length = if d(0..3) > 0.0 { d(0..3) } else { d(3..6) };
        let rate = (length * block.word(b'f').unwrap_or(0.0)).max(0.1);
        self.emit(Op::SetFeedRate(rate * self.mm()));
    }

    /// `find_ends` for a move made while compensation moves the tool.
    pub(crate) fn comp_find_ends(&self, block: &Block) -> [f64; 6] {
        if self.st.comp_first || block.g(0) == Some(530) {
            self.find_ends(block)
        } else {
            self.find_ends_comp(block)
        }
    }

    /// `find_ends` with compensation moving the tool: unnamed and
    /// incremental axes start from the programmed point, not the tool's
    /// (LinuxCNC `find_ends`). Out of line: the plain path stays as short.
    fn find_ends_comp(&self, block: &Block) -> [f64; 6] {
        let st = &self.st;
        let mut base = st.pos;
        base[..3].copy_from_slice(&st.programmed);
        let mut end = base;
        for (i, c) in b"xyzabc".iter().enumerate() {
            if let Some(v) = block.word(*c) {
                end[i] = if st.absolute { v } else { base[i] + v };
            }
        }
        end
    }

    pub(crate) fn convert_motion(&mut self, m: u16, block: &Block) -> Result<()> {
        match m {
            0 | 10 => self.straight(m, block)?,
            20 | 30 => self.arc(m, block)?,
            800 => self.emit(Op::Comment("interpreter: motion mode set to none".into())),
            730 | 810..=890 => self.cycle(m, block)?,
            330 | 331 => {
                return Err(self.err(ErrorKind::Unsupported(
                    "G33/G33.1 spindle-synchronised motion".into(),
                )));
            }
            382..=385 => return Err(self.err(ErrorKind::Unsupported("G38 probing".into()))),
            760 => return Err(self.err(ErrorKind::Unsupported("G76 threading cycle".into()))),
            50..=53 => return Err(self.err(ErrorKind::Unsupported("G5 splines and NURBS".into()))),
            700..=721 => {
                return Err(self.err(ErrorKind::Unsupported("G70-G72 lathe cycles".into())));
            }
            740 => return Err(self.err(ErrorKind::Unsupported("G74 tapping cycle".into()))),
            _ => return Err(self.err(ErrorKind::UnknownGCode)),
        }
        if m != 730 && !(810..=890).contains(&m) {
            self.st.motion = Some(m);
            self.st.cycle.initial = None;
        }
        Ok(())
    }

    fn check_feed(&self, block: &Block, arc: bool) -> Result<()> {
        match self.st.feed_mode {
            FeedMode::UnitsPerMinute | FeedMode::UnitsPerRev if self.st.feed_rate == 0.0 => {
                Err(self.err(ErrorKind::Semantic(if arc {
                    "Cannot make arc with zero feed rate"
                } else {
                    "Cannot do G1 with zero feed rate"
                })))
            }
            FeedMode::InverseTime if !block.has(b'f') => {
                Err(self.err(ErrorKind::Semantic(if arc {
                    "F word missing with inverse time arc move"
                } else {
                    "F word missing with inverse time G1 move"
                })))
            }
            _ => Ok(()),
        }
    }

    fn straight(&mut self, m: u16, block: &Block) -> Result<()> {
        self.st.arc_not_allowed = false;
        if m == 10 {
            self.check_feed(block, false)?;
        }
        if self.st.comp_moves_tool {
            return self.straight_with_comp(m, block);
        }
        let end = self.find_ends(block);
        if m == 10 && self.st.feed_mode == FeedMode::InverseTime {
            let cur = self.st.pos;
            self.inverse_time_straight(block, &cur, &end);
        }
        let pose = self.machine(&end);
        let op = if m == 0 {
            Op::StraightTraverse(pose)
        } else {
            Op::StraightFeed(pose)
        };
        self.emit_move(op, &end, [0.0; 2]);
        self.st.pos = end;
        Ok(())
    }

    fn arc(&mut self, m: u16, block: &Block) -> Result<()> {
        if self.st.arc_not_allowed {
            return Err(self.err(ErrorKind::Semantic(
                "The move just after exiting cutter compensation mode must be straight, not an arc",
            )));
        }
        let ijk = block.has(b'i') || block.has(b'j') || block.has(b'k');
        if !block.has(b'r') && !ijk {
            return Err(self.err(ErrorKind::Semantic("R i j k words all missing for arc")));
        }
        if block.has(b'r') && ijk {
            return Err(self.err(ErrorKind::MixedRadiusIjk));
        }
        self.check_feed(block, true)?;
        let plane = self.st.plane;
        let (a1, a2, _) = plane_axes(plane);
        if ijk {
            let (bad, name) = match plane {
                Plane::XY => (b'k', "K word given for arc in XY plane"),
                Plane::YZ => (b'i', "I word given for arc in YZ plane"),
                Plane::XZ => (b'j', "J word given for arc in XZ plane"),
            };
            if block.has(bad) {
                return Err(self.err(ErrorKind::Semantic(name)));
            }
        }
        let in_plane = |i: usize| match i {
            0 => block.has(b'x'),
            1 => block.has(b'y'),
            _ => block.has(b'z'),
        };
        if !in_plane(a1) && !in_plane(a2) && block.has(b'r') {
            let msg = match plane {
                Plane::XY => "X and Y words missing for arc in XY plane",
                Plane::XZ => "X and Z words missing for arc in XZ plane",
                Plane::YZ => "Y and Z words missing for arc in YZ plane",
            };
            return Err(self.err(ErrorKind::Semantic(msg)));
        }
        let turns = match block.word(b'p') {
            None => 1,
            Some(p) if (p - p.round()).abs() > 1e-9 => {
                return Err(self.err(ErrorKind::Semantic("P value not an integer with G2 or G3")));
            }
            Some(p) if p < 1.0 => {
                return Err(self.err(ErrorKind::Semantic("P value should be greater than zero")));
            }
            Some(p) => p.round() as i32,
        };
        let end = if self.st.comp_moves_tool {
            self.comp_find_ends(block)
        } else {
            self.find_ends(block)
        };
        let cw = m == 20;
        if plane != Plane::YZ && self.comp_active().is_some() {
            return self.arc_comp(cw, block, end, turns);
        }
        let cur = self.st.pos;
        let (c1, c2) = self.arc_centre(block, cw, &cur, &end)?;
        let rotation = if cw { -turns } else { turns };
        self.inverse_time_arc(block, &cur, (c1, c2), &end, turns, cw);
        self.emit_arc(plane, &end, c1, c2, rotation);
        self.st.pos = end;
        Ok(())
    }

    /// Centre of the arc of `block` from `cur` to `end` in the active plane,
    /// with LinuxCNC's radius checks (`arc_data_ijk`, `arc_data_r`).
    pub(crate) fn arc_centre(
        &self,
        block: &Block,
        cw: bool,
        cur: &[f64; 6],
        end: &[f64; 6],
    ) -> Result<(f64, f64)> {
        let ijk = block.has(b'i') || block.has(b'j') || block.has(b'k');
        let (a1, a2, _) = plane_axes(self.st.plane);
        let offsets = [b'i', b'j', b'k'];
        let (c1, c2) = if ijk {
            let o1 = block.word(offsets[a1]);
            let o2 = block.word(offsets[a2]);
            if self.st.ijk_absolute {
                let letter = |i: usize| (offsets[i] as char).to_ascii_uppercase();
                let v1 =
                    o1.ok_or_else(|| self.err(ErrorKind::AbsoluteCentreMissing(letter(a1))))?;
                let v2 =
                    o2.ok_or_else(|| self.err(ErrorKind::AbsoluteCentreMissing(letter(a2))))?;
                (v1, v2)
            } else {
                (cur[a1] + o1.unwrap_or(0.0), cur[a2] + o2.unwrap_or(0.0))
            }
        } else {
            self.arc_centre_r(block.word(b'r').unwrap_or(0.0), cw, cur, end, a1, a2)?
        };
        let r1 = (c1 - cur[a1]).hypot(c2 - cur[a2]);
        let r2 = (c1 - end[a1]).hypot(c2 - end[a2]);
        let names = |i: usize| (b"XYZ"[i]) as char;
        let (n1, n2) = (names(a1), names(a2));
        let report = |errors: bool| crate::error::ArcReport {
            axes: (n1, n2),
            start: (cur[a1], cur[a2]),
            centre: (c1, c2),
            end: (end[a1], end[a2]),
            r1,
            r2,
            errors,
        };
        if r1 < radius_tolerance(self.st.units) || r2 < radius_tolerance(self.st.units) {
            return Err(self.err(ErrorKind::ZeroRadiusArc(report(false))));
        }
        let abs_err = (r1 - r2).abs();
        let rel_err = abs_err / r1.max(r2);
        let tol = spiral_abs_tolerance(self.st.units);
        if abs_err > tol * 100.0 || (rel_err > SPIRAL_RELATIVE_TOLERANCE && abs_err > tol) {
            return Err(self.err(ErrorKind::ArcRadiusMismatch(report(true))));
        }
        Ok((c1, c2))
    }

    /// G93: the rate of an arc is its helix length × F (LinuxCNC
    /// `inverse_time_rate_arc`), from the programmed geometry.
    pub(crate) fn inverse_time_arc(
        &mut self,
        block: &Block,
        cur: &[f64; 6],
        (c1, c2): (f64, f64),
        end: &[f64; 6],
        turns: i32,
        cw: bool,
    ) {
        if self.st.feed_mode != FeedMode::InverseTime {
            return;
        }
        let (a1, a2, ax) = plane_axes(self.st.plane);
        let r1 = (c1 - cur[a1]).hypot(c2 - cur[a2]);
        let a0 = (cur[a2] - c2).atan2(cur[a1] - c1);
        let a1e = (end[a2] - c2).atan2(end[a1] - c1);
        let mut sweep = a1e - a0;
        let tau = std::f64::consts::TAU;
        if cw {
            if sweep >= 0.0 {
                sweep -= tau;
            }
            sweep -= tau * f64::from(turns - 1);
        } else {
            if sweep <= 0.0 {
                sweep += tau;
            }
            sweep += tau * f64::from(turns - 1);
        }
        let planar = sweep.abs() * r1;
        let length = planar.hypot(end[ax] - cur[ax]);
        let rate = (length * block.word(b'f').unwrap_or(0.0)).max(0.1);
        self.emit(Op::SetFeedRate(rate * self.mm()));
    }

    /// Emits an ARC_FEED ending at `end` (program coordinates) about (c1, c2) in `plane`.
    pub(crate) fn emit_arc(
        &mut self,
        plane: Plane,
        end: &[f64; 6],
        c1: f64,
        c2: f64,
        rotation: i32,
    ) {
        let at = super::comp::Stamp::new(self.span, self.n, self.n_digits);
        self.emit_arc_at(plane, end, c1, c2, rotation, at);
    }

    /// [`Core::emit_arc`] stamped with the block that made the arc.
    pub(crate) fn emit_arc_at(
        &mut self,
        plane: Plane,
        end: &[f64; 6],
        c1: f64,
        c2: f64,
        rotation: i32,
        at: super::comp::Stamp,
    ) {
        let (a1, a2, a3) = plane_axes(plane);
        let mut cp = *end;
        cp[a1] = c1;
        cp[a2] = c2;
        let centre = self.machine(&cp);
        let mut normal = [0.0; 3];
        normal[a3] = 1.0;
        if self.st.rotation != 0.0 {
            let (s, c) = self.st.rotation.to_radians().sin_cos();
            normal = [
                normal[0] * c - normal[1] * s,
                normal[0] * s + normal[1] * c,
                normal[2],
            ];
        }
        let pose = self.machine(end);
        let op = Op::ArcFeed {
            end: pose,
            centre: [centre.0[0], centre.0[1], centre.0[2]],
            normal,
            plane,
            rotation,
        };
        self.emit_move_at(op, end, [c1, c2], at);
    }

    /// Centre of an R-format arc (LinuxCNC `arc_data_r`): negative R takes the long way.
    fn arc_centre_r(
        &self,
        radius: f64,
        cw: bool,
        cur: &[f64; 6],
        end: &[f64; 6],
        a1: usize,
        a2: usize,
    ) -> Result<(f64, f64)> {
        if cur[a1] == end[a1] && cur[a2] == end[a2] {
            return Err(self.err(ErrorKind::Semantic(
                "Current point same as end point of arc",
            )));
        }
        let abs_r = radius.abs();
        let mid1 = (end[a1] + cur[a1]) / 2.0;
        let mid2 = (end[a2] + cur[a2]) / 2.0;
        let mut half = (mid1 - end[a1]).hypot(mid2 - end[a2]);
        if half - abs_r > r_tolerance(self.st.units) {
            return Err(self.err(ErrorKind::Semantic(
                "Arc radius too small to reach end point",
            )));
        }
        if half / abs_r > 1.0 - 1e-12 {
            half = abs_r; // allow a small error
        }
        let chord = (end[a2] - cur[a2]).atan2(end[a1] - cur[a1]);
        let theta = if (cw && radius > 0.0) || (!cw && radius < 0.0) {
            chord - std::f64::consts::FRAC_PI_2
        } else {
            chord + std::f64::consts::FRAC_PI_2
        };
        let turn2 = (half / abs_r).asin();
        let offset = abs_r * turn2.cos();
        Ok((mid1 + offset * theta.cos(), mid2 + offset * theta.sin()))
    }
}

/// C's `%.4g`.
pub(crate) fn fmt_g4(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let exp = v.abs().log10().floor() as i32;
    if !(-5..4).contains(&exp) {
        let s = format!("{v:.3e}");
        // Rust writes `2.857e3`; C writes `2.857e+03` and trims zeros.
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        let e: i32 = e.parse().unwrap_or(0);
        return format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs());
    }
    let decimals = (3 - exp).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn g4_format() {
        assert_eq!(super::fmt_g4(2.857_16), "2.857");
        assert_eq!(super::fmt_g4(0.3), "0.3");
        assert_eq!(super::fmt_g4(3.0), "3");
        assert_eq!(super::fmt_g4(2.606), "2.606");
        assert_eq!(super::fmt_g4(12345.0), "1.234e+04");
    }
}
