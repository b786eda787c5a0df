//! The geometry D of a Hexaglide (42 numbers: S_i, B_i, l_i) with each arm's branch h_i, and
//! the [`Hexaglide`] machine that joins geometry, limits and home pose.
//!
//! Owns arm numbering (1-based in every message, 0-based inside) and the home reference
//! quantities (home joints, sign(det J_x) at home). Does not know the machine file.

use core::fmt;

use crate::{Joints, Limits, Pose, Vec3};

/// One of the six arms; displays 1-based, as in the paper and every user message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Arm(u8);

impl Arm {
    /// All six arms in order.
    pub const ALL: [Arm; 6] = [Arm(0), Arm(1), Arm(2), Arm(3), Arm(4), Arm(5)];

    /// The arm with 0-based index `i`, if `i < 6`.
    pub const fn from_index(i: usize) -> Option<Arm> {
        if i < 6 { Some(Arm(i as u8)) } else { None }
    }

    /// 0-based index.
    pub const fn index(self) -> usize {
        self.0 as usize
    }

    /// 1-based number.
    pub const fn number(self) -> u8 {
        self.0 + 1
    }
}

impl fmt::Display for Arm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.number())
    }
}

/// One arm's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmGeometry {
    /// S_i: the slider's zero position on its rail, base frame (mm).
    pub s: Vec3,
    /// B_i: the platform joint, platform frame (mm).
    pub b: Vec3,
    /// l_i: arm length (mm).
    pub l: f64,
    /// h_i = ±1: −1 puts the slider on the −X side of its platform joint.
    pub h: f64,
}

/// The 42 geometric parameters with branch signs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// The six arms.
    pub arms: [ArmGeometry; 6],
}

impl Geometry {
    /// The default machine of DESIGN.md §3 (the machine file `machines/default.toml` holds the
    /// same numbers; this copy serves tests and benchmarks of this crate).
    pub fn default_machine() -> Geometry {
        let arm = |h: f64, s: [f64; 3], b: [f64; 3]| ArmGeometry {
            s: Vec3::from(s),
            b: Vec3::from(b),
            l: 1000.0,
            h,
        };
        Geometry {
            arms: [
                arm(-1.0, [0.0, -500.0, 0.0], [-100.0, -180.0, 0.0]),
                arm(-1.0, [0.0, 0.0, 0.0], [-60.0, 100.0, -40.0]),
                arm(-1.0, [0.0, 500.0, 0.0], [-50.0, 0.0, 100.0]),
                arm(1.0, [0.0, -500.0, 0.0], [100.0, -180.0, 0.0]),
                arm(1.0, [0.0, 0.0, 0.0], [60.0, 100.0, -40.0]),
                arm(1.0, [0.0, 500.0, 0.0], [50.0, 0.0, 100.0]),
            ],
        }
    }

    /// The 42 parameters in a fixed order: for each arm i, S_ix S_iy S_iz B_ix B_iy B_iz l_i.
    pub fn to_params(&self) -> [f64; 42] {
        let mut p = [0.0; 42];
        for (i, a) in self.arms.iter().enumerate() {
            p[7 * i..7 * i + 7].copy_from_slice(&[a.s.x, a.s.y, a.s.z, a.b.x, a.b.y, a.b.z, a.l]);
        }
        p
    }

    /// The geometry with the 42 parameters `p` (order of [`Geometry::to_params`]), branches kept.
    pub fn with_params(&self, p: &[f64; 42]) -> Geometry {
        let mut g = *self;
        for (i, a) in g.arms.iter_mut().enumerate() {
            let q = &p[7 * i..7 * i + 7];
            a.s = Vec3::new(q[0], q[1], q[2]);
            a.b = Vec3::new(q[3], q[4], q[5]);
            a.l = q[6];
        }
        g
    }
}

/// A Hexaglide machine: geometry, limits and the home pose, with home reference values.
#[derive(Debug, Clone, PartialEq)]
pub struct Hexaglide {
    pub(crate) geometry: Geometry,
    pub(crate) limits: Limits,
    pub(crate) home: Pose,
    pub(crate) home_joints: Joints,
    /// sign(det J_x) at home: the assembly mode every solution must keep.
    pub(crate) home_det_sign: i8,
    /// Arm directions (unit, base frame) at home, the axes of the joint cones.
    pub(crate) home_dirs: [Vec3; 6],
}

impl Hexaglide {
    /// Builds the machine; fails when the home pose cannot be reached or is singular.
    pub fn new(
        geometry: Geometry,
        limits: Limits,
        home: Pose,
    ) -> Result<Hexaglide, crate::IkError> {
        let mut m = Hexaglide {
            geometry,
            limits,
            home,
            home_joints: Joints::zeros(),
            home_det_sign: 0,
            home_dirs: [Vec3::zeros(); 6],
        };
        let sol = m.ik(&home)?;
        m.home_joints = sol.joints;
        let jac = m.jacobians(&home)?;
        m.home_det_sign = sign(jac.det_jx());
        for arm in Arm::ALL {
            let d = jac.arm_vector(arm);
            m.home_dirs[arm.index()] = d / d.norm();
        }
        Ok(m)
    }

    /// The default machine of DESIGN.md §3 with its default limits and home (0, 0, −560, 0, 0, 0).
    pub fn default_machine() -> Hexaglide {
        Hexaglide::new(
            Geometry::default_machine(),
            Limits::default_machine(),
            Pose::new(0.0, 0.0, -560.0, 0.0, 0.0, 0.0),
        )
        .expect("the default machine's home pose is reachable")
    }

    /// The geometry D.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The home pose (platform).
    pub fn home_pose(&self) -> Pose {
        self.home
    }

    /// The slider positions at home.
    pub fn home_joints(&self) -> Joints {
        self.home_joints
    }

    /// sign(det J_x) at home (+1 or −1; 0 if home is exactly singular).
    pub fn home_det_sign(&self) -> i8 {
        self.home_det_sign
    }

    /// The same machine with another geometry (calibration); home references recomputed.
    pub fn with_geometry(&self, geometry: Geometry) -> Result<Hexaglide, crate::IkError> {
        Hexaglide::new(geometry, self.limits, self.home)
    }
}

pub(crate) fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}
