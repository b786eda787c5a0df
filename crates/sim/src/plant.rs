//! One axis of the machine: DAC code → op-amp → velocity-mode drive → slider
//! → encoder, plus its travel-end limit switches.
//!
//! Owns the model: V_dac = code·Vref/2^bits; V_out = (V_dac − 1.65)·20/3.3
//! (+ offset error), saturated at ±10 V; the drive's velocity follows
//! v_cmd = V_out·600/10 mm/s through a first-order lag τ, solved exactly over
//! a step h with the input held (zero-order hold):
//! v⁺ = v_c + (v − v_c)·e^(−h/τ), x⁺ = x + v_c·h + (v − v_c)·τ·(1 − e^(−h/τ)).
//! A disabled drive commands 0 (it brakes through the same lag). A stuck
//! axis does not move. The encoder reads floor(x / resolution) + glitch.

use crate::config::{PlantOptions, SimConfig};

/// State of one simulated axis.
#[derive(Debug, Clone)]
pub struct AxisPlant {
    /// Slider position, mm.
    pub x_mm: f64,
    /// Slider velocity, mm/s.
    pub v_mm_s: f64,
    /// Mechanically blocked: does not move.
    pub stuck: bool,
    /// Counts added to the encoder reading (a glitch or miscount).
    pub glitch_counts: i64,
    /// Drive reports a fault.
    pub drive_fault: bool,
    /// Imperfections.
    pub options: PlantOptions,
    volts_per_code: f64,
    decay: f64,
    gain_x: f64,
}

impl AxisPlant {
    /// An axis at rest at `x_mm`.
    pub fn new(cfg: &SimConfig, x_mm: f64, options: PlantOptions) -> Self {
        let h = 1.0 / cfg.servo_hz as f64;
        let decay = (-h / cfg.drive_lag_s).exp();
        AxisPlant {
            x_mm,
            v_mm_s: 0.0,
            stuck: false,
            glitch_counts: 0,
            drive_fault: false,
            options,
            volts_per_code: cfg.dac_vref / (1u64 << cfg.dac_bits) as f64,
            decay,
            gain_x: cfg.drive_lag_s * (1.0 - decay),
        }
    }

    /// Drive input voltage for a DAC code.
    pub fn drive_volts(&self, cfg: &SimConfig, code: u16) -> f64 {
        let v_dac = code as f64 * self.volts_per_code;
        let v = (v_dac - cfg.opamp_offset) * cfg.opamp_gain + self.options.offset_volts;
        v.clamp(-cfg.drive_full_volts, cfg.drive_full_volts)
    }

    /// Advances one servo period `h` with `code` at the drive (if `enabled`);
    /// `noise` is a standard-normal sample (used if the option is set).
    pub fn step(&mut self, cfg: &SimConfig, code: u16, enabled: bool, noise: f64, h: f64) {
        if self.stuck {
            self.v_mm_s = 0.0;
            return;
        }
        let mut vc = if enabled && !self.drive_fault {
            self.drive_volts(cfg, code) * cfg.drive_full_mm_s / cfg.drive_full_volts
        } else {
            0.0
        };
        let o = &self.options;
        if enabled {
            vc += o.disturbance_mm_s + o.velocity_noise_mm_s * noise;
        }
        if o.friction_mm_s > 0.0 {
            // Friction only slows: it never reverses the commanded motion.
            vc = if vc > 0.0 {
                (vc - o.friction_mm_s).max(0.0)
            } else {
                (vc + o.friction_mm_s).min(0.0)
            };
        }
        let dv = self.v_mm_s - vc;
        self.x_mm += vc * h + dv * self.gain_x;
        self.v_mm_s = vc + dv * self.decay;
    }

    /// Encoder reading, counts (64-bit; the board truncates to the 16-bit counter).
    pub fn encoder(&self, cfg: &SimConfig) -> i64 {
        (self.x_mm / cfg.encoder_mm).floor() as i64 + self.glitch_counts
    }

    /// A travel-end switch is open.
    pub fn at_limit(&self, cfg: &SimConfig) -> bool {
        self.x_mm <= cfg.travel_mm.0 || self.x_mm >= cfg.travel_mm.1
    }
}
