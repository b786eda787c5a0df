//! What an interpreter run starts from: tool table, parameters (var file),
//! subroutine search path, and which LinuxCNC release's transcript to match.
//!
//! Owns the LinuxCNC tool-table format (`T1 P1 Z0.5 D0.125 ;comment`).

use std::path::PathBuf;

use crate::canon::Units;

/// Which LinuxCNC release the canonical stream should imitate where they differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compat {
    /// 2.10, the release whose `tests/interp` suite the corpus carries.
    #[default]
    V2_10,
    /// 2.9 (Debian's `linuxcnc-uspace`), the differential oracle: `START_CHANGE()`
    /// and `CHANGE_TOOL(n)` on M6; `;` comments are not canonical comments.
    V2_9,
}

/// One tool-table entry; lengths in [`Setup::machine_units`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tool {
    pub number: i32,
    pub pocket: i32,
    /// Offsets X Y Z A B C.
    pub offset: [f64; 6],
    pub diameter: f64,
    pub front_angle: f64,
    pub back_angle: f64,
    pub orientation: i32,
}

/// Everything the interpreter needs besides the program text.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Tool table (tool 0, "no tool", is implicit).
    pub tools: Vec<Tool>,
    /// Numbered parameters to start from (var-file text), if any.
    pub var_file: Option<String>,
    /// Directories searched for `o<name> call` subroutine files `name.ngc`.
    pub subroutine_path: Vec<PathBuf>,
    /// Units of the tool table and of stored offsets (#5161…). `rs274`'s
    /// stand-alone canon works in inches, so that is the default here too.
    pub machine_units: Units,
    /// Transcript dialect.
    pub compat: Compat,
    /// INI values readable as `#<_ini[section]name>` (names lowercased).
    pub ini_vars: Vec<(String, f64)>,
    /// Stop with an error after reading this many lines (loops count every
    /// pass): a guard against endless O-word loops, which otherwise never
    /// return. `None`: no limit, as LinuxCNC.
    pub line_limit: Option<u64>,
    /// Whether an INI file was given (`rs274 -i`): 2.10 then prints one
    /// `ON_RESET()` at exit instead of two (observed in its test suite).
    pub ini_loaded: bool,
    /// Where the machine stands when the program starts, in machine coordinates (mm,
    /// degrees): the first incremental move or arc starts there. `None` is `rs274`'s
    /// stand-alone behaviour, the program origin.
    pub start_position: Option<[f64; 6]>,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            tools: Vec::new(),
            var_file: None,
            subroutine_path: Vec::new(),
            machine_units: Units::Inch,
            compat: Compat::default(),
            ini_vars: Vec::new(),
            ini_loaded: false,
            line_limit: None,
            start_position: None,
        }
    }
}

impl Setup {
    /// Parses a LinuxCNC tool table and adds its entries.
    pub fn load_tool_table(&mut self, text: &str) -> Result<(), String> {
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split(';').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let mut tool = Tool {
                pocket: -1,
                ..Tool::default()
            };
            let mut has_t = false;
            for word in line.split_whitespace() {
                let (letter, value) = word.split_at(1);
                let letter = letter.to_ascii_uppercase();
                let v: f64 = value
                    .parse()
                    .map_err(|_| format!("tool table line {}: bad word {word:?}", i + 1))?;
                match letter.as_str() {
                    "T" => {
                        tool.number = v as i32;
                        has_t = true;
                    }
                    "P" => tool.pocket = v as i32,
                    "X" => tool.offset[0] = v,
                    "Y" => tool.offset[1] = v,
                    "Z" => tool.offset[2] = v,
                    "A" => tool.offset[3] = v,
                    "B" => tool.offset[4] = v,
                    "C" => tool.offset[5] = v,
                    "U" | "V" | "W" => {}
                    "D" => tool.diameter = v,
                    "I" => tool.front_angle = v,
                    "J" => tool.back_angle = v,
                    "Q" => tool.orientation = v as i32,
                    _ => return Err(format!("tool table line {}: unknown word {word:?}", i + 1)),
                }
            }
            if !has_t {
                return Err(format!("tool table line {}: no T word", i + 1));
            }
            if tool.pocket < 0 {
                tool.pocket = tool.number;
            }
            self.tools.retain(|t| t.number != tool.number);
            self.tools.push(tool);
        }
        Ok(())
    }

    /// Applies the parts of a LinuxCNC INI file the interpreter uses:
    /// `[RS274NGC] SUBROUTINE_PATH` (colon-separated, relative to `dir`) and,
    /// with `[RS274NGC] INI_VARS = 1`, every numeric value as `#<_ini[section]name>`.
    pub fn load_ini(&mut self, text: &str, dir: &std::path::Path) -> Result<(), String> {
        let mut section = String::new();
        let mut values = Vec::new();
        let mut ini_vars = false;
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') || line.starts_with(';') {
                continue;
            }
            if let Some(name) = line.strip_prefix('[') {
                let Some(name) = name.strip_suffix(']') else {
                    return Err(format!("INI line {}: unclosed section header", i + 1));
                };
                section = name.trim().to_owned();
                continue;
            }
            let Some((key, value)) = line.split_once('=') else {
                return Err(format!("INI line {}: expected KEY = VALUE", i + 1));
            };
            let (key, value) = (key.trim(), value.trim());
            if section == "RS274NGC" {
                match key {
                    "SUBROUTINE_PATH" => {
                        self.subroutine_path
                            .extend(value.split(':').map(|p| dir.join(p)));
                    }
                    "INI_VARS" => ini_vars = value == "1",
                    _ => {}
                }
            }
            if let Ok(v) = value.parse::<f64>() {
                values.push((
                    format!("_ini[{}]{}", section.to_lowercase(), key.to_lowercase()),
                    v,
                ));
            }
        }
        if ini_vars {
            self.ini_vars.extend(values);
        }
        self.ini_loaded = true;
        Ok(())
    }

    /// The entry for tool `n`.
    pub fn tool(&self, n: i32) -> Option<&Tool> {
        self.tools.iter().find(|t| t.number == n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tool_table() {
        let mut s = Setup::default();
        s.load_tool_table("T1 P1 Z0.5 D0.125 ;drill\n\nT2 P3 X0.1 Z1 D0.25 I95 J155 Q1\n")
            .unwrap();
        assert_eq!(s.tool(1).unwrap().offset[2], 0.5);
        assert_eq!(s.tool(2).unwrap().pocket, 3);
        assert_eq!(s.tool(2).unwrap().orientation, 1);
        assert!(s.load_tool_table("T1 Zq").is_err());
    }
}
