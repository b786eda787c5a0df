//! A simulated MCU served on a pseudo-terminal, paced to real time, so the
//! real serial path (`serialport` on a tty) can carry whole jobs: the far
//! end of `hexaglide mcu-sim --pty` and of the pty test.
//!
//! Owns the pacing loop only: bytes from the pty go into the rig's host
//! port; the rig advances by the wall time elapsed (the MCU's watchdog must
//! see real time, since the host's timers do); bytes out go back to the pty.
//! This is the one place here that reads the wall clock; `sim` never does.

use std::io::{ErrorKind, Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serialport::SerialPort;
use sim::Rig;

use super::LinkError;

/// Longest stretch of simulated time run between two reads of the pty.
const MAX_CATCH_UP: Duration = Duration::from_millis(5);

/// A pseudo-terminal for a simulated MCU: serve on `master`; hosts open `path`.
pub struct Pty {
    /// The end the simulator serves.
    pub master: serialport::TTYPort,
    /// Path of the other end, for the host (`SerialLink::open`).
    pub path: String,
    /// The other end held open (without a lock) so the master sees no
    /// hangup before a host opens `path`.
    _slave: std::fs::File,
}

impl Pty {
    /// Opens a new pty pair.
    pub fn open() -> Result<Self, LinkError> {
        let (master, slave) = serialport::TTYPort::pair()?;
        let path = slave
            .name()
            .ok_or_else(|| std::io::Error::other("pty has no name"))?;
        // `pair` leaves the slave with an exclusive flock, which would stop
        // the host from opening it; hold it by a plain file instead.
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(&path)?;
        drop(slave);
        Ok(Pty {
            master,
            path,
            _slave: file,
        })
    }
}

/// Runs `rig` against the pty's master end until `stop` is set or the port fails.
/// Returns the rig for inspection.
pub fn serve(mut rig: Rig, pty: Pty, stop: Arc<AtomicBool>) -> Result<Rig, LinkError> {
    let Pty {
        master: mut port,
        _slave: slave,
        ..
    } = pty;
    port.set_timeout(Duration::from_micros(500))?;
    let mut accounted = Instant::now();
    let mut buf = [0u8; 1024];
    while !stop.load(Ordering::Relaxed) {
        match port.read(&mut buf) {
            Ok(n) => rig.host_write(&buf[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) => {}
            Err(e) => return Err(e.into()),
        }
        // Advance by the wall time since the last round, at most MAX_CATCH_UP:
        // after a scheduling stall the simulation slips rather than running a
        // long stretch with none of the bytes that arrived meanwhile (which
        // would look like a dead link to the MCU's watchdog).
        let now = Instant::now();
        let dt = now.duration_since(accounted).min(MAX_CATCH_UP);
        accounted = now;
        rig.advance_us(dt.as_micros() as u64);
        loop {
            let n = rig.host_read(&mut buf);
            if n == 0 {
                break;
            }
            // A host that does not read (stalled, or gone for a moment) fills the pty's
            // buffer: drop what does not fit, as a UART overrun would. The protocol recovers
            // (telemetry is best-effort, acks are retransmitted); exiting would kill the link.
            let mut rest = &buf[..n];
            while !rest.is_empty() {
                match port.write(rest) {
                    Ok(0) => break,
                    Ok(k) => rest = &rest[k..],
                    Err(e)
                        if matches!(
                            e.kind(),
                            ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                        ) =>
                    {
                        break;
                    }
                    Err(e) => return Err(e.into()),
                }
            }
        }
    }
    drop(slave);
    Ok(rig)
}
