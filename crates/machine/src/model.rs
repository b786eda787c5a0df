//! The validated machine: plain data in mm, radians and seconds, built from the raw parse.

use std::ops::Range;
use std::path::Path;

use kinematics::{Arm, ArmGeometry, Geometry, Hexaglide, Limits, Pose, Vec3, units::rad};
use toml::Spanned as Sp;

use crate::raw::RawMachine;
use crate::{LoadError, LoadErrorKind};

/// Joint-space limits, the same for every slider.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// mm/s.
    pub velocity: f64,
    /// mm/s².
    pub acceleration: f64,
    /// mm/s³.
    pub jerk: f64,
}

/// Cartesian (tool-tip) limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianLimits {
    /// Maximum feed and rapid rate (mm/s).
    pub feed: f64,
    /// mm/s².
    pub acceleration: f64,
    /// mm/s³.
    pub jerk: f64,
    /// rad/s.
    pub angular_velocity: f64,
    /// rad/s².
    pub angular_acceleration: f64,
    /// rad/s³.
    pub angular_jerk: f64,
}

/// Planner settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerSettings {
    /// Corner tolerance for G64 without P (mm).
    pub blend_tolerance: f64,
    /// Sampling and verification period (s).
    pub servo_period: f64,
    /// Share (0, 1] of the acceleration limits the planner's envelope uses under its jerk
    /// filter, whose window shrinks with it (`planner::Config::accel_share`); `None`: the
    /// planner's default.
    pub accel_share: Option<f64>,
}

/// The servo drives (analog velocity mode).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// V at full scale (±).
    pub full_scale_voltage: f64,
    /// mm/s at full-scale voltage.
    pub full_scale_velocity: f64,
    /// First-order time constant (s).
    pub lag: f64,
}

/// The encoders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    /// mm per count.
    pub resolution: f64,
}

/// Position-loop gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// (mm/s) per mm of following error.
    pub kp: f64,
    /// (mm/s) per mm·s.
    pub ki: f64,
    /// Velocity feed-forward gain (1 = commanded velocity passed through).
    pub kvff: f64,
    /// Acceleration feed-forward (s): commanded acceleration × kaff is added to the velocity
    /// command, cancelling a first-order drive lag of the same time constant.
    pub kaff: f64,
}

/// The microcontroller and its analog chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mcu {
    /// Servo loop rate (Hz).
    pub servo_rate: u32,
    /// DAC resolution (bits).
    pub dac_bits: u32,
    /// DAC full scale (V).
    pub dac_reference: f64,
    /// Op-amp: V_out = (V_dac − offset)·gain.
    pub opamp_offset: f64,
    /// Op-amp gain.
    pub opamp_gain: f64,
    /// Following-error trip at rest (mm).
    pub following_error_at_rest: f64,
    /// Following-error trip at the joint velocity limit (mm); linear in between.
    pub following_error_at_speed: f64,
    /// Link silence before the MCU stops (s).
    pub link_watchdog: f64,
    /// Duration of a path-preserving stop from full speed (s).
    pub stop_time: f64,
    /// Motion kept queued on the MCU (s).
    pub buffer_ahead: f64,
    /// Telemetry frames per second.
    pub telemetry_rate: f64,
    /// Gains.
    pub pid: Pid,
}

/// One of the source paper's frame conventions (its eq. 10) and whether this machine keeps it.
#[derive(Debug, Clone, PartialEq)]
pub struct Convention {
    /// The condition, e.g. "S2 = 0".
    pub name: &'static str,
    /// Whether it holds (to 1e-9 mm).
    pub holds: bool,
    /// The values involved.
    pub detail: String,
}

/// Where in the file each joint's geometry is written, to write a calibrated file back.
#[derive(Debug, Clone, PartialEq)]
struct GeometrySpans {
    slider_zero: [Range<usize>; 6],
    platform_joint: [Range<usize>; 6],
    arm_length: [Range<usize>; 6],
}

