//! Parameter storage: numbered `#1`–`#5601`, local named `#<x>` (one scope per
//! subroutine call) and global named `#<_x>` parameters.
//!
//! Owns the numbered-parameter map of LinuxCNC (G28/G30 homes at 5161/5181,
//! G92 at 5210–5219, the active system at 5220, G54–G59.3 from 5221 in steps
//! of 20, tool data at 5400–5413, position at 5420–5428) and the var-file format.
//! Does not know what the values mean: `interp` keeps them in step with its state.

use std::collections::HashMap;

/// One past the highest numbered parameter (LinuxCNC `RS274NGC_MAX_PARAMETERS`).
pub const MAX_PARAMETERS: usize = 5602;
/// First G28 home parameter (X); G30 starts at 5181.
pub const G28_HOME: usize = 5161;
/// First G30 home parameter (X).
pub const G30_HOME: usize = 5181;
/// G92 enabled flag; 5211–5219 hold the G92 offsets X…W.
pub const G92_FLAG: usize = 5210;
/// Current coordinate system number (1 = G54 … 9 = G59.3).
pub const COORD_SYSTEM: usize = 5220;
/// First parameter of G54 (X); each system is 20 further on, rotation at +9.
pub const G54_BASE: usize = 5221;
/// Current tool number.
pub const TOOL_NUMBER: usize = 5400;
/// Current position X (program coordinates); 5421… Y, Z, A, B, C.
pub const POSITION: usize = 5420;

/// Parameters the var file persists (LinuxCNC's `required_parameters` plus ranges).
pub fn is_persistent(n: usize) -> bool {
    (5161..=5390).contains(&n)
}

/// LinuxCNC's read-only predefined named parameters that this crate
/// provides, in the order of [`Params::predefined`].
pub const PREDEFINED: &[&str] = &[
    "_x",
    "_y",
    "_z",
    "_a",
    "_b",
    "_c",
    "_metric",
    "_imperial",
    "_absolute",
    "_incremental",
    "_current_tool",
    "_selected_tool",
    "_feed",
    "_rpm",
    "_plane",
    "_coord_system",
    "_motion_mode",
    "_call_level",
    "_vmajor",
    "_vminor",
    "_line",
    "_task",
    "_ccomp",
    "_inverse_time",
    "_units_per_minute",
    "_units_per_rev",
    "_tool_offset",
    "_retract_r_plane",
    "_retract_old_z",
    "_spindle_rpm_mode",
    "_spindle_css_mode",
    "_ijk_absolute_mode",
    "_lathe_diameter_mode",
    "_lathe_radius_mode",
    "_spindle_on",
    "_spindle_cw",
    "_mist",
    "_flood",
    "_speed_override",
    "_feed_override",
    "_adaptive_feed",
    "_feed_hold",
    "_u",
    "_v",
    "_w",
];

/// Index of `_line` in [`Params::predefined`].
pub const LINE_PREDEF: usize = 20;

/// Index of a predefined parameter in [`Params::predefined`].
pub fn predefined_index(name: &str) -> Option<usize> {
    PREDEFINED.iter().position(|p| *p == name)
}

/// Numbered and named parameters.
#[derive(Debug, Clone)]
pub struct Params {
    /// Values of [`PREDEFINED`], kept current by the interpreter.
    pub predefined: [f64; PREDEFINED.len()],
    numbered: Box<[f64; MAX_PARAMETERS]>,
    globals: HashMap<String, f64>,
    /// Named locals of each active call level; index 0 is the main program.
    locals: Vec<HashMap<String, f64>>,
    readonly: Vec<String>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            numbered: Box::new([0.0; MAX_PARAMETERS]),
            predefined: [0.0; PREDEFINED.len()],
            globals: HashMap::new(),
            locals: vec![HashMap::new()],
            readonly: Vec::new(),
        }
    }
}

impl Params {
    /// Value of `#n`; `None` when `n` is out of range.
    #[inline]
    pub fn get(&self, n: usize) -> Option<f64> {
        self.numbered.get(n).copied()
    }

