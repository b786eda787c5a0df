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

/// Creates a pty pair: (master end to serve on, path of the slave end for the host).
pub fn open_pair() -> Result<(serialport::TTYPort, String), LinkError> {
    let (master, slave) = serialport::TTYPort::pair()?;
    let path = slave
        .name()
        .ok_or_else(|| std::io::Error::other("pty has no name"))?;
    // The slave handle must stay open until the host opens the path, or
    // the master sees a hangup; leaking it keeps the pty alive for the
    // process lifetime (one per server).
    std::mem::forget(slave);
    Ok((master, path))
}

/// Runs `rig` against `port` until `stop` is set or the port fails.
/// Returns the rig for inspection.
pub fn serve(
    mut rig: Rig,
    mut port: serialport::TTYPort,
    stop: Arc<AtomicBool>,
) -> Result<Rig, LinkError> {
    port.set_timeout(Duration::from_micros(500))?;
    let epoch = Instant::now();
    let start_us = rig.now_us();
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
        let target = start_us + epoch.elapsed().as_micros() as u64;
        let behind = target.saturating_sub(rig.now_us());
        rig.advance_us(behind);
        loop {
            let n = rig.host_read(&mut buf);
            if n == 0 {
                break;
            }
            port.write_all(&buf[..n])?;
        }
    }
    Ok(rig)
}
