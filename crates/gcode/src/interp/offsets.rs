//! Coordinate systems and offsets: G54–G59.3 selection, G10 L2/L20 (set a
//! system), G92/G92.1/G92.2/G92.3 and G52 (axis offsets), G28/G30 (go home
//! through a waypoint) and G28.1/G30.1 (store home). Stored values live in the
//! numbered parameters in machine units (`Setup::machine_units`), as LinuxCNC keeps them.

use super::Core;
use crate::block::Block;
use crate::canon::Op;
use crate::error::{ErrorKind, Result};
use crate::params::{G28_HOME, G30_HOME, G54_BASE, G92_FLAG};

/// Rotates (x, y) by `deg` degrees about the origin.
fn rotate(x: f64, y: f64, deg: f64) -> (f64, f64) {
    if deg == 0.0 {
        return (x, y);
    }
    let (s, c) = deg.to_radians().sin_cos();
    (x * c - y * s, x * s + y * c)
}

impl Core {
    /// Program-unit machine position of the current point (no tool offset).
    fn machine_prog(&self) -> [f64; 6] {
        let m = self.machine(&self.st.pos);
        let k = self.mm();
        [m.0[0] / k, m.0[1] / k, m.0[2] / k, m.0[3], m.0[4], m.0[5]]
    }

    /// Machine position of the controlled point (tool offset included), program units.
    pub(crate) fn controlled(&self, p: &[f64; 6]) -> [f64; 6] {
        let m = self.machine(p);
        let k = self.mm();
        let t = &self.st.tool_offset;
        [
            m.0[0] / k + t[0],
            m.0[1] / k + t[1],
            m.0[2] / k + t[2],
            m.0[3] + t[3],
            m.0[4] + t[4],
            m.0[5] + t[5],
        ]
    }

    /// Inverse of [`Core::controlled`].
    pub(crate) fn program_of_controlled(&self, m: &[f64; 6]) -> [f64; 6] {
        let t = &self.st.tool_offset;
        let mut tip = *m;
        for i in 0..6 {
            tip[i] -= t[i];
        }
        self.program_of_machine(&tip)
    }

    /// Inverse of [`Core::machine`], in program units.
    pub(crate) fn program_of_machine(&self, m: &[f64; 6]) -> [f64; 6] {
        let st = &self.st;
        let (x, y) = (m[0] - st.origin[0], m[1] - st.origin[1]);
        let (x, y) = if st.rotation == 0.0 {
            (x, y)
        } else {
            let (s, c) = (-st.rotation).to_radians().sin_cos();
            (x * c - y * s, x * s + y * c)
        };
        let mut p = [
            x - st.axis_offset[0],
            y - st.axis_offset[1],
            0.0,
            0.0,
            0.0,
            0.0,
        ];
        for i in 2..6 {
            p[i] = m[i] - st.origin[i] - st.axis_offset[i];
        }
        p
    }

    /// Offsets of system `n` from the parameters, in program units, and its rotation.
    fn stored_system(&self, n: u8) -> ([f64; 6], f64) {
        let base = G54_BASE + 20 * (usize::from(n) - 1);
        let scale = self.user_to_program();
        let mut o = [0.0; 6];
        for (i, v) in o.iter_mut().enumerate() {
            *v = self.params.get(base + i).unwrap_or(0.0) * if i < 3 { scale } else { 1.0 };
        }
        (o, self.params.get(base + 9).unwrap_or(0.0))
    }

    pub(crate) fn coordinate_system(&mut self, g: u16) -> Result<()> {
        let n: u8 = match g {
            540 => 1,
            550 => 2,
            560 => 3,
            570 => 4,
            580 => 5,
            590 => 6,
            591 => 7,
            592 => 8,
            _ => 9,
        };
        if self.st.comp.is_some() {
            return Err(self.err(ErrorKind::Semantic(
                "Cannot change coordinate systems with cutter radius compensation on",
            )));
        }
        if n == self.st.origin_index {
            self.emit(Op::Comment(
                "interpreter: continuing to use same coordinate system".into(),
            ));
            return Ok(());
        }
        let m = self.machine_prog();
        let (origin, rotation) = self.stored_system(n);
        self.st.origin_index = n;
        self.st.origin = origin;
        self.st.rotation = rotation;
        self.st.pos = self.program_of_machine(&m);
        self.params.set(crate::params::COORD_SYSTEM, f64::from(n));
        self.emit_offsets();
        Ok(())
    }