    /// Sets `#n`; returns false when `n` is out of range.
    #[inline]
    pub fn set(&mut self, n: usize, v: f64) -> bool {
        match self.numbered.get_mut(n) {
            Some(slot) => {
                *slot = v;
                true
            }
            None => false,
        }
    }

    /// Value of a named parameter (name already lowercased, spaces removed).
    pub fn named(&self, name: &str) -> Option<f64> {
        if name.starts_with('_') {
            match predefined_index(name) {
                Some(i) => Some(self.predefined[i]),
                None => self.globals.get(name).copied(),
            }
        } else {
            self.locals.last().and_then(|m| m.get(name)).copied()
        }
    }

    /// Defines a read-only global (INI values).
    pub fn define_readonly(&mut self, name: &str, v: f64) {
        self.globals.insert(name.to_owned(), v);
        self.readonly.push(name.to_owned());
    }

    /// Whether a named parameter may not be assigned.
    pub fn is_readonly(&self, name: &str) -> bool {
        predefined_index(name).is_some() || self.readonly.iter().any(|r| r == name)
    }

    /// Sets a named parameter in its scope.
    pub fn set_named(&mut self, name: &str, v: f64) {
        let map = if name.starts_with('_') {
            &mut self.globals
        } else {
            // `locals` is never empty: `pop_scope` keeps the main program's.
            let last = self.locals.len() - 1;
            &mut self.locals[last]
        };
        match map.get_mut(name) {
            Some(slot) => *slot = v,
            None => {
                map.insert(name.to_owned(), v);
            }
        }
    }

    /// Enters a subroutine: fresh named locals; `#1`–`#30` are saved by the caller.
    pub fn push_scope(&mut self) {
        self.locals.push(HashMap::new());
    }

    /// Leaves a subroutine scope (the main program's scope is never popped).
    pub fn pop_scope(&mut self) {
        if self.locals.len() > 1 {
            self.locals.pop();
        }
    }

    /// `#1`–`#30`, saved around subroutine calls.
    pub fn locals_1_30(&self) -> [f64; 30] {
        let mut out = [0.0; 30];
        out.copy_from_slice(&self.numbered[1..31]);
        out
    }

    /// Restores `#1`–`#30` after a subroutine returns.
    pub fn restore_1_30(&mut self, saved: &[f64; 30]) {
        self.numbered[1..31].copy_from_slice(saved);
    }

    /// Reads a LinuxCNC var file (`NUMBER VALUE` per line; other lines ignored, as LinuxCNC does).
    pub fn load_var_file(&mut self, text: &str) -> Result<(), String> {
        for (i, line) in text.lines().enumerate() {
            let mut it = line.split_whitespace();
            let (Some(n), Some(v)) = (it.next(), it.next()) else {
                continue;
            };
            let (Ok(n), Ok(v)) = (n.parse::<usize>(), v.parse::<f64>()) else {
                return Err(format!(
                    "var file line {}: expected `NUMBER VALUE`, found {line:?}",
                    i + 1
                ));
            };
            if !self.set(n, v) {
                return Err(format!(
                    "var file line {}: parameter {n} out of range",
                    i + 1
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_scopes() {
        let mut p = Params::default();
        p.set_named("a", 1.0);
        p.set_named("_g", 2.0);
        p.push_scope();
        assert_eq!(p.named("a"), None);
        assert_eq!(p.named("_g"), Some(2.0));
        p.set_named("a", 3.0);
        p.pop_scope();
        assert_eq!(p.named("a"), Some(1.0));
    }

    #[test]
    fn var_file() {
        let mut p = Params::default();
        p.load_var_file("5221 1.5\n5222\t-2\n").unwrap();
        assert_eq!(p.get(5221), Some(1.5));
        assert_eq!(p.get(5222), Some(-2.0));
        assert!(p.load_var_file("99999 1").is_err());
    }
}
