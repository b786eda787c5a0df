//! The machine file as written: serde structs mirroring the TOML, every value with its span.
//!
//! `deny_unknown_fields` everywhere: a misspelt key is an error, never silently ignored.

use serde::Deserialize;
use toml::Spanned as Sp;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMachine {
    pub name: String,
    pub kinematics: Sp<String>,
    pub home: RawHome,
    pub work_offset: RawWorkOffset,
    #[serde(rename = "rail")]
    pub rails: Sp<Vec<Sp<RawRail>>>,
    #[serde(rename = "joint")]
    pub joints: Sp<Vec<Sp<RawJoint>>>,
    pub cones: RawCones,
    pub singularity: RawSingularity,
    pub limits: RawLimits,
    pub planner: RawPlanner,
    pub drive: RawDrive,
    pub encoder: RawEncoder,
    pub mcu: RawMcu,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHome {
    pub pose: Sp<[f64; 6]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWorkOffset {
    pub g54: Sp<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRail {
    pub id: Sp<i64>,
    pub joints: Sp<[i64; 2]>,
    pub min_carriage_distance: Sp<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawJoint {
    pub id: Sp<i64>,
    pub rail: Sp<i64>,
    pub branch: Sp<i64>,
    pub slider_zero: Sp<[f64; 3]>,
    pub platform_joint: Sp<[f64; 3]>,
    pub arm_length: Sp<f64>,
    pub travel: Sp<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCones {
    pub spherical: Sp<f64>,
    pub universal: Sp<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSingularity {
    pub min_type1_margin: Sp<f64>,
    pub max_condition: Sp<f64>,
    pub condition_length: Sp<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLimits {
    pub joint: RawJointLimits,
    pub cartesian: RawCartesianLimits,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawJointLimits {
    pub velocity: Sp<f64>,
    pub acceleration: Sp<f64>,
    pub jerk: Sp<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCartesianLimits {
    pub feed: Sp<f64>,
    pub acceleration: Sp<f64>,
    pub jerk: Sp<f64>,
    pub angular_velocity: Sp<f64>,
    pub angular_acceleration: Sp<f64>,
    pub angular_jerk: Sp<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPlanner {
    pub blend_tolerance: Sp<f64>,
    pub servo_period: Sp<f64>,
    #[serde(default)]
    pub accel_share: Option<Sp<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDrive {
    pub mode: Sp<String>,
    pub full_scale_voltage: Sp<f64>,
    pub full_scale_velocity: Sp<f64>,
    pub lag: Sp<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEncoder {
    pub resolution: Sp<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMcu {
    pub servo_rate: Sp<u32>,
    pub dac_bits: Sp<u32>,
    pub dac_reference: Sp<f64>,
    pub opamp_offset: Sp<f64>,
    pub opamp_gain: Sp<f64>,
    pub following_error_at_rest: Sp<f64>,
    pub following_error_at_speed: Sp<f64>,
    pub link_watchdog: Sp<f64>,
    pub stop_time: Sp<f64>,
    pub buffer_ahead: Sp<f64>,
    pub telemetry_rate: Sp<f64>,
    pub pid: RawPid,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPid {
    pub kp: Sp<f64>,
    pub ki: Sp<f64>,
    pub kvff: Sp<f64>,
    pub kaff: Sp<f64>,
}
