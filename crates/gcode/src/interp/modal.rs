//! Non-motion words: comments and messages, F S T, M codes (spindle,
//! coolant, tool change, stops, program end), plane, units, distance modes,
//! path control (G61/G64), tool length offsets (G43/G49), cutter compensation
//! mode words, and the per-block word checks LinuxCNC makes before executing.

use super::Core;
use crate::block::Block;
use crate::canon::{Direction, FeedMode, MotionMode, Op, Plane, Pose, Units};
use crate::error::{ErrorKind, Result};
use crate::params::Params;
use crate::setup::Compat;

/// `(DEBUG,…)` text with parameters substituted. `%d`, `%f` and `%.Nf` set
/// the format of the parameters after them (LinuxCNC 2.10 semantics);
/// otherwise values print as C's `%f` (six decimals).
pub(crate) fn substitute(text: &str, params: &Params) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len() + 16);
    let mut fmt: Option<usize> = None; // decimals; None = 6 ("%lf")
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'%' {
            let rest = &text[i + 1..];
            let spec = if rest.starts_with('d') {
                Some((0, 1))
            } else if rest.starts_with('f') {
                Some((4, 1))
            } else if let Some(r) = rest.strip_prefix('.') {
                let digits = r.bytes().take_while(u8::is_ascii_digit).count();
                if digits > 0 && r[digits..].starts_with('f') {
                    r[..digits].parse().ok().map(|n: usize| (n, digits + 2))
                } else {
                    None
                }
            } else {
                None
            };
            if let Some((decimals, len)) = spec {
                fmt = Some(decimals);
                i += 1 + len;
                if b.get(i) == Some(&b' ') {
                    i += 1;
                }
                continue;
            }
        }
        if c == b'#' {
            if b.get(i + 1) == Some(&b'<') {
                if let Some(end) = text[i + 2..].find('>') {
                    let name: String = text[i + 2..i + 2 + end]
                        .chars()
                        .filter(|c| !c.is_whitespace())
                        .flat_map(char::to_lowercase)
                        .collect();
                    match params.named(&name) {
                        Some(v) => push_value(&mut out, v, fmt),
                        None => out.push_str("######"),
                    }
                    i += 3 + end;
                    continue;
                }
            } else {
                let digits = b[i + 1..].iter().take_while(|c| c.is_ascii_digit()).count();
                if digits > 0 {
                    let n: usize = text[i + 1..i + 1 + digits].parse().unwrap_or(usize::MAX);
                    match params.get(n) {
                        Some(v) if n > 0 => push_value(&mut out, v, fmt),
                        _ => out.push_str("######"),
                    }
                    i += 1 + digits;
                    continue;
                }
            }
        }
        // Copy one UTF-8 character.
        let ch_len = text[i..].chars().next().map_or(1, char::len_utf8);
        out.push_str(&text[i..i + ch_len]);
        i += ch_len;
    }
    out
}

fn push_value(out: &mut String, v: f64, fmt: Option<usize>) {
    use std::fmt::Write;
    let d = fmt.unwrap_or(6);
    let _ = write!(out, "{v:.d$}");
}

