//! Frame layout: `ver | seq | type | len | payload[len] | crc32 (LE)`,
//! COBS-stuffed and terminated by one 0x00 byte.
//!
//! Owns the header, the length bound and the CRC. CRC-32/ISO-HDLC (the
//! Ethernet/zlib CRC: poly 0x04C11DB7 reflected, init and xorout 0xFFFFFFFF)
//! over header and payload. Does not know sequencing rules (`reliable.rs`).

use crate::Seq;
use crate::cobs::{self, CobsError};
use crate::msg::{Msg, PayloadError};

/// Protocol version carried in every frame's first byte.
pub const PROTOCOL_VERSION: u8 = 1;
/// Largest payload (bytes after the 4-byte header, before the CRC).
pub const MAX_PAYLOAD: usize = 240;
/// Largest unstuffed frame: header + payload + CRC.
pub const MAX_RAW: usize = 4 + MAX_PAYLOAD + 4;
/// Largest frame on the wire, stuffing and delimiter included.
pub const MAX_FRAME: usize = cobs::max_encoded_len(MAX_RAW) + 1;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// Why received bytes are not a valid frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Byte stuffing is malformed.
    #[error("bad byte stuffing")]
    Stuffing,
    /// More bytes than the largest frame before a delimiter.
    #[error("frame longer than {MAX_FRAME} bytes")]
    TooLong,
    /// Fewer bytes than header and CRC.
    #[error("frame of {0} bytes is too short")]
    TooShort(usize),
    /// The length byte disagrees with the frame size.
    #[error("length byte {declared} but {actual} payload bytes")]
    Length {
        /// The header's length byte.
        declared: u8,
        /// Payload bytes present.
        actual: usize,
    },
    /// CRC mismatch.
    #[error("CRC mismatch: frame says {found:08x}, computed {computed:08x}")]
    Crc {
        /// CRC in the frame.
        found: u32,
        /// CRC of its contents.
        computed: u32,
    },
    /// Another protocol version.
    #[error("protocol version {0}, expected {PROTOCOL_VERSION}")]
    Version(u8),
    /// The CRC was good but the payload is not a valid message.
    #[error(transparent)]
    Payload(#[from] PayloadError),
    /// The output buffer cannot hold the frame (encoding only).
    #[error("output buffer too small")]
    BufferTooSmall,
}

/// Encodes `msg` with sequence byte `seq` into `buf`; returns the wire bytes,
/// delimiter included. `buf` of [`MAX_FRAME`] bytes always suffices.
pub fn encode_frame<'b>(seq: Seq, msg: &Msg, buf: &'b mut [u8]) -> Result<&'b [u8], FrameError> {
    let mut raw = [0u8; MAX_RAW];
    let len = msg
        .write_payload(&mut raw[4..4 + MAX_PAYLOAD])
        .map_err(|_| FrameError::BufferTooSmall)?;
    raw[0] = PROTOCOL_VERSION;
    raw[1] = seq.0;
    raw[2] = msg.type_id();
    raw[3] = len as u8; // len ≤ MAX_PAYLOAD = 240 < 256
    let crc = CRC.checksum(&raw[..4 + len]);
    raw[4 + len..8 + len].copy_from_slice(&crc.to_le_bytes());
    let n = cobs::encode(&raw[..8 + len], buf).map_err(|_| FrameError::BufferTooSmall)?;
    *buf.get_mut(n).ok_or(FrameError::BufferTooSmall)? = 0;
    Ok(&buf[..n + 1])
}

/// Decodes one frame (stuffed bytes, with or without its trailing 0x00).
pub fn decode_frame(bytes: &[u8]) -> Result<(Seq, Msg), FrameError> {
    let bytes = bytes.strip_suffix(&[0]).unwrap_or(bytes);
    if bytes.len() > MAX_FRAME - 1 {
        return Err(FrameError::TooLong);
    }
    let mut raw = [0u8; MAX_RAW + 1];
    let n = cobs::decode(bytes, &mut raw).map_err(|e| match e {
        CobsError::Malformed => FrameError::Stuffing,
        CobsError::Overflow => FrameError::TooLong,
    })?;
    decode_raw(&raw[..n])
}

/// Decodes an unstuffed frame.
pub(crate) fn decode_raw(raw: &[u8]) -> Result<(Seq, Msg), FrameError> {
    if raw.len() < 8 {
        return Err(FrameError::TooShort(raw.len()));
    }
    if raw.len() > MAX_RAW {
        return Err(FrameError::TooLong);
    }
    let body = raw.len() - 4;
    let found = u32::from_le_bytes([raw[body], raw[body + 1], raw[body + 2], raw[body + 3]]);
    let computed = CRC.checksum(&raw[..body]);
    if found != computed {
        return Err(FrameError::Crc { found, computed });
    }
    if raw[0] != PROTOCOL_VERSION {
        return Err(FrameError::Version(raw[0]));
    }
    let declared = raw[3];
    let payload = &raw[4..body];
    if declared as usize != payload.len() {
        return Err(FrameError::Length {
            declared,
            actual: payload.len(),
        });
    }
    let msg = Msg::read_payload(raw[2], payload)?;
    Ok((Seq(raw[1]), msg))
}