    pub(crate) fn modal_0(&mut self, g: u16, block: &Block) -> Result<()> {
        match g {
            100 => self.g10(block),
            280 | 300 => self.go_home(g, block),
            281 | 301 => {
                if self.st.comp.is_some() {
                    return Err(self.err(ErrorKind::Semantic(
                        "Cannot set reference point with cutter compensation in effect",
                    )));
                }
                let m = self.controlled(&self.st.pos);
                let base = if g == 281 { G28_HOME } else { G30_HOME };
                let scale = 1.0 / self.user_to_program();
                for (i, v) in m.iter().enumerate() {
                    self.params
                        .set(base + i, v * if i < 3 { scale } else { 1.0 });
                }
                Ok(())
            }
            520 | 920 => {
                if self.st.comp.is_some() {
                    return Err(self.err(ErrorKind::Semantic(
                        "Cannot change axis offsets with cutter radius comp",
                    )));
                }
                let mut new = self.st.axis_offset;
                for (i, c) in b"xyzabc".iter().enumerate() {
                    if let Some(v) = block.word(*c) {
                        new[i] = if g == 920 {
                            self.st.pos[i] + self.st.axis_offset[i] - v
                        } else {
                            v
                        };
                    }
                }
                self.set_axis_offset(new, true);
                Ok(())
            }
            921 | 922 => {
                self.set_axis_offset([0.0; 6], g == 921);
                if g == 921 {
                    self.params.set(G92_FLAG, 0.0);
                }
                Ok(())
            }
            923 => {
                let scale = self.user_to_program();
                let mut new = [0.0; 6];
                for (i, v) in new.iter_mut().enumerate() {
                    *v = self.params.get(G92_FLAG + 1 + i).unwrap_or(0.0)
                        * if i < 3 { scale } else { 1.0 };
                }
                self.set_axis_offset(new, true);
                Ok(())
            }
            // G4 was executed first; G53 only changes how this block's axis words are read.
            40 | 530 => Ok(()),
            _ => Err(self.err(ErrorKind::UnknownGCode)),
        }
    }

    /// Replaces the G92/G52 offset, keeping the machine position, and emits it.
    fn set_axis_offset(&mut self, new: [f64; 6], store: bool) {
        for (i, n) in new.iter().enumerate() {
            self.st.pos[i] = self.st.pos[i] + self.st.axis_offset[i] - n;
        }
        self.st.axis_offset = new;
        if store {
            let scale = 1.0 / self.user_to_program();
            self.params.set(G92_FLAG, 1.0);
            for (i, v) in new.iter().enumerate() {
                self.params
                    .set(G92_FLAG + 1 + i, v * if i < 3 { scale } else { 1.0 });
            }
        }
        let p = self.pose_mm(&new);
        self.emit(Op::SetG92Offset(p));
    }

    fn g10(&mut self, block: &Block) -> Result<()> {
        let l = block.word(b'l').map(f64::round);
        let l = match l {
            Some(v) if v == 2.0 || v == 20.0 => v as u32,
            Some(v) if v == 1.0 || v == 10.0 => return self.g10_tool(v as u32, block),
            Some(11.0) => {
                return Err(self.err(ErrorKind::Unsupported(
                    "G10 L11 (tool offset relative to G59.3)".into(),
                )));
            }
            Some(_) => {
                return Err(self.err(ErrorKind::Semantic(
                    "Line with G10 does not have L2, L20, L1, L10 or L11",
                )));
            }
            None => {
                return Err(self.err(ErrorKind::Semantic(
                    "Line with G10 does not have L2, L20, L1, L10 or L11",
                )));
            }
        };
        let p = block
            .word(b'p')
            .ok_or_else(|| self.err(ErrorKind::Semantic("P word missing with G10 L2")))?;
        let p = p.round();
        if !(0.0..=9.0).contains(&p) {
            return Err(self.err(ErrorKind::Semantic("P value out of range with G10 L2")));
        }
        let n = if p == 0.0 {
            self.st.origin_index
        } else {
            p as u8
        };
        let (mut origin, mut rotation) = self.stored_system(n);
        let current = n == self.st.origin_index;
        if current && self.st.comp.is_some() {
            return Err(self.err(ErrorKind::Semantic(
                "Cannot change the active coordinate system with cutter radius compensation on",
            )));
        }
        if l == 20 {
            // The new origin gives the current machine point the programmed
            // coordinates: o = m − R(r)·(q + g92), q = given words, else current.
            let m = self.machine_prog();
            let r = block.word(b'r').unwrap_or(rotation);
            let mut q = self.st.pos;
            for (i, c) in b"xyzabc".iter().enumerate() {
                if let Some(v) = block.word(*c) {
                    q[i] = v;
                }
            }
            let g = self.st.axis_offset;
            let (rx, ry) = rotate(q[0] + g[0], q[1] + g[1], r);
            for (i, c) in b"xyzabc".iter().enumerate() {
                if block.has(*c) {
                    origin[i] = match i {
                        0 => m[0] - rx,
                        1 => m[1] - ry,
                        _ => m[i] - q[i] - g[i],
                    };
                }
            }
            rotation = r;
        } else {
            for (i, c) in b"xyzabc".iter().enumerate() {
                if let Some(v) = block.word(*c) {
                    origin[i] = v;
                }
            }
            if let Some(r) = block.word(b'r') {
                rotation = r;
            }
        }
        let base = G54_BASE + 20 * (usize::from(n) - 1);
        let scale = 1.0 / self.user_to_program();
        for (i, v) in origin.iter().enumerate() {
            self.params
                .set(base + i, v * if i < 3 { scale } else { 1.0 });
        }
        self.params.set(base + 9, rotation);
        if current {
            // LinuxCNC re-expresses the current point in the new system but
            // leaves the G92 offset out of the rotation (unlike G54…G59.3
            // selection): p' = R(−r')·(R(r)·p + o − o'). Verified against rs274.
            let st = &mut self.st;
            let (x, y) = rotate(st.pos[0], st.pos[1], st.rotation);
            let (x, y) = rotate(
                x + st.origin[0] - origin[0],
                y + st.origin[1] - origin[1],
                -rotation,
            );
            st.pos[0] = x;
            st.pos[1] = y;
            for i in 2..6 {
                st.pos[i] += st.origin[i] - origin[i];
            }
            self.st.origin = origin;
            self.st.rotation = rotation;
            let o = self.pose_mm(&origin);
            self.emit(Op::SetG5xOffset {
                index: n,
                offset: o,
            });
            self.emit(Op::SetXyRotation(rotation));
        } else {
            self.emit(Op::Comment(
                "interpreter: setting coordinate system origin".into(),
            ));
        }
        Ok(())
    }