/// Checks LinuxCNC makes on a whole block before executing it (`check_items`,
/// `check_other_codes`): words that no code in the block uses.
pub(crate) fn check_block(core: &Core, block: &Block) -> Result<()> {
    check_supported(core, block)?;
    if block.g(0) == Some(530) {
        let m = block.g(1).or(if block.has_axis() {
            core.st.motion
        } else {
            None
        });
        if !matches!(m, Some(0) | Some(10)) {
            return Err(core.err(ErrorKind::Semantic("Must use g0 or g1 with g53")));
        }
    }

    let motion = block.g(1).or(if block.has_axis() {
        core.st.motion
    } else {
        None
    });
    let g0 = block.g(0);
    let is_arc = matches!(motion, Some(20) | Some(30));
    let is_cycle = matches!(motion, Some(730) | Some(810..=890));
    let err = |k: ErrorKind| Err(core.err(k));
    if block.has(b'r') && !(is_arc || is_cycle || g0 == Some(100)) {
        return err(ErrorKind::Semantic("R word with no g code that uses it"));
    }
    if (block.has(b'i') || block.has(b'j') || block.has(b'k'))
        && !(is_arc || motion == Some(870) || g0 == Some(100))
    {
        let c = if block.has(b'i') {
            'I'
        } else if block.has(b'j') {
            'J'
        } else {
            'K'
        };
        return err(ErrorKind::IjkUnused(c));
    }
    // G41.1/G42.1 take L (a lathe tool's orientation).
    if block.has(b'l') && !(is_cycle || g0 == Some(100) || matches!(block.g(7), Some(411 | 421))) {
        return err(ErrorKind::Semantic(
            "L word with no canned cycle or G10 to use it",
        ));
    }
    if block.has(b'h') && !matches!(block.g(8), Some(430) | Some(432)) {
        return err(ErrorKind::Semantic("H word with no G43 to use it"));
    }
    if block.has(b'd') && !matches!(block.g(7), Some(410..=421)) {
        return err(ErrorKind::Semantic("D word with no G41 or G42 to use it"));
    }
    if block.has(b'q')
        && !matches!(motion, Some(730) | Some(830))
        && block.g(13) != Some(640)
        && g0 != Some(100)
    {
        return err(ErrorKind::Semantic(
            "Q word with no G83, G73, G64 or M66 to use it",
        ));
    }
    if block.has(b'p')
        && !(is_arc
            || matches!(motion, Some(820) | Some(860) | Some(880) | Some(890))
            || matches!(g0, Some(40) | Some(100))
            || block.g(13) == Some(640))
    {
        return err(ErrorKind::Semantic(
            "P word with no G4 G10 G64 G5.2 G82 G86 G88 G89 G76 M66 M110 to use it",
        ));
    }
    if block.has(b'e') {
        return err(ErrorKind::Unsupported(
            "E word (only G76 threading uses it)".into(),
        ));
    }
    for c in [b'u', b'v', b'w'] {
        if block.has(c) {
            return err(ErrorKind::Unsupported(format!(
                "{} axis (a Hexaglide has X Y Z A B C only)",
                (c as char).to_ascii_uppercase()
            )));
        }
    }
    if is_cycle && (block.has(b'a') || block.has(b'b') || block.has(b'c')) {
        let c = if block.has(b'a') {
            'a'
        } else if block.has(b'b') {
            'b'
        } else {
            'c'
        };
        return err(ErrorKind::RotaryInCycle(c));
    }
    Ok(())
}

/// Codes LinuxCNC has and this crate rejects by design, found before any
/// word check so the diagnostic names the real reason.
fn check_supported(core: &Core, block: &Block) -> Result<()> {
    let unsupported = |what: &str| Err(core.err(ErrorKind::Unsupported(what.to_owned())));
    let motion = block.g(1).or(if block.has_axis() {
        core.st.motion
    } else {
        None
    });
    match motion {
        Some(330 | 331) => return unsupported("G33/G33.1 spindle-synchronised motion"),
        Some(382..=385) if block.g(1).is_some() => {
            if !block.has_axis() {
                return Err(core.err(ErrorKind::Semantic("All axes missing with motion code")));
            }
            return unsupported("G38 probing");
        }
        Some(760) => return unsupported("G76 threading cycle"),
        Some(50..=53) => return unsupported("G5 splines and NURBS"),
        Some(700..=721) => return unsupported("G70-G72 lathe cycles"),
        Some(740) => return unsupported("G74 tapping cycle"),
        _ => {}
    }
    if let Some(m) = block.m(4)
        && (m == 98 || m == 99)
    {
        return unsupported(&format!("M{m} (Fanuc-style subprograms)"));
    }
    for (group, what) in [
        (5, "digital/analog I/O and modal state save"),
        (9, "override control"),
        (10, "user-defined M code"),
    ] {
        if let Some(m) = block.m(group) {
            return unsupported(&format!("M{m} ({what})"));
        }
    }
    match (block.m(6), block.m(7)) {
        (Some(61), _) => return unsupported("M61 (set current tool)"),
        (_, Some(19)) => return unsupported("M19 (spindle orientation)"),
        _ => {}
    }
    if block.g(13) == Some(640) && block.has(b'r') {
        return unsupported("G64 R (trajectory planner mode)");
    }
    if matches!(block.g(15), Some(70 | 80)) {
        return unsupported("G7/G8 lathe diameter/radius mode");
    }
    Ok(())
}

