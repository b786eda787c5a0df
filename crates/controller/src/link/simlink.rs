//! [`Link`] over the in-process simulator: bytes go into the rig's host
//! port, and waiting runs the simulation.

use super::{Link, LinkError, Micros};
use sim::Rig;

/// The simulator as a link.
pub struct SimLink {
    rig: Rig,
}

impl SimLink {
    /// Wraps a rig.
    pub fn new(rig: Rig) -> Self {
        SimLink { rig }
    }
    /// The rig (tests inspect the plant and inject faults through it).
    pub fn rig(&self) -> &Rig {
        &self.rig
    }
    /// The rig, mutable.
    pub fn rig_mut(&mut self) -> &mut Rig {
        &mut self.rig
    }
    /// Unwraps the rig.
    pub fn into_rig(self) -> Rig {
        self.rig
    }
}

impl Link for SimLink {
    fn now(&mut self) -> Micros {
        Micros(self.rig.now_us())
    }
    fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        self.rig.host_write(bytes);
        Ok(())
    }
    fn recv(&mut self, buf: &mut [u8], wait: u64) -> Result<usize, LinkError> {
        let period = self.rig.servo_period_us();
        let mut waited = 0;
        while self.rig.host_available() == 0 && waited < wait {
            self.rig.step();
            waited += period;
        }
        Ok(self.rig.host_read(buf))
    }
}
