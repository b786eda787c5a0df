//! [`Link`] over a real serial port (USB CDC or UART) via `serialport`.

use std::io::{ErrorKind, Read, Write};
use std::time::{Duration, Instant};

use super::{Link, LinkError, Micros};

/// A serial port as a link; time is the host's monotonic clock.
pub struct SerialLink {
    port: Box<dyn serialport::SerialPort>,
    epoch: Instant,
}

impl SerialLink {
    /// Opens `path` (baud is ignored by USB CDC and pseudo-terminals).
    pub fn open(path: &str, baud: u32) -> Result<Self, LinkError> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(1))
            .open()?;
        Ok(Self::from_port(port))
    }
    /// Wraps an already open port.
    pub fn from_port(port: Box<dyn serialport::SerialPort>) -> Self {
        SerialLink {
            port,
            epoch: Instant::now(),
        }
    }
}

impl Link for SerialLink {
    fn now(&mut self) -> Micros {
        Micros(self.epoch.elapsed().as_micros() as u64)
    }
    fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        self.port.write_all(bytes)?;
        Ok(())
    }
    fn recv(&mut self, buf: &mut [u8], wait: u64) -> Result<usize, LinkError> {
        self.port.set_timeout(Duration::from_micros(wait.max(1)))?;
        match self.port.read(buf) {
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(e.into()),
        }
    }
}