/// The motion a block performs (LinuxCNC `enhance_block`), with its errors.
pub(crate) fn motion_to_be(core: &Core, block: &Block) -> Result<Option<u16>> {
    let axis = block.has_axis();
    // Axis words of these codes are their arguments, not a motion.
    let covets = matches!(
        block.g(0),
        Some(100) | Some(280) | Some(300) | Some(520) | Some(920)
    ) || block.g(8) == Some(431);
    if let Some(m) = block.g(1) {
        if m == 800 {
            if axis && !covets {
                return Err(core.err(ErrorKind::Semantic("Cannot use axis values with G80")));
            }
        } else {
            if covets {
                return Err(core.err(ErrorKind::Semantic(
                    "Cannot use two G codes that both use axis values",
                )));
            }
            if !axis && matches!(m, 330 | 331 | 382..=385 | 760) {
                return Err(core.err(ErrorKind::Semantic("All axes missing with motion code")));
            }
        }
        return Ok(Some(m));
    }
    if covets {
        if !axis && block.g(0) == Some(920) {
            return Err(core.err(ErrorKind::Semantic("All axes missing with G92")));
        }
        return Ok(None);
    }
    if axis {
        return match core.st.motion {
            None | Some(800) => Err(core.err(ErrorKind::Semantic(
                "Cannot use axis values without a g code that uses them",
            ))),
            m => Ok(m),
        };
    }
    Ok(None)
}

impl Core {
    /// `(MSG,…)`, `(DEBUG,…)` or a plain comment (LinuxCNC `convert_comment`).
    pub(crate) fn comment(&mut self, text: &str) {
        if text.starts_with('\0') {
            // `;` comments are not canonical comments in LinuxCNC.
            return;
        }
        let head: String = text
            .trim_start()
            .chars()
            .take(10)
            .flat_map(char::to_lowercase)
            .collect();
        let body_after = |n: usize| text.trim_start()[n..].to_owned();
        if head.starts_with("msg,") {
            self.emit(Op::Message(body_after(4)));
        } else if head.starts_with("debug,") {
            let msg = substitute(&body_after(6), &self.params);
            self.emit(Op::Message(msg));
        } else if head.starts_with("log")
            || head.starts_with("probeopen")
            || head.starts_with("probeclose")
        {
            // File logging directives: no canonical call.
        } else if !text.is_empty() {
            self.emit(Op::Comment(text.trim_start().to_owned()));
        }
    }

    pub(crate) fn spindle_mode(&mut self, g: u16) -> Result<()> {
        if g == 960 {
            return Err(self.err(ErrorKind::Unsupported("G96 constant surface speed".into())));
        }
        self.emit(Op::SetSpindleMode {
            spindle: 0,
            css_max: 0.0,
        });
        Ok(())
    }

    pub(crate) fn feed_mode(&mut self, g: u16) {
        let (mode, text) = match g {
            930 => (
                FeedMode::InverseTime,
                "interpreter: feed mode set to inverse time",
            ),
            950 => (
                FeedMode::UnitsPerRev,
                "interpreter: feed mode set to units per revolution",
            ),
            _ => (
                FeedMode::UnitsPerMinute,
                "interpreter: feed mode set to units per minute",
            ),
        };
        self.emit(Op::Comment(text.into()));
        self.st.feed_mode = mode;
        self.emit(Op::SetFeedMode(mode));
        if mode != FeedMode::InverseTime {
            self.st.feed_rate = 0.0;
            self.emit(Op::SetFeedRate(0.0));
        }
    }

