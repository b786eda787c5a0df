//! Consistent Overhead Byte Stuffing (Cheshire & Baker, IEEE/ACM ToN 1999):
//! removes every 0x00 from a frame so 0x00 can delimit frames on the wire.
//!
//! Owns only the encoding; frame layout is `frame.rs`. Overhead is one byte
//! per 254 data bytes plus one; a receiver resynchronises at the next 0x00.

/// Why a COBS block could not be decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CobsError {
    /// A code byte of 0, or a code pointing past the end of the block.
    #[error("malformed COBS stuffing")]
    Malformed,
    /// The output buffer is too small.
    #[error("COBS output buffer too small")]
    Overflow,
}

/// Largest encoded size of `n` data bytes (without the 0x00 delimiter).
pub const fn max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// Encodes `src` into `dst` (no delimiter); returns the encoded length.
pub fn encode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    if dst.len() < max_encoded_len(src.len()) {
        return Err(CobsError::Overflow);
    }
    let mut code_at = 0; // index of the pending code byte
    let mut out = 1;
    let mut code: u8 = 1;
    for &b in src {
        if b == 0 {
            dst[code_at] = code;
            code_at = out;
            out += 1;
            code = 1;
        } else {
            dst[out] = b;
            out += 1;
            code += 1;
            if code == 0xFF {
                // A full 254-byte run: close the block without an implied zero.
                dst[code_at] = code;
                code_at = out;
                out += 1;
                code = 1;
            }
        }
    }
    dst[code_at] = code;
    Ok(out)
}

/// Decodes one block `src` (no delimiter, no 0x00 inside) into `dst`;
/// returns the decoded length.
pub fn decode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    let (mut i, mut out) = (0, 0);
    while i < src.len() {
        let code = src[i] as usize;
        if code == 0 || i + code > src.len() {
            return Err(CobsError::Malformed);
        }
        let run = &src[i + 1..i + code];
        if run.contains(&0) {
            return Err(CobsError::Malformed);
        }
        let end = out + run.len();
        if end > dst.len() {
            return Err(CobsError::Overflow);
        }
        dst[out..end].copy_from_slice(run);
        out = end;
        i += code;
        // A code below 0xFF implies a zero, except after the last block.
        if code < 0xFF && i < src.len() {
            if out >= dst.len() {
                return Err(CobsError::Overflow);
            }
            dst[out] = 0;
            out += 1;
        }
    }
    Ok(out)
}
