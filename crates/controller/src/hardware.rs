//! Machine-file data as the hardware sees it: the MCU's configuration messages and the
//! simulator's plant, both from one `machine::Machine`, so no drive, encoder or gain number
//! lives in code.
//!
//! Units change here: mm → encoder counts, s → MCU ticks. The simulator's MCU clock runs at
//! `sim::SimConfig::TICK_HZ`; a real board reports its own rate in `Identity`.

use machine::Machine;
use protocol::{AxisConfig, Config, MAX_AXES, Msg, PerAxis};
use sim::SimConfig;

use crate::link::{Link, Session, SessionError};

/// Which step of [`bring_up`] failed, and why.
#[derive(Debug, thiserror::Error)]
#[error("{stage} the MCU: {source}")]
pub struct BringUpError {
    /// "connecting to", "configuring" or "homing".
    pub stage: &'static str,
    /// The session's error.
    pub source: SessionError,
}

/// Connects to, configures and homes the MCU behind `session`; returns its tick rate (Hz).
/// The encoders are incremental, so homing declares the sliders to stand at the machine
/// file's home joints (the simulator powers on there).
pub fn bring_up<L: Link>(session: &mut Session<L>, m: &Machine) -> Result<u32, BringUpError> {
    let at = |stage| move |source| BringUpError { stage, source };
    let id = session.connect(2_000_000).map_err(at("connecting to"))?;
    // A fault latched before this session (a host that died mid-job: LinkLost) would refuse
    // the configuration; a new session starts by clearing it (the MCU refuses while its
    // e-stop input is active, and that refusal is the error reported).
    if session
        .latest()
        .is_some_and(|t| matches!(t.state, protocol::State::Faulted))
    {
        session.send(Msg::ClearFault);
        session
            .pump_until(2_000_000, "clearing the fault", Session::settled)
            .map_err(at("clearing the fault latched in"))?;
    }
    let (cfg, axes) = mcu_config(m);
    session
        .configure(cfg, &axes, 2_000_000)
        .map_err(at("configuring"))?;
    let counts: Vec<i32> = m
        .kinematics
        .home_joints()
        .iter()
        .map(|q| (q / m.encoder.resolution).round() as i32)
        .collect();
    session.send(Msg::SetPosition(PerAxis::from_slice(&counts)));
    session
        .pump_until(1_000_000, "homing", Session::settled)
        .map_err(at("homing"))?;
    Ok(id.tick_hz)
}

/// The simulator for `machine`, its sliders powered on at the home joints.
pub fn sim_config(machine: &Machine) -> SimConfig {
    let home = machine.kinematics.home_joints();
    let travel = machine.kinematics.limits().travel;
    let mut start = [0.0; MAX_AXES];
    for (i, s) in start.iter_mut().enumerate().take(6) {
        *s = home[i];
    }
    SimConfig {
        axes: 6,
        servo_hz: machine.mcu.servo_rate,
        drive_full_volts: machine.drive.full_scale_voltage,
        drive_full_mm_s: machine.drive.full_scale_velocity,
        drive_lag_s: machine.drive.lag,
        encoder_mm: machine.encoder.resolution,
        dac_bits: machine.mcu.dac_bits,
        dac_vref: machine.mcu.dac_reference,
        opamp_offset: machine.mcu.opamp_offset,
        opamp_gain: machine.mcu.opamp_gain,
        // One pair of limit switches for all rails: the tightest travel of any slider.
        travel_mm: (
            travel.iter().map(|t| t.0).fold(f64::NEG_INFINITY, f64::max),
            travel.iter().map(|t| t.1).fold(f64::INFINITY, f64::min),
        ),
        v_max_mm_s: machine.joint_limits.velocity,
        a_max_mm_s2: machine.joint_limits.acceleration,
        jerk_max_mm_s3: machine.joint_limits.jerk,
        start_mm: start,
        ..SimConfig::default()
    }
}

/// The MCU configuration for `machine` (global and per axis).
pub fn mcu_config(machine: &Machine) -> (Config, Vec<AxisConfig>) {
    let m = &machine.mcu;
    let cpm = 1.0 / machine.encoder.resolution;
    let counts = |mm: f64| (mm * cpm).round() as i32;
    let cfg = Config {
        axes: 6,
        watchdog_ms: (m.link_watchdog * 1000.0)
            .round()
            .clamp(1.0, u16::MAX as f64) as u16,
        stop_ms: (m.stop_time * 1000.0).round().clamp(1.0, u16::MAX as f64) as u16,
        telemetry_every: ((m.servo_rate as f64 / m.telemetry_rate).round().max(1.0)) as u16,
    };
    // Soft limits 5 mm inside the travel: the limit switches sit at its ends.
    let axes = machine
        .kinematics
        .limits()
        .travel
        .iter()
        .map(|&(lo, hi)| AxisConfig {
            kp: m.pid.kp as f32,
            ki: m.pid.ki as f32,
            kvff: m.pid.kvff as f32,
            kaff: m.pid.kaff as f32,
            counts_per_volt: (machine.drive.full_scale_velocity / machine.drive.full_scale_voltage
                * cpm) as f32,
            dac_mid: 1 << (m.dac_bits - 1),
            min_pos: counts(lo + 5.0),
            max_pos: counts(hi - 5.0),
            v_max: (machine.joint_limits.velocity * cpm).round() as u32,
            ferror_min: (m.following_error_at_rest * cpm).round() as u32,
            ferror_max: (m.following_error_at_speed * cpm).round() as u32,
        })
        .collect();
    (cfg, axes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_machine_matches_the_simulators_own_defaults() {
        // The simulator's defaults were tuned for the design's default machine; the machine
        // file must say the same, so that the numbers come from one place.
        let m = machine::default_machine();
        let sim = sim_config(&m);
        let d = SimConfig::default();
        assert_eq!((sim.servo_hz, sim.dac_bits), (d.servo_hz, d.dac_bits));
        assert_eq!(sim.travel_mm, d.travel_mm);
        assert!((sim.drive_lag_s - d.drive_lag_s).abs() < 1e-12);
        assert!((sim.opamp_gain - d.opamp_gain).abs() < 1e-9);
        let (cfg, axes) = mcu_config(&m);
        let (dcfg, daxes) = d.link_config();
        assert_eq!(cfg.watchdog_ms, dcfg.watchdog_ms);
        assert_eq!(cfg.stop_ms, dcfg.stop_ms);
        let (a, b) = (axes[0], daxes[0]);
        assert!(
            (a.kp - b.kp).abs() < 1e-3 && (a.ki - b.ki).abs() < 1e-2,
            "{a:?} vs {b:?}"
        );
        assert_eq!(
            (a.kvff, a.dac_mid, a.min_pos, a.max_pos),
            (b.kvff, b.dac_mid, b.min_pos, b.max_pos)
        );
        assert_eq!(
            (a.v_max, a.ferror_min, a.ferror_max),
            (b.v_max, b.ferror_min, b.ferror_max)
        );
        assert!((a.counts_per_volt - b.counts_per_volt).abs() < 1e-3);
    }
}
