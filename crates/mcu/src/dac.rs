//! DAC codes and the op-amp mapping from a velocity command to a code.
//!
//! Owns the mapping V_out = (V_dac − 1.65 V)·20/3.3 (DESIGN.md §3) for a
//! 12-bit DAC with V_dac = code·3.3 V/4096, so code = mid + V_out·4096/20 and
//! one code is 4.88 mV ≈ 0.29 mm/s at 600 mm/s per 10 V. Code 0 is −10 V,
//! full reverse: the safe value is [`DacCode::MID`], never 0.

/// A 12-bit DAC code (0…4095).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct DacCode(pub u16);

impl DacCode {
    /// 0 V at the drive (1.65 V at the DAC): the value for boot, reset, faults.
    pub const MID: DacCode = DacCode(2048);
    /// Largest code (+9.995 V).
    pub const MAX: DacCode = DacCode(4095);
}

/// Codes per volt at the drive input: 4096 codes over the 20 V op-amp span.
pub const CODES_PER_VOLT: f32 = 4096.0 / 20.0;

/// Velocity command (counts/s) → code, saturated to 0…4095. Returns the code
/// and the saturation direction (−1, 0, +1) for anti-windup.
/// `codes_per_count_s` = CODES_PER_VOLT / counts_per_volt (precomputed).
#[inline]
pub fn velocity_to_code(v: f32, mid: u16, codes_per_count_s: f32) -> (DacCode, i8) {
    let c = mid as f32 + v * codes_per_count_s;
    // NaN compares false everywhere: it falls through to MID-free clamping below.
    if c >= DacCode::MAX.0 as f32 {
        (DacCode::MAX, 1)
    } else if c <= 0.0 {
        (DacCode(0), -1)
    } else if c.is_nan() {
        (DacCode::MID, 0)
    } else {
        (DacCode((c + 0.5) as u16), 0) // round to nearest; c > 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn op_amp_mapping() {
        // 60 000 counts/s per volt (600 mm/s per 10 V at 1 µm/count).
        let k = CODES_PER_VOLT / 60_000.0;
        assert_eq!(velocity_to_code(0.0, 2048, k), (DacCode::MID, 0));
        // +300 mm/s = +5 V → 2048 + 1024.
        assert_eq!(velocity_to_code(300_000.0, 2048, k), (DacCode(3072), 0));
        assert_eq!(velocity_to_code(-300_000.0, 2048, k), (DacCode(1024), 0));
        assert_eq!(velocity_to_code(1.0e9, 2048, k), (DacCode::MAX, 1));
        assert_eq!(velocity_to_code(-1.0e9, 2048, k), (DacCode(0), -1));
        assert_eq!(velocity_to_code(f32::NAN, 2048, k), (DacCode::MID, 0));
        // The calibrated offset shifts zero.
        assert_eq!(velocity_to_code(0.0, 2051, k), (DacCode(2051), 0));
    }
}
