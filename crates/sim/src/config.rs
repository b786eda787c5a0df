//! Simulator configuration: plain numbers, with `Default` the default machine
//! of DESIGN.md §3 (the lead maps machine-file data onto this struct).
//!
//! Owns the plant parameters and the MCU configuration a host should send for
//! them (`link_config`): gains tuned for the drive model, limits in counts.

use protocol::{AxisConfig, Config, MAX_AXES};

/// Optional imperfections of each axis (all zero by default).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantOptions {
    /// Coulomb friction as a velocity loss at the drive, mm/s (opposes motion).
    pub friction_mm_s: f64,
    /// Constant disturbance as a velocity offset at the drive, mm/s.
    pub disturbance_mm_s: f64,
    /// Standard deviation of white velocity noise at the drive, mm/s.
    pub velocity_noise_mm_s: f64,
    /// Op-amp offset error at the drive input, volts.
    pub offset_volts: f64,
}

/// Everything the simulator needs.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Axes simulated (1..=6).
    pub axes: usize,
    /// Servo rate, Hz (5 kHz).
    pub servo_hz: u32,
    /// Drive input for full speed, volts (±10 V).
    pub drive_full_volts: f64,
    /// Speed at full input, mm/s (600).
    pub drive_full_mm_s: f64,
    /// First-order lag of the drive's velocity response, s (2 ms).
    pub drive_lag_s: f64,
    /// Encoder resolution, mm per count (1 µm).
    pub encoder_mm: f64,
    /// DAC bits (12) and reference, volts (3.3).
    pub dac_bits: u32,
    /// DAC reference voltage.
    pub dac_vref: f64,
    /// Op-amp: V_out = (V_dac − offset)·gain (1.65 V, 20/3.3).
    pub opamp_offset: f64,
    /// Op-amp gain.
    pub opamp_gain: f64,
    /// Slider travel (limit switches at the ends), mm.
    pub travel_mm: (f64, f64),
    /// Joint velocity limit, mm/s.
    pub v_max_mm_s: f64,
    /// Joint acceleration limit, mm/s².
    pub a_max_mm_s2: f64,
    /// Joint jerk limit, mm/s³.
    pub jerk_max_mm_s3: f64,
    /// Slider positions at power-on, mm.
    pub start_mm: [f64; MAX_AXES],
    /// Imperfections per axis.
    pub options: [PlantOptions; MAX_AXES],
    /// One-way link latency, µs.
    pub link_latency_us: u64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            axes: 6,
            servo_hz: 5000,
            drive_full_volts: 10.0,
            drive_full_mm_s: 600.0,
            drive_lag_s: 0.002,
            encoder_mm: 0.001,
            dac_bits: 12,
            dac_vref: 3.3,
            opamp_offset: 1.65,
            opamp_gain: 20.0 / 3.3,
            travel_mm: (-1300.0, 1300.0),
            v_max_mm_s: 500.0,
            a_max_mm_s2: 5000.0,
            jerk_max_mm_s3: 100_000.0,
            // DESIGN.md §3 home joints.
            start_mm: [-864.2, -853.7, -783.8, 864.2, 853.7, 783.8],
            options: [PlantOptions::default(); MAX_AXES],
            link_latency_us: 500,
        }
    }
}

impl SimConfig {
    /// MCU clock rate of the simulator: 1 tick = 1 µs.
    pub const TICK_HZ: u32 = 1_000_000;

    /// Clock ticks per servo period.
    pub fn servo_period(&self) -> u32 {
        Self::TICK_HZ / self.servo_hz
    }

    /// Counts per mm.
    pub fn counts_per_mm(&self) -> f64 {
        1.0 / self.encoder_mm
    }

    /// mm → encoder counts (nearest).
    pub fn counts(&self, mm: f64) -> i32 {
        (mm * self.counts_per_mm()).round() as i32
    }

    /// The configuration a host sends for this machine: stop in 200 ms
    /// (v·T/2 = 50 mm from 500 mm/s; a = 2v/T = 5000 mm/s² meets the joint
    /// limit), watchdog 100 ms, telemetry every 10 ms; per axis a P gain of
    /// 1/(5·lag) (well damped against the 2 ms drive lag: s(τs+1) + kp),
    /// ki = kp²/10, kvff = 1, kaff = lag (cancels the lag's first-order
    /// error τ·a), following-error limit 0.1 mm at rest to 1 mm at v_max.
    pub fn link_config(&self) -> (Config, Vec<AxisConfig>) {
        let cfg = Config {
            axes: self.axes as u8,
            watchdog_ms: 100,
            stop_ms: 200,
            telemetry_every: (self.servo_hz / 100).max(1) as u16,
        };
        let kp = (1.0 / (5.0 * self.drive_lag_s)) as f32;
        let cpm = self.counts_per_mm();
        let axis = AxisConfig {
            kp,
            ki: kp * kp / 10.0,
            kvff: 1.0,
            kaff: self.drive_lag_s as f32,
            counts_per_volt: (self.drive_full_mm_s / self.drive_full_volts * cpm) as f32,
            dac_mid: 1 << (self.dac_bits - 1),
            min_pos: self.counts(self.travel_mm.0 + 5.0),
            max_pos: self.counts(self.travel_mm.1 - 5.0),
            v_max: (self.v_max_mm_s * cpm) as u32,
            ferror_min: (0.1 * cpm) as u32,
            ferror_max: (1.0 * cpm) as u32,
        };
        (cfg, vec![axis; self.axes])
    }
}
