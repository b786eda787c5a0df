//! A part program as the controller runs it: its text, the interpreter setup derived from the
//! machine file (millimetres, the machine's G54 work offset), and the start pose.

use gcode::{Setup, Units};
use machine::Machine;

/// The default tool table (LinuxCNC format, millimetres), embedded like the machine file.
pub const DEFAULT_TOOL_TABLE: &str = include_str!("../../../machines/tools.tbl");

/// The interpreter setup for `machine`: machine units mm, G54 active and set to the machine
/// file's work offset (through the interpreter's own parameters #5220…#5223), and the tool
/// table `tools` (LinuxCNC format, mm).
pub fn setup(machine: &Machine, tools: &str) -> Result<Setup, String> {
    let o = machine.work_offset;
    let mut s = Setup {
        machine_units: Units::Mm,
        var_file: Some(format!(
            "5220 1\n5221 {}\n5222 {}\n5223 {}\n",
            o.x, o.y, o.z
        )),
        // The machine starts a program standing at home: incremental moves start there.
        start_position: Some(start_pose(machine)),
        ..Setup::default()
    };
    s.load_tool_table(tools)?;
    Ok(s)
}

/// The TCP pose (mm, degrees) the machine starts a program from: home, tool tip = platform
/// origin until a tool length offset is taken.
pub fn start_pose(machine: &Machine) -> [f64; 6] {
    machine.kinematics.home_pose().to_mm_deg()
}

/// A program loaded from a file, kept whole (the interpreter borrows it).
#[derive(Debug, Clone)]
pub struct Program {
    /// The file name as given.
    pub name: String,
    /// Its text.
    pub text: String,
}

impl Program {
    /// Reads a program file.
    pub fn load(path: &std::path::Path) -> std::io::Result<Program> {
        Ok(Program {
            name: path.display().to_string(),
            text: std::fs::read_to_string(path)?,
        })
    }
}