    pub(crate) fn tool_select(&mut self, block: &Block) -> Result<()> {
        let t = block.word(b't').unwrap_or(0.0);
        if t < 0.0 {
            return Err(self.err(ErrorKind::NegativeWord('T')));
        }
        let t = t.round() as i32;
        if t != 0 && self.setup.tool(t).is_none() {
            return Err(self.err(ErrorKind::ToolNotFound(t)));
        }
        self.st.selected_tool = Some(t);
        self.emit(Op::SelectTool(t));
        Ok(())
    }

    pub(crate) fn convert_m(&mut self, block: &Block) -> Result<()> {
        if let Some(m) = block.m(5) {
            return Err(self.err(ErrorKind::Unsupported(format!(
                "M{m} (digital/analog I/O and modal state)"
            ))));
        }
        if let Some(m) = block.m(6) {
            if m == 61 {
                return Err(self.err(ErrorKind::Unsupported("M61 (set current tool)".into())));
            }
            if self.st.comp.is_some() {
                return Err(self.err(ErrorKind::Semantic(
                    "Cannot change tools with cutter radius compensation on",
                )));
            }
            let t = self.st.selected_tool.unwrap_or(self.st.tool);
            if self.compat() == Compat::V2_9 {
                self.emit(Op::StartChange);
            }
            self.emit(Op::StopSpindle { spindle: 0 });
            self.st.spindle_on = false;
            self.emit(Op::ChangeTool(t));
            self.st.tool = t;
            self.spindle = self.setup.tool(t).copied().unwrap_or_default();
            self.params.set(crate::params::TOOL_NUMBER, f64::from(t));
        }
        if let Some(m) = block.m(7) {
            match m {
                3 | 4 => {
                    let direction = if m == 3 {
                        Direction::Clockwise
                    } else {
                        Direction::CounterClockwise
                    };
                    self.st.spindle_on = true;
                    self.st.spindle_cw = m == 3;
                    self.emit(Op::StartSpindle {
                        spindle: 0,
                        direction,
                    });
                }
                5 => {
                    self.st.spindle_on = false;
                    self.emit(Op::StopSpindle { spindle: 0 });
                }
                _ => {
                    return Err(
                        self.err(ErrorKind::Unsupported("M19 (spindle orientation)".into()))
                    );
                }
            }
        }
        if let Some(m) = block.m(8) {
            match m {
                7 => {
                    self.st.mist = true;
                    self.emit(Op::MistOn);
                }
                8 => {
                    self.st.flood = true;
                    self.emit(Op::FloodOn);
                }
                _ => {
                    self.st.mist = false;
                    self.st.flood = false;
                    self.emit(Op::MistOff);
                    self.emit(Op::FloodOff);
                }
            }
        }
        if let Some(m) = block.m(9) {
            return Err(self.err(ErrorKind::Unsupported(format!("M{m} (override control)"))));
        }
        if let Some(m) = block.m(10) {
            return Err(self.err(ErrorKind::Unsupported(format!(
                "M{m} (user-defined M code)"
            ))));
        }
        Ok(())
    }

    pub(crate) fn set_plane(&mut self, g: u16) -> Result<()> {
        let plane = match g {
            170 => Plane::XY,
            180 => Plane::XZ,
            190 => Plane::YZ,
            _ => {
                return Err(self.err(ErrorKind::Unsupported(format!(
                    "G{}.1 (UVW planes)",
                    g / 10
                ))));
            }
        };
        if self.st.comp.is_some() && plane != self.st.plane {
            return Err(self.err(ErrorKind::Semantic(
                "Cannot change planes with cutter radius compensation on",
            )));
        }
        self.st.plane = plane;
        self.emit(Op::SelectPlane(plane));
        Ok(())
    }

