//! The JSON shapes of `docs/web.md`: the status sample, the machine description for the 3D
//! view, programs, check results, parameters and events.
//!
//! Owns the mapping from machine-file and telemetry quantities (encoder counts, platform poses)
//! to what the page shows (mm, degrees, µm, mm/min, base-frame points of the linkage).

use kinematics::{Joints, Pose, Tool, Vec3};
use machine::Machine;
use serde::Serialize;

/// What a job is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JobKind {
    /// The open program.
    Program,
    /// One MDI line.
    Mdi,
    /// A jog.
    Jog,
}

/// The running job.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JobStatus {
    /// What it is.
    pub kind: JobKind,
    /// Program name ("MDI", "jog X+1").
    pub name: String,
    /// Program time executed (s).
    pub t: f64,
    /// Program time planned so far (s).
    pub planned_t: f64,
}

/// Base-frame points of the linkage (mm).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Points {
    /// Slider joint centres A_i = S_i + q_i·e_x.
    pub sliders: [[f64; 3]; 6],
    /// Platform joint centres P + R·B_i.
    pub platform: [[f64; 3]; 6],
    /// Platform origin P.
    pub origin: [f64; 3],
    /// Tool tip.
    pub tool: [f64; 3],
}

/// One status sample (WebSocket `status` message and `GET /api/status`).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Status {
    /// Increases with every sample.
    pub seq: u64,
    /// Machine (MCU) clock, s.
    pub time_s: f64,
    /// Wall clock (ms since the Unix epoch) when the sample was taken from the machine.
    pub stamp_ms: f64,
    /// MCU state, lower case, or "disconnected".
    pub state: String,
    /// Fault text.
    pub fault: Option<String>,
    /// The running job.
    pub job: Option<JobStatus>,
    /// Source line being executed.
    pub line: Option<u32>,
    /// Tool tip pose, mm and degrees.
    pub tcp: [f64; 6],
    /// Slider positions (encoders), mm.
    pub joints: [f64; 6],
    /// Following errors, µm.
    pub ferror_um: [f64; 6],
    /// Measured tool-tip speed, mm/min.
    pub feed_mm_min: f64,
    /// Planned tool-tip speed at the newest knot, mm/min.
    pub feed_cmd_mm_min: f64,
    /// Feed override, %.
    pub override_pct: f64,
    /// The optional-stop switch: whether M1 stops.
    pub optional_stop: bool,
    /// The line of the program stop (M0, M1) the machine waits at for `Resume`.
    pub program_stop: Option<u32>,
    /// The linkage for the 3D view.
    pub points: Points,
    /// Where the machine stands, when it stands (idle, queue settled): the commanded counts and
    /// the platform pose. Jobs are checked and planned from here; not sent to the page.
    #[serde(skip)]
    pub standing: Option<Standing>,
}

/// The commanded position of a machine at rest.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Standing {
    /// Commanded counts per slider.
    pub counts: [i32; 6],
    /// Slider positions, mm.
    pub joints: [f64; 6],
    /// Platform pose (mm, degrees), no tool.
    pub pose: [f64; 6],
}

/// The linkage at joints `q` and platform pose `p` with `tool`.
pub fn points(machine: &Machine, q: &Joints, p: &Pose, tool: Tool) -> Points {
    let g = machine.kinematics.geometry();
    let r = p.rotation();
    let v = |x: Vec3| [x.x, x.y, x.z];
    let tcp = p.platform_to_tcp(tool);
    Points {
        sliders: std::array::from_fn(|i| v(g.arms[i].s + Vec3::new(q[i], 0.0, 0.0))),
        platform: std::array::from_fn(|i| v(p.pos + r * g.arms[i].b)),
        origin: v(p.pos),
        tool: v(tcp.pos),
    }
}

/// One arm for the 3D view.
#[derive(Debug, Clone, Serialize)]
pub struct ArmInfo {
    /// S_i, base frame (mm).
    pub s: [f64; 3],
    /// B_i, platform frame (mm).
    pub b: [f64; 3],
    /// Arm length (mm).
    pub l: f64,
    /// Slider travel (mm).
    pub travel: [f64; 2],
}

/// Joint limits (per slider).
#[derive(Debug, Clone, Serialize)]
pub struct JointLimitsInfo {
    /// mm/s.
    pub velocity: [f64; 6],
    /// mm/s².
    pub acceleration: [f64; 6],
}