    /// G10 L1 (set a tool's table entry) and L10 (set its offsets so the
    /// current point has the given coordinates). Unnamed words keep their
    /// values; the offset in effect does not change until the next G43.
    fn g10_tool(&mut self, l: u32, block: &Block) -> Result<()> {
        let Some(p) = block.word(b'p').filter(|p| *p >= 1.0) else {
            let msg = if l == 1 {
                "P value out of range with G10 L1"
            } else {
                "P value out of range with G10 L10"
            };
            return Err(self.err(ErrorKind::Semantic(msg)));
        };
        let number = p.round() as i32;
        let to_user = 1.0 / self.user_to_program();
        let (pos, tool_offset) = (self.st.pos, self.st.tool_offset);
        let Some(tool) = self.setup.tools.iter_mut().find(|t| t.number == number) else {
            return Err(self.err(ErrorKind::ToolNotFound(number)));
        };
        for (i, c) in b"xyzabc".iter().enumerate() {
            if let Some(v) = block.word(*c) {
                // L10: offset = where the tool tip is + its offset now − wanted coordinate.
                let v = if l == 10 {
                    pos[i] + tool_offset[i] - v
                } else {
                    v
                };
                tool.offset[i] = if i < 3 { v * to_user } else { v };
            }
        }
        if let Some(r) = block.word(b'r') {
            tool.diameter = 2.0 * r * to_user;
        }
        if let Some(i) = block.word(b'i') {
            tool.front_angle = i;
        }
        if let Some(j) = block.word(b'j') {
            tool.back_angle = j;
        }
        if let Some(q) = block.word(b'q') {
            tool.orientation = q.round() as i32;
        }
        let entry = *tool;
        let k = self.setup.machine_units.mm();
        let o = entry.offset;
        let op = |pocket: i32| Op::SetToolTableEntry {
            pocket,
            tool: entry.number,
            offset: crate::canon::Pose([o[0] * k, o[1] * k, o[2] * k, o[3], o[4], o[5]]),
            diameter: entry.diameter * k,
            front_angle: entry.front_angle,
            back_angle: entry.back_angle,
            orientation: entry.orientation,
        };
        self.emit(op(entry.pocket));
        if self.spindle.number == entry.number {
            self.spindle = entry;
            // rs274 keeps a copy of the loaded tool in pocket 0 and updates it too.
            self.emit(op(0));
        }
        Ok(())
    }

    /// G28/G30: traverse to the (optional) waypoint, then to the stored home.
    fn go_home(&mut self, g: u16, block: &Block) -> Result<()> {
        if self.st.comp.is_some() {
            return Err(self.err(ErrorKind::Semantic(
                "Cannot use g28 or g30 with cutter radius comp",
            )));
        }
        let way = self.find_ends(block);
        let pose = self.machine(&way);
        self.emit_move(Op::StraightTraverse(pose), &way, [0.0; 2]);
        self.st.pos = way;
        let base = if g == 280 { G28_HOME } else { G30_HOME };
        let scale = self.user_to_program();
        let mut home_m = [0.0; 6];
        for (i, v) in home_m.iter_mut().enumerate() {
            *v = self.params.get(base + i).unwrap_or(0.0) * if i < 3 { scale } else { 1.0 };
        }
        let home = self.program_of_controlled(&home_m);
        let any = block.has_axis();
        let mut end = way;
        for (i, c) in b"xyzabc".iter().enumerate() {
            if !any || block.has(*c) {
                end[i] = home[i];
            }
        }
        let pose = self.machine(&end);
        self.emit_move(Op::StraightTraverse(pose), &end, [0.0; 2]);
        self.st.pos = end;
        Ok(())
    }
}