    pub(crate) fn length_units(&mut self, g: u16) -> Result<()> {
        let units = if g == 200 { Units::Inch } else { Units::Mm };
        self.emit(Op::UseLengthUnits(units));
        if units != self.st.units {
            let k = self.st.units.mm() / units.mm();
            let st = &mut self.st;
            for i in 0..3 {
                st.pos[i] *= k;
                st.origin[i] *= k;
                st.axis_offset[i] *= k;
                st.tool_offset[i] *= k;
            }
            st.feed_rate *= k;
            st.cycle.scale(k);
            // LinuxCNC 2.9 allows this with compensation on: the radius,
            // the programmed point and the held move are rescaled (`qc_scale`).
            if let Some(c) = &mut st.comp {
                c.radius *= k;
            }
            for p in &mut st.programmed {
                *p *= k;
            }
            self.pending.scale(k, st.plane);
            st.units = units;
        }
        Ok(())
    }

    pub(crate) fn tool_length_offset(&mut self, g: u16, block: &Block) -> Result<()> {
        if self.st.comp.is_some() {
            return Err(self.err(ErrorKind::Semantic(
                "Cannot change tool offset with cutter radius compensation on",
            )));
        }
        let scale = self.user_to_program();
        let table = |core: &Core, t: i32| -> Result<[f64; 6]> {
            if t == 0 {
                return Ok([0.0; 6]);
            }
            let tool = core
                .setup
                .tool(t)
                .ok_or_else(|| core.err(ErrorKind::Semantic("Offset index missing")))?;
            let o = tool.offset;
            Ok([o[0] * scale, o[1] * scale, o[2] * scale, o[3], o[4], o[5]])
        };
        let new = match g {
            490 => [0.0; 6],
            431 => {
                let mut o = [0.0; 6];
                for (i, c) in b"xyzabc".iter().enumerate() {
                    if let Some(v) = block.word(*c) {
                        o[i] = v;
                    }
                }
                o
            }
            430 => match block.word(b'h') {
                Some(h) if h < 0.0 => return Err(self.err(ErrorKind::NegativeWord('H'))),
                Some(h) => table(self, h.round() as i32)?,
                None => {
                    // The tool in the spindle: rs274's pocket-0 copy of its entry.
                    let o = self.spindle.offset;
                    [o[0] * scale, o[1] * scale, o[2] * scale, o[3], o[4], o[5]]
                }
            },
            _ => {
                let h = match block.word(b'h') {
                    Some(h) => h.round() as i32,
                    None => return Err(self.err(ErrorKind::Semantic("G43.2: H-word missing"))),
                };
                let add = table(self, h)?;
                let mut o = self.st.tool_offset;
                for i in 0..6 {
                    o[i] += add[i];
                }
                o
            }
        };
        // The tool tip moves in program coordinates; the controlled point stays.
        for i in 0..6 {
            self.st.pos[i] += self.st.tool_offset[i] - new[i];
        }
        self.st.tool_offset = new;
        let k = self.mm();
        let o = Pose([new[0] * k, new[1] * k, new[2] * k, new[3], new[4], new[5]]);
        self.emit(Op::UseToolLengthOffset(o));
        Ok(())
    }

    pub(crate) fn control_mode(&mut self, g: u16, block: &Block) -> Result<()> {
        if self.st.comp.is_some() {
            return Err(self.err(ErrorKind::Semantic(
                "Cannot change control mode with cutter radius compensation on",
            )));
        }
        match g {
            610 => {
                self.st.control = MotionMode::ExactPath;
                self.emit(Op::SetMotionControlMode {
                    mode: MotionMode::ExactPath,
                    tolerance: 0.0,
                });
            }
            611 => {
                self.st.control = MotionMode::ExactStop;
                self.emit(Op::SetMotionControlMode {
                    mode: MotionMode::ExactStop,
                    tolerance: 0.0,
                });
            }
            _ => {
                let p = block.word(b'p').unwrap_or(0.0);
                let q = block.word(b'q').unwrap_or(p);
                if p < 0.0 {
                    return Err(self.err(ErrorKind::NegativeWord('P')));
                }
                self.st.control = MotionMode::Continuous;
                self.st.tolerance = p;
                self.st.naivecam = q;
                let k = self.mm();
                self.emit(Op::SetMotionControlMode {
                    mode: MotionMode::Continuous,
                    tolerance: p * k,
                });
                self.emit(Op::SetNaivecamTolerance(q * k));
            }
        }
        Ok(())
    }