/// A validated machine.
#[derive(Debug, Clone, PartialEq)]
pub struct Machine {
    /// The machine's name.
    pub name: String,
    /// Where it was loaded from (as given).
    pub file: String,
    /// Kinematics with geometry, per-pose limits and home.
    pub kinematics: Hexaglide,
    /// G54 origin in machine coordinates (mm).
    pub work_offset: Vec3,
    /// Joint limits.
    pub joint_limits: JointLimits,
    /// Cartesian limits.
    pub cartesian_limits: CartesianLimits,
    /// Planner settings.
    pub planner: PlannerSettings,
    /// Drives.
    pub drive: Drive,
    /// Encoders.
    pub encoder: Encoder,
    /// MCU.
    pub mcu: Mcu,
    text: String,
    spans: GeometrySpans,
}

impl Machine {
    /// Loads and validates a machine file.
    pub fn load(path: &Path) -> Result<Machine, LoadError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| LoadError::at(&file, "", 0..0, LoadErrorKind::Io(e.to_string())))?;
        Machine::from_toml(&text, &file)
    }

    /// Parses and validates machine-file text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Machine, LoadError> {
        let err = |span: Range<usize>, kind| LoadError::at(file, text, span, kind);
        let raw: RawMachine = toml::from_str(text).map_err(|e| {
            err(
                e.span().unwrap_or(0..0),
                LoadErrorKind::Syntax(e.message().to_string()),
            )
        })?;
        let v = Validator { file, text };

        if raw.kinematics.get_ref() != "hexaglide" {
            return Err(err(
                raw.kinematics.span(),
                LoadErrorKind::Syntax(format!(
                    "unknown kinematics `{}` (known: hexaglide)",
                    raw.kinematics.get_ref()
                )),
            ));
        }
        if raw.drive.mode.get_ref() != "analog-velocity" {
            return Err(err(
                raw.drive.mode.span(),
                LoadErrorKind::Syntax(format!(
                    "unknown drive mode `{}` (known: analog-velocity)",
                    raw.drive.mode.get_ref()
                )),
            ));
        }

        // Joints: ids 1…6, each once.
        let mut joints: [Option<&Sp<crate::raw::RawJoint>>; 6] = [None; 6];
        for j in raw.joints.get_ref() {
            let id = *j.get_ref().id.get_ref();
            if !(1..=6).contains(&id) {
                return Err(err(j.get_ref().id.span(), LoadErrorKind::JointId(id)));
            }
            let slot = &mut joints[(id - 1) as usize];
            if slot.is_some() {
                return Err(err(
                    j.get_ref().id.span(),
                    LoadErrorKind::DuplicateJoint(id as u8),
                ));
            }
            *slot = Some(j);
        }
        let mut arms = [ArmGeometry {
            s: Vec3::zeros(),
            b: Vec3::zeros(),
            l: 0.0,
            h: 0.0,
        }; 6];
        let mut travel = [(0.0, 0.0); 6];
        let mut spans = GeometrySpans {
            slider_zero: Default::default(),
            platform_joint: Default::default(),
            arm_length: Default::default(),
        };
        for (i, slot) in joints.iter().enumerate() {
            let Some(j) = slot else {
                return Err(err(
                    raw.joints.span(),
                    LoadErrorKind::MissingJoint(i as u8 + 1),
                ));
            };
            let j = j.get_ref();
            let h = *j.branch.get_ref();
            if h != -1 && h != 1 {
                return Err(err(j.branch.span(), LoadErrorKind::Branch(h)));
            }
            arms[i] = ArmGeometry {
                s: Vec3::from(v.finite3(&j.slider_zero, "slider_zero")?),
                b: Vec3::from(v.finite3(&j.platform_joint, "platform_joint")?),
                l: v.positive(&j.arm_length, "arm_length")?,
                h: h as f64,
            };
            travel[i] = v.range(&j.travel, "travel")?;
            spans.slider_zero[i] = j.slider_zero.span();
            spans.platform_joint[i] = j.platform_joint.span();
            spans.arm_length[i] = j.arm_length.span();
        }

        // Rails: ids 1…3, each once, two joints that name it back, −X (branch −1) slider first.
        let mut rails: [Option<(Arm, Arm, f64)>; 3] = [None; 3];
        for r in raw.rails.get_ref() {
            let r = r.get_ref();
            let id = *r.id.get_ref();
            if !(1..=3).contains(&id) {
                return Err(err(
                    r.id.span(),
                    LoadErrorKind::Rail(id, "rail ids are 1, 2 and 3"),
                ));
            }
            if rails[(id - 1) as usize].is_some() {
                return Err(err(r.id.span(), LoadErrorKind::Rail(id, "defined twice")));
            }
            let listed = *r.joints.get_ref();
            let mut pair = [Arm::ALL[0]; 2];
            for (k, &jid) in listed.iter().enumerate() {
                let Some(arm) = usize::try_from(jid - 1).ok().and_then(Arm::from_index) else {
                    return Err(err(r.joints.span(), LoadErrorKind::JointId(jid)));
                };
                let jr = joints[arm.index()]
                    .expect("all six joints exist here")
                    .get_ref();
                if *jr.rail.get_ref() != id {
                    return Err(err(
                        jr.rail.span(),
                        LoadErrorKind::RailMismatch {
                            joint: arm.number(),
                            rail: *jr.rail.get_ref(),
                            listed,
                        },
                    ));
                }
                pair[k] = arm;
            }
            if pair[0] == pair[1]
                || arms[pair[0].index()].h != -1.0
                || arms[pair[1].index()].h != 1.0
            {
                return Err(err(
                    r.joints.span(),
                    LoadErrorKind::Rail(
                        id,
                        "needs two joints: the −X slider (branch −1) first, then the +X slider (branch +1)",
                    ),
                ));
            }
            let min = v.non_negative(&r.min_carriage_distance, "min_carriage_distance")?;
            rails[(id - 1) as usize] = Some((pair[0], pair[1], min));
        }
        let mut rail_list = [(Arm::ALL[0], Arm::ALL[3], 0.0); 3];
        for (k, r) in rails.iter().enumerate() {
            match r {
                Some(r) => rail_list[k] = *r,
                None => {
                    return Err(err(
                        raw.rails.span(),
                        LoadErrorKind::Rail(k as i64 + 1, "missing"),
                    ));
                }
            }
        }
        // Every joint's rail must be listed by that rail.
        for (i, slot) in joints.iter().enumerate() {
            let j = slot.expect("all six joints exist here").get_ref();
            let rail = *j.rail.get_ref();
            let listed_here = (1..=3).contains(&rail) && {
                let (a, b, _) = rail_list[(rail - 1) as usize];
                a.index() == i || b.index() == i
            };
            if !listed_here {
                let listed = if (1..=3).contains(&rail) {
                    let (a, b, _) = rail_list[(rail - 1) as usize];
                    [a.number() as i64, b.number() as i64]
                } else {
                    [0, 0]
                };
                return Err(err(
                    j.rail.span(),
                    LoadErrorKind::RailMismatch {
                        joint: i as u8 + 1,
                        rail,
                        listed,
                    },
                ));
            }
        }

        let s = &raw.singularity;
        let c = &raw.cones;
        let limits = Limits {
            travel,
            rails: rail_list,
            spherical_cone: rad(v.in_range(&c.spherical, "spherical", 0.0, 90.0)?),
            universal_cone: rad(v.in_range(&c.universal, "universal", 0.0, 90.0)?),
            min_margin: v.in_range(&s.min_type1_margin, "min_type1_margin", 0.0, 1.0)?,
            max_condition: v.positive(&s.max_condition, "max_condition")?,
            condition_length: v.positive(&s.condition_length, "condition_length")?,
        };

        let hp = v.finite6(&raw.home.pose, "pose")?;
        let home = Pose::from_mm_deg(hp);
        let kinematics = Hexaglide::new(Geometry { arms }, limits, home)
            .map_err(|e| err(raw.home.pose.span(), LoadErrorKind::HomeUnreachable(e)))?;
        let violations = kinematics.check_pose(&home);
        if !violations.is_empty() {
            return Err(err(
                raw.home.pose.span(),
                LoadErrorKind::HomeViolates(violations),
            ));
        }

        let jl = &raw.limits.joint;
        let cl = &raw.limits.cartesian;
        let m = &raw.mcu;
        let servo_rate = v.count(&m.servo_rate, "servo_rate", 100, 100_000)?;
        let dac_bits = v.count(&m.dac_bits, "dac_bits", 8, 16)?;
        Ok(Machine {
            name: raw.name,
            file: file.to_string(),
            kinematics,
            work_offset: Vec3::from(v.finite3(&raw.work_offset.g54, "g54")?),
            joint_limits: JointLimits {
                velocity: v.positive(&jl.velocity, "velocity")?,
                acceleration: v.positive(&jl.acceleration, "acceleration")?,
                jerk: v.positive(&jl.jerk, "jerk")?,
            },
            cartesian_limits: CartesianLimits {
                feed: v.positive(&cl.feed, "feed")? / 60.0,
                acceleration: v.positive(&cl.acceleration, "acceleration")?,
                jerk: v.positive(&cl.jerk, "jerk")?,
                angular_velocity: rad(v.positive(&cl.angular_velocity, "angular_velocity")?),
                angular_acceleration: rad(
                    v.positive(&cl.angular_acceleration, "angular_acceleration")?
                ),
                angular_jerk: rad(v.positive(&cl.angular_jerk, "angular_jerk")?),
            },
            planner: PlannerSettings {
                blend_tolerance: v.positive(&raw.planner.blend_tolerance, "blend_tolerance")?,
                servo_period: v.in_range(&raw.planner.servo_period, "servo_period", 1e-5, 0.1)?,
                accel_share: match &raw.planner.accel_share {
                    Some(k) => Some(v.in_range(k, "accel_share", 0.0, 1.0)?),
                    None => None,
                },
            },
            drive: Drive {
                full_scale_voltage: v
                    .positive(&raw.drive.full_scale_voltage, "full_scale_voltage")?,
                full_scale_velocity: v
                    .positive(&raw.drive.full_scale_velocity, "full_scale_velocity")?,
                lag: v.non_negative(&raw.drive.lag, "lag")?,
            },
            encoder: Encoder {
                resolution: v.positive(&raw.encoder.resolution, "resolution")?,
            },
            mcu: Mcu {
                servo_rate,
                dac_bits,
                dac_reference: v.positive(&m.dac_reference, "dac_reference")?,
                opamp_offset: v.finite(&m.opamp_offset, "opamp_offset")?,
                opamp_gain: v.positive(&m.opamp_gain, "opamp_gain")?,
                following_error_at_rest: v
                    .positive(&m.following_error_at_rest, "following_error_at_rest")?,
                following_error_at_speed: v
                    .positive(&m.following_error_at_speed, "following_error_at_speed")?,
                link_watchdog: v.in_range(&m.link_watchdog, "link_watchdog", 0.0, 65.0)?,
                stop_time: v.in_range(&m.stop_time, "stop_time", 0.0, 65.0)?,
                buffer_ahead: v.positive(&m.buffer_ahead, "buffer_ahead")?,
                telemetry_rate: v.in_range(
                    &m.telemetry_rate,
                    "telemetry_rate",
                    0.0,
                    servo_rate as f64,
                )?,
                pid: Pid {
                    kp: v.non_negative(&m.pid.kp, "kp")?,
                    ki: v.non_negative(&m.pid.ki, "ki")?,
                    kvff: v.non_negative(&m.pid.kvff, "kvff")?,
                    kaff: v.non_negative(&m.pid.kaff, "kaff")?,
                },
            },
            text: text.to_string(),
            spans,
        })
    }

    /// The geometry D.
    pub fn geometry(&self) -> &Geometry {
        self.kinematics.geometry()
    }

    /// The machine file's text as loaded.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The source paper's frame conventions (its eq. 10, as DESIGN.md §2 reads it): S2 = 0,
    /// S3z = 0, B2z = B3z = B5z, B2y = B5y. Information only: a machine need not keep them.
    pub fn frame_conventions(&self) -> Vec<Convention> {
        let a = &self.geometry().arms;
        let eq = |x: f64, y: f64| (x - y).abs() <= 1e-9;
        let s2 = a[1].s;
        vec![
            Convention {
                name: "S2 = 0",
                holds: s2.iter().all(|&v| eq(v, 0.0)),
                detail: format!("S2 = ({}, {}, {})", s2.x, s2.y, s2.z),
            },
            Convention {
                name: "S3z = 0",
                holds: eq(a[2].s.z, 0.0),
                detail: format!("S3z = {}", a[2].s.z),
            },
            Convention {
                name: "B2z = B3z = B5z",
                holds: eq(a[1].b.z, a[2].b.z) && eq(a[2].b.z, a[4].b.z),
                detail: format!("B2z = {}, B3z = {}, B5z = {}", a[1].b.z, a[2].b.z, a[4].b.z),
            },
            Convention {
                name: "B2y = B5y",
                holds: eq(a[1].b.y, a[4].b.y),
                detail: format!("B2y = {}, B5y = {}", a[1].b.y, a[4].b.y),
            },
        ]
    }

    /// This machine file's text with its 42 geometric parameters replaced by `geometry`'s,
    /// everything else (comments, order, other values) untouched.
    pub fn toml_with_geometry(&self, geometry: &Geometry) -> String {
        let mut edits: Vec<(Range<usize>, String)> = Vec::new();
        let v3 = |v: &Vec3| format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z));
        for i in 0..6 {
            let a = &geometry.arms[i];
            edits.push((self.spans.slider_zero[i].clone(), v3(&a.s)));
            edits.push((self.spans.platform_joint[i].clone(), v3(&a.b)));
            edits.push((self.spans.arm_length[i].clone(), num(a.l)));
        }
        edits.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
        let mut out = self.text.clone();
        for (r, s) in edits {
            out.replace_range(r, &s);
        }
        out
    }
}