/// `GET /api/machine`.
#[derive(Debug, Clone, Serialize)]
pub struct MachineInfo {
    /// Machine name.
    pub name: String,
    /// Machine file.
    pub file: String,
    /// The arms.
    pub arms: Vec<ArmInfo>,
    /// 0-based arm pairs sharing a rail.
    pub rails: Vec<[usize; 2]>,
    /// Home TCP (no tool), mm and degrees.
    pub home_tcp: [f64; 6],
    /// Home joints, mm.
    pub home_joints: [f64; 6],
    /// Joint limits.
    pub joint_limits: JointLimitsInfo,
    /// Largest feed, mm/min.
    pub max_feed_mm_min: f64,
}

impl MachineInfo {
    /// The description of `machine`.
    pub fn of(machine: &Machine) -> MachineInfo {
        let k = &machine.kinematics;
        let g = k.geometry();
        let lim = k.limits();
        let v = |x: Vec3| [x.x, x.y, x.z];
        let j = machine.joint_limits;
        let hq = k.home_joints();
        MachineInfo {
            name: machine.name.clone(),
            file: machine.file.clone(),
            arms: (0..6)
                .map(|i| ArmInfo {
                    s: v(g.arms[i].s),
                    b: v(g.arms[i].b),
                    l: g.arms[i].l,
                    travel: [lim.travel[i].0, lim.travel[i].1],
                })
                .collect(),
            rails: lim
                .rails
                .iter()
                .map(|(a, b, _)| [a.index(), b.index()])
                .collect(),
            home_tcp: k.home_pose().to_mm_deg(),
            home_joints: std::array::from_fn(|i| hq[i]),
            joint_limits: JointLimitsInfo {
                velocity: [j.velocity; 6],
                acceleration: [j.acceleration; 6],
            },
            max_feed_mm_min: controller::moves::planner_limits(machine).max_feed * 60.0,
        }
    }
}

/// A preflight problem for the page.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ProblemInfo {
    /// File.
    pub file: String,
    /// 1-based line.
    pub line: u32,
    /// 1-based column.
    pub col: u32,
    /// What is wrong.
    pub message: String,
    /// The source line.
    pub text: String,
}

/// The check object.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CheckInfo {
    /// True when the program may run.
    pub ok: bool,
    /// Motions.
    pub motions: usize,
    /// Tool-tip path length (mm).
    pub path_mm: f64,
    /// Problems, in program order (capped; `more` counts the rest).
    pub problems: Vec<ProblemInfo>,
    /// Problems beyond the list.
    pub more: usize,
}

impl CheckInfo {
    /// From a preflight report.
    pub fn of(rep: &controller::preflight::Report) -> CheckInfo {
        CheckInfo {
            ok: rep.ok(),
            motions: rep.motions,
            path_mm: rep.path_mm,
            problems: rep
                .problems
                .iter()
                .map(|p| {
                    let full = p.to_string();
                    // Display is "file:line:col: message"; the page shows the parts.
                    let prefix = format!("{}:{}:{}: ", p.file, p.span.line, p.span.col);
                    ProblemInfo {
                        file: p.file.clone(),
                        line: p.span.line,
                        col: p.span.col,
                        message: full.strip_prefix(&prefix).unwrap_or(&full).to_string(),
                        text: p.line_text.clone(),
                    }
                })
                .collect(),
            more: rep.more,
        }
    }

    /// The first problem as one line of text.
    pub fn summary(&self) -> String {
        match self.problems.first() {
            Some(p) => format!("line {}: {}", p.line, p.message),
            None => "no problems".into(),
        }
    }

    /// What the first problem is, without its place (for one-line programs: jogs, MDI).
    pub fn first_message(&self) -> &str {
        self.problems
            .first()
            .map_or("refused", |p| p.message.as_str())
    }
}

/// An event for the page's log.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Event {
    /// Always "event".
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// info, warn or error.
    pub level: &'static str,
    /// What happened.
    pub text: String,
}

impl Event {
    fn at(level: &'static str, text: impl Into<String>) -> Event {
        Event {
            kind: "event",
            level,
            text: text.into(),
        }
    }
    /// An info event.
    pub fn info(text: impl Into<String>) -> Event {
        Event::at("info", text)
    }
    /// A warning.
    pub fn warn(text: impl Into<String>) -> Event {
        Event::at("warn", text)
    }
    /// An error.
    pub fn error(text: impl Into<String>) -> Event {
        Event::at("error", text)
    }
}