    pub(crate) fn distance_mode(&mut self, g: u16) -> Result<()> {
        let absolute = g == 900;
        if absolute != self.st.absolute {
            let text = if absolute { "absolute" } else { "incremental" };
            self.emit(Op::Comment(format!(
                "interpreter: distance mode changed to {text}"
            )));
            self.st.absolute = absolute;
        }
        Ok(())
    }

    pub(crate) fn ijk_distance_mode(&mut self, g: u16) {
        let absolute = g == 901;
        if absolute != self.st.ijk_absolute {
            let text = if absolute { "absolute" } else { "incremental" };
            self.emit(Op::Comment(format!(
                "interpreter: IJK distance mode changed to {text}"
            )));
            self.st.ijk_absolute = absolute;
        }
    }

    /// M0 M1 M2 M30 M60; returns true when the program ends.
    pub(crate) fn convert_stop(&mut self, m: u16) -> Result<bool> {
        // rs274 issues a move held by cutter compensation before it stops.
        self.dequeue();
        match m {
            0 => self.emit(Op::ProgramStop),
            1 => self.emit(Op::OptionalProgramStop),
            60 => {
                self.emit(Op::PalletShuttle);
                self.emit(Op::ProgramStop);
            }
            2 | 30 => {
                self.program_end(m == 30);
                return Ok(true);
            }
            _ => {
                return Err(self.err(ErrorKind::Unsupported(format!(
                    "M{m} (Fanuc-style subprograms)"
                ))));
            }
        }
        Ok(false)
    }

    /// The resets LinuxCNC makes at M2/M30, with the calls it emits.
    fn program_end(&mut self, pallet: bool) {
        let scale = self.user_to_program();
        let base = crate::params::G54_BASE;
        self.st.origin_index = 1;
        for i in 0..6 {
            self.st.origin[i] =
                self.params.get(base + i).unwrap_or(0.0) * if i < 3 { scale } else { 1.0 };
        }
        self.st.rotation = self.params.get(base + 9).unwrap_or(0.0);
        self.params.set(crate::params::COORD_SYSTEM, 1.0);
        let offset = self.pose_mm(&self.st.origin);
        self.emit(Op::SetG5xOffset { index: 1, offset });
        self.emit(Op::SetXyRotation(self.st.rotation));
        if self.st.plane != Plane::XY {
            self.st.plane = Plane::XY;
            self.emit(Op::SelectPlane(Plane::XY));
        }
        self.st.absolute = true;
        self.st.feed_mode = FeedMode::UnitsPerMinute;
        self.emit(Op::SetFeedMode(FeedMode::UnitsPerMinute));
        self.st.feed_rate = 0.0;
        self.emit(Op::SetFeedRate(0.0));
        if !self.st.feed_override {
            self.st.feed_override = true;
            self.emit(Op::EnableFeedOverride);
        }
        if !self.st.speed_override {
            self.st.speed_override = true;
            self.emit(Op::EnableSpeedOverride);
        }
        self.st.comp = None;
        self.st.comp_moves_tool = false;
        self.st.comp_first = true;
        self.st.spindle_on = false;
        self.emit(Op::StopSpindle { spindle: 0 });
        self.emit(Op::SetSpindleMode {
            spindle: 0,
            css_max: 0.0,
        });
        self.st.motion = Some(10);
        if self.st.mist {
            self.st.mist = false;
            self.emit(Op::MistOff);
        }
        if self.st.flood {
            self.st.flood = false;
            self.emit(Op::FloodOff);
        }
        if pallet {
            self.emit(Op::PalletShuttle);
        }
        self.emit(Op::ProgramEnd);
    }
}
