//! Canonical operations: what the interpreter tells a machine to do.
//!
//! Lengths are millimetres and angles degrees, in *machine* coordinates: work
//! offsets (G5x, G52/G92, XY rotation) are applied. The tool length offset is
//! not folded into positions; it is its own operation
//! ([`Op::UseToolLengthOffset`]), as in LinuxCNC, so positions are of the tool tip.
//! The offsets themselves are also reported (`SetG5xOffset`…), in mm, so a
//! consumer can recover program coordinates; `transcript` does that.

use crate::span::Span;

/// X Y Z (mm) and A B C (degrees) — on a Hexaglide, A B C are the platform angles α β γ.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose(pub [f64; 6]);

impl Pose {
    pub fn x(&self) -> f64 {
        self.0[0]
    }
    pub fn y(&self) -> f64 {
        self.0[1]
    }
    pub fn z(&self) -> f64 {
        self.0[2]
    }
    pub fn a(&self) -> f64 {
        self.0[3]
    }
    pub fn b(&self) -> f64 {
        self.0[4]
    }
    pub fn c(&self) -> f64 {
        self.0[5]
    }
}

/// Active plane for arcs and canned cycles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Plane {
    #[default]
    XY,
    XZ,
    YZ,
}

/// Program length units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Units {
    #[default]
    Mm,
    Inch,
}

impl Units {
    /// Millimetres per program unit.
    pub fn mm(self) -> f64 {
        match self {
            Units::Mm => 1.0,
            Units::Inch => 25.4,
        }
    }
}

/// G93/G94/G95.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FeedMode {
    InverseTime,
    #[default]
    UnitsPerMinute,
    UnitsPerRev,
}

/// G61 / G61.1 / G64.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MotionMode {
    ExactStop,
    ExactPath,
    #[default]
    Continuous,
}

/// Spindle direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Clockwise,
    CounterClockwise,
}

/// One canonical operation.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Op {
    UseLengthUnits(Units),
    /// Work offset of coordinate system `index` (1 = G54 … 9 = G59.3), mm/deg.
    SetG5xOffset {
        index: u8,
        offset: Pose,
    },
    /// G92/G52 offset, mm/deg.
    SetG92Offset(Pose),
    /// XY rotation of the active coordinate system (G10 L2 R), degrees.
    SetXyRotation(f64),
    SetFeedReference,
    OnReset,
    Comment(String),
    Message(String),
    /// mm/min (G94, and G93 where it is the move's length × F), or mm/rev (G95).
    SetFeedRate(f64),
    SetFeedMode(FeedMode),
    SelectPlane(Plane),
    SetMotionControlMode {
        mode: MotionMode,
        tolerance: f64,
    },
    SetNaivecamTolerance(f64),
    StraightTraverse(Pose),
    StraightFeed(Pose),
    /// Circular/helical move: `end` is the full end pose; `centre` the arc
    /// centre (its component along `normal` is meaningless); `normal` the unit
    /// axis the `rotation` is signed about (positive = counter-clockwise, G3);
    /// |rotation| − 1 extra full turns.
    ArcFeed {
        end: Pose,
        centre: [f64; 3],
        normal: [f64; 3],
        plane: Plane,
        rotation: i32,
    },
    Dwell(f64),
    StartSpindle {
        spindle: u8,
        direction: Direction,
    },
    StopSpindle {
        spindle: u8,
    },
    SetSpindleSpeed {
        spindle: u8,
        rpm: f64,
    },
    SetSpindleMode {
        spindle: u8,
        css_max: f64,
    },
    SelectTool(i32),
    /// M6: the 2.9 transcript shows the new tool number.
    StartChange,
    ChangeTool(i32),
    /// Tool length offset, mm/deg (X Y Z A B C).
    UseToolLengthOffset(Pose),
    FloodOn,
    FloodOff,
    MistOn,
    MistOff,
    EnableFeedOverride,
    DisableFeedOverride,
    EnableSpeedOverride,
    DisableSpeedOverride,
    PalletShuttle,
    ProgramStop,
    OptionalProgramStop,
    ProgramEnd,
    /// End of a `%`-delimited program without M2/M30.
    Finish,
    /// `(PRINT,…)` text for the operator's terminal; not a machine action.
    Print(String),
    /// G10 L1/L10 changed a tool-table entry: offsets X Y Z (mm) A B C (deg),
    /// diameter (mm), lathe angles and orientation.
    SetToolTableEntry {
        pocket: i32,
        tool: i32,
        offset: Pose,
        diameter: f64,
        front_angle: f64,
        back_angle: f64,
        orientation: i32,
    },
}

/// A motion in the program's own frame and units, as LinuxCNC's canon
/// interface receives it: the work coordinate system, offsets not applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgramCoords {
    /// End point X Y Z A B C.
    pub end: [f64; 6],
    /// Arc centre in the plane's (first, second) axes; zero for straight moves.
    pub centre: [f64; 2],
}

/// An operation and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Canon {
    pub op: Op,
    /// The block that caused it (the whole line).
    pub span: Span,
    /// The block's N number, if it had one.
    pub n: Option<i64>,
    /// Digits the N word was written with (`N0080` → 4), for transcripts.
    pub n_digits: u8,
    /// For motions, the same move in program coordinates and units, exactly
    /// as computed (transcripts print it, avoiding a mm round trip).
    pub program: Option<ProgramCoords>,
}
