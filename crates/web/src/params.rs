//! The parameter panel: the MCU core's per-axis values that `SetParam` changes while it runs,
//! in the page's units, with the host's own range checks.
//!
//! Owns the conversion between page units (mm, mm/s) and the MCU's (counts, counts/s) and the
//! ranges a change must respect. They are checked here, before sending: a `SetParam` the MCU
//! refuses during a job would end the job, so the host never sends one it would refuse.

use protocol::{AxisConfig, Param};
use serde::Serialize;

/// One parameter.
#[derive(Debug, Clone, Copy)]
pub struct Def {
    /// API name.
    pub name: &'static str,
    /// Label on the page.
    pub label: &'static str,
    /// Unit on the page.
    pub unit: &'static str,
    /// The MCU's parameter.
    pub param: Param,
    /// Value in mm on the page, counts on the MCU.
    pub length: bool,
}

/// Every parameter, in panel order.
pub const DEFS: [Def; 9] = [
    def("kp", "Kp", "1/s", Param::Kp, false),
    def("ki", "Ki", "1/s²", Param::Ki, false),
    def("kvff", "Kvff", "", Param::Kvff, false),
    def("kaff", "Kaff", "s", Param::Kaff, false),
    def("ferror_min", "F.err at rest", "mm", Param::FerrorMin, true),
    def("ferror_max", "F.err at speed", "mm", Param::FerrorMax, true),
    def("v_max", "Max speed", "mm/s", Param::VMax, true),
    def("min_pos", "Soft limit −", "mm", Param::MinPos, true),
    def("max_pos", "Soft limit +", "mm", Param::MaxPos, true),
];

const fn def(
    name: &'static str,
    label: &'static str,
    unit: &'static str,
    param: Param,
    length: bool,
) -> Def {
    Def {
        name,
        label,
        unit,
        param,
        length,
    }
}

/// The definition named `name`.
pub fn find(name: &str) -> Option<&'static Def> {
    DEFS.iter().find(|d| d.name == name)
}

/// The MCU's value of `d` in `cfg` (MCU units).
fn raw(cfg: &AxisConfig, d: &Def) -> f64 {
    match d.param {
        Param::Kp => cfg.kp as f64,
        Param::Ki => cfg.ki as f64,
        Param::Kvff => cfg.kvff as f64,
        Param::Kaff => cfg.kaff as f64,
        Param::FerrorMin => cfg.ferror_min as f64,
        Param::FerrorMax => cfg.ferror_max as f64,
        Param::VMax => cfg.v_max as f64,
        Param::MinPos => cfg.min_pos as f64,
        Param::MaxPos => cfg.max_pos as f64,
    }
}

/// One row of the panel.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// API name.
    pub name: &'static str,
    /// Label.
    pub label: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Value per axis.
    pub values: Vec<f64>,
}

/// The parameter object of `docs/web.md`.
#[derive(Debug, Clone, Serialize)]
pub struct Panel {
    /// Rows.
    pub params: Vec<Row>,
}

/// The panel for the axes `axes` (`mm_per_count` converts lengths).
pub fn panel(axes: &[AxisConfig], mm_per_count: f64) -> Panel {
    Panel {
        params: DEFS
            .iter()
            .map(|d| Row {
                name: d.name,
                label: d.label,
                unit: d.unit,
                values: axes
                    .iter()
                    .map(|a| {
                        let v = raw(a, d);
                        if d.length { v * mm_per_count } else { v }
                    })
                    .collect(),
            })
            .collect(),
    }
}

/// The MCU value for setting `d` to `value` (page units) on an axis configured `cfg` whose
/// slider travels `travel` (mm), or why not.
pub fn to_mcu(
    d: &Def,
    value: f64,
    cfg: &AxisConfig,
    travel: (f64, f64),
    mm_per_count: f64,
) -> Result<f32, String> {
    if !value.is_finite() {
        return Err(format!("{}: {value} is not a number", d.name));
    }
    let counts = value / mm_per_count;
    let bad = |range: &str| Err(format!("{} = {value} {}: must be {range}", d.name, d.unit));
    match d.param {
        Param::Kp | Param::Ki | Param::Kvff | Param::Kaff => {
            if !(0.0..=1.0e6).contains(&value) {
                return bad("within 0 … 1e6");
            }
            Ok(value as f32)
        }
        Param::FerrorMin | Param::FerrorMax => {
            if !(value > 0.0 && value <= 100.0) {
                return bad("> 0 and ≤ 100 mm");
            }
            Ok(counts.round() as f32)
        }
        Param::VMax => {
            if !(value > 0.0 && counts < 4.0e9) {
                return bad("> 0");
            }
            Ok(counts.round() as f32)
        }
        Param::MinPos => {
            if value < travel.0 || counts.round() >= cfg.max_pos as f64 {
                return bad(&format!(
                    "≥ the travel {:.1} mm and below the upper soft limit {:.3} mm",
                    travel.0,
                    cfg.max_pos as f64 * mm_per_count
                ));
            }
            Ok(counts.round() as f32)
        }
        Param::MaxPos => {
            if value > travel.1 || counts.round() <= cfg.min_pos as f64 {
                return bad(&format!(
                    "≤ the travel {:.1} mm and above the lower soft limit {:.3} mm",
                    travel.1,
                    cfg.min_pos as f64 * mm_per_count
                ));
            }
            Ok(counts.round() as f32)
        }
    }
}

/// Writes an accepted MCU value into the host's copy of the configuration.
pub fn apply(cfg: &mut AxisConfig, d: &Def, v: f32) {
    match d.param {
        Param::Kp => cfg.kp = v,
        Param::Ki => cfg.ki = v,
        Param::Kvff => cfg.kvff = v,
        Param::Kaff => cfg.kaff = v,
        Param::FerrorMin => cfg.ferror_min = v as u32,
        Param::FerrorMax => cfg.ferror_max = v as u32,
        Param::VMax => cfg.v_max = v as u32,
        Param::MinPos => cfg.min_pos = v as i32,
        Param::MaxPos => cfg.max_pos = v as i32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn page_units_round_trip_and_ranges_hold() {
        let m = machine::default_machine();
        let (_, axes) = controller::hardware::mcu_config(&m);
        let mpc = m.encoder.resolution;
        let p = panel(&axes, mpc);
        assert_eq!(p.params.len(), DEFS.len());
        let vmax = p.params.iter().find(|r| r.name == "v_max").unwrap();
        assert!((vmax.values[0] - m.joint_limits.velocity).abs() < 1e-3);
        let travel = m.kinematics.limits().travel[0];
        let d = find("max_pos").unwrap();
        let mut cfg = axes[0];
        let v = to_mcu(d, 1000.0, &cfg, travel, mpc).unwrap();
        apply(&mut cfg, d, v);
        assert!((cfg.max_pos as f64 * mpc - 1000.0).abs() < 1e-6);
        assert!(to_mcu(d, travel.1 + 1.0, &cfg, travel, mpc).is_err());
        assert!(to_mcu(d, cfg.min_pos as f64 * mpc, &cfg, travel, mpc).is_err());
        assert!(to_mcu(find("kp").unwrap(), -1.0, &cfg, travel, mpc).is_err());
        assert!(to_mcu(find("kp").unwrap(), f64::NAN, &cfg, travel, mpc).is_err());
        assert!(find("nope").is_none());
    }
}