/// A number as TOML: shortest round-trip form, always with a decimal point.
fn num(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

/// Value checks that point at the value.
struct Validator<'a> {
    file: &'a str,
    text: &'a str,
}

impl Validator<'_> {
    fn fail<T>(&self, span: Range<usize>, kind: LoadErrorKind) -> Result<T, LoadError> {
        Err(LoadError::at(self.file, self.text, span, kind))
    }

    fn count(&self, v: &Sp<u32>, key: &'static str, lo: u32, hi: u32) -> Result<u32, LoadError> {
        let x = *v.get_ref();
        if (lo..=hi).contains(&x) {
            Ok(x)
        } else {
            let (value, lo, hi) = (x as f64, lo as f64, hi as f64);
            self.fail(v.span(), LoadErrorKind::OutOfRange { key, value, lo, hi })
        }
    }

    fn finite(&self, v: &Sp<f64>, key: &'static str) -> Result<f64, LoadError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            self.fail(v.span(), LoadErrorKind::NotFinite(key))
        }
    }

    fn positive(&self, v: &Sp<f64>, key: &'static str) -> Result<f64, LoadError> {
        let x = self.finite(v, key)?;
        if x > 0.0 {
            Ok(x)
        } else {
            self.fail(v.span(), LoadErrorKind::NonPositive { key, value: x })
        }
    }

    fn non_negative(&self, v: &Sp<f64>, key: &'static str) -> Result<f64, LoadError> {
        let x = self.finite(v, key)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            self.fail(
                v.span(),
                LoadErrorKind::OutOfRange {
                    key,
                    value: x,
                    lo: 0.0,
                    hi: f64::INFINITY,
                },
            )
        }
    }

    fn in_range(&self, v: &Sp<f64>, key: &'static str, lo: f64, hi: f64) -> Result<f64, LoadError> {
        let x = self.finite(v, key)?;
        if x > lo && x <= hi {
            Ok(x)
        } else {
            self.fail(
                v.span(),
                LoadErrorKind::OutOfRange {
                    key,
                    value: x,
                    lo,
                    hi,
                },
            )
        }
    }

    fn finite_n<const N: usize>(
        &self,
        v: &Sp<[f64; N]>,
        key: &'static str,
    ) -> Result<[f64; N], LoadError> {
        let a = *v.get_ref();
        if a.iter().all(|x| x.is_finite()) {
            Ok(a)
        } else {
            self.fail(v.span(), LoadErrorKind::NotFinite(key))
        }
    }

    fn finite3(&self, v: &Sp<[f64; 3]>, key: &'static str) -> Result<[f64; 3], LoadError> {
        self.finite_n(v, key)
    }

    fn finite6(&self, v: &Sp<[f64; 6]>, key: &'static str) -> Result<[f64; 6], LoadError> {
        self.finite_n(v, key)
    }

    fn range(&self, v: &Sp<[f64; 2]>, key: &'static str) -> Result<(f64, f64), LoadError> {
        let [min, max] = self.finite_n(v, key)?;
        if min < max {
            Ok((min, max))
        } else {
            self.fail(v.span(), LoadErrorKind::Range { key, min, max })
        }
    }
}
