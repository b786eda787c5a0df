//! The host side of the MCU link: a byte [`Link`] with two implementations
//! ([`SimLink`]: the in-process simulator; [`SerialLink`]: a real serial port
//! via `serialport`), the [`Session`] that runs the protocol over it
//! (reliable delivery with `protocol::Sender`, segment streaming with flow
//! control, telemetry in), and [`pty`], which serves a simulated MCU on a
//! pseudo-terminal so the serial path can be tested end to end.
//!
//! Time: a link tells the session what time it is (`Link::now`) and waits
//! on its behalf (`Link::recv`). The simulator's time is simulated (waiting
//! advances it), a serial port's is the host's monotonic clock; the session
//! itself never reads a clock, so a whole job over the simulator is
//! deterministic.

mod serial;
mod session;
mod simlink;

pub mod pty;

pub use protocol::Micros;
pub use serial::SerialLink;
pub use session::{JobReport, Session, SessionError, SessionStats};
pub use simlink::SimLink;

/// Why the link failed.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The operating system reported an I/O error.
    #[error("serial I/O: {0}")]
    Io(#[from] std::io::Error),
    /// The serial port could not be opened or configured.
    #[error("serial port: {0}")]
    Port(#[from] serialport::Error),
}

/// A byte pipe to one MCU plus the clock it runs on.
pub trait Link {
    /// Host time now, µs (simulated for the simulator).
    fn now(&mut self) -> Micros;
    /// Writes all of `bytes`.
    fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError>;
    /// Reads what has arrived into `buf`, waiting up to `wait` µs for the
    /// first byte (the simulator runs for that long). Returns the count (0:
    /// nothing arrived).
    fn recv(&mut self, buf: &mut [u8], wait: u64) -> Result<usize, LinkError>;
}
