//! The seam between a virtual AX-12A's control table and a simulated joint.
//!
//! A virtual servo can move itself (a rate limiter toward the goal, [`super::virtual_servo`]'s
//! own model) or be *driven*: the simulated world reads each servo's [`MotorCommand`] (what its
//! control table tells the motor to do), moves the joint with it in the physics, and hands back a
//! [`JointSense`] (what the joint did), which the servo turns into its present position, speed,
//! load, temperature and voltage. The bus keeps answering on the wire as before.

/// What a servo's control table tells its motor to do now.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorCommand {
    /// Torque enable (and not shut down by an alarm).
    pub torque_on: bool,
    /// Goal position, position units (0-1023 over 0-300 degrees).
    pub goal: f64,
    /// Top speed toward the goal, position units per second (moving speed 0: the motor's
    /// no-load speed).
    pub speed_limit_units_s: f64,
    /// Torque limit as a fraction of the stall torque, 0..1.
    pub torque_fraction: f64,
    /// Compliance margins (units) and slopes (units) on the clockwise (decreasing) and
    /// counter-clockwise (increasing) sides, and the punch (0-1023 of the torque).
    pub cw_margin: u8,
    /// See `cw_margin`.
    pub ccw_margin: u8,
    /// See `cw_margin`.
    pub cw_slope: u8,
    /// See `cw_margin`.
    pub ccw_slope: u8,
    /// See `cw_margin`.
    pub punch: u16,
}

impl MotorCommand {
    /// Torque on toward `goal` with the AX-12A's factory control table: torque limit 1023,
    /// margins 1, slopes 32, punch 32, moving speed 0 (the motor's top speed).
    pub fn factory_hold(goal: f64) -> Self {
        Self {
            torque_on: true,
            goal,
            speed_limit_units_s: 0.0,
            torque_fraction: 1.0,
            cw_margin: 1,
            ccw_margin: 1,
            cw_slope: 32,
            ccw_slope: 32,
            punch: 32,
        }
    }
}

/// What the simulated joint did, for the servo to report.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointSense {
    /// Where the joint is, position units (may lie outside 0-1023 if the physics pushed it).
    pub position_units: f64,
    /// How fast it turns, position units per second (positive: increasing positions).
    pub velocity_units_s: f64,
    /// The torque the motor applies, N*m (positive: toward increasing positions).
    pub effort_nm: f64,
}

/// The most servos a driven bus carries (the Bioloid has 18): the exchange's snapshots are
/// fixed-size, so that nothing is allocated per call.
pub const MAX_DRIVEN_SERVOS: usize = 32;

/// One set of commands, one per servo in the bus's ID order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Commands {
    pub(crate) commands: [MotorCommand; MAX_DRIVEN_SERVOS],
}

/// One set of senses, and the simulated time summed over every [`DriveHandle::sense`] so far
/// (so that the bus, taking only the latest, still moves its thermal model on by all of it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Senses {
    pub(crate) senses: [JointSense; MAX_DRIVEN_SERVOS],
    pub(crate) time_s: f64,
}

/// The lock-free exchange between a driven bus's thread and its [`DriveHandle`]: two queues of
/// fixed-size snapshots, latest wins (a full queue drops its oldest).
#[derive(Debug)]
pub(crate) struct DriveLink {
    /// Servos on the bus.
    pub(crate) servos: usize,
    /// Commands, from the bus thread after each write.
    pub(crate) commands: crossbeam_queue::ArrayQueue<Commands>,
    /// Senses, to the bus thread.
    pub(crate) senses: crossbeam_queue::ArrayQueue<Senses>,
    /// A handle is out.
    pub(crate) taken: std::sync::atomic::AtomicBool,
}

impl DriveLink {
    pub(crate) fn new(servos: usize) -> Self {
        Self {
            servos: servos.min(MAX_DRIVEN_SERVOS),
            commands: crossbeam_queue::ArrayQueue::new(2),
            senses: crossbeam_queue::ArrayQueue::new(2),
            taken: std::sync::atomic::AtomicBool::new(false),
        }
    }
}

/// The simulation's end of a driven virtual bus ([`super::virtual_bus::VirtualBus::drive`]):
/// the servos' commands come out, the joints' senses go in. It never takes a lock the bus
/// thread holds and never allocates, so a SCHED_FIFO physics thread may call it every step.
/// One handle per bus at a time; dropping it lets the bus hand out another.
#[derive(Debug)]
pub struct DriveHandle {
    link: std::sync::Arc<DriveLink>,
    latest: Commands,
    fresh: bool,
    senses: Senses,
}

impl DriveHandle {
    /// A handle on `link` whose first [`DriveHandle::commands`] gives `now` (the chain's
    /// commands as the handle is made).
    pub(crate) fn new(link: std::sync::Arc<DriveLink>, now: Commands) -> Self {
        Self {
            link,
            latest: now,
            fresh: true,
            senses: Senses {
                senses: [JointSense::default(); MAX_DRIVEN_SERVOS],
                time_s: 0.0,
            },
        }
    }

    /// The servos on the bus (the length `commands` and `sense` expect).
    pub fn servos(&self) -> usize {
        self.link.servos
    }

    /// The latest commands, one per servo in the bus's ID order, into `out` (as many as both
    /// have; `out` is filled every call). Returns false if nothing new came since the last call.
    pub fn commands(&mut self, out: &mut [MotorCommand]) -> bool {
        while let Some(c) = self.link.commands.pop() {
            self.latest = c;
            self.fresh = true;
        }
        let n = self.link.servos.min(out.len());
        out[..n].copy_from_slice(&self.latest.commands[..n]);
        std::mem::replace(&mut self.fresh, false)
    }

    /// Hands the joints' senses (the bus's ID order) to the servos, `dt_s` seconds after the
    /// last ones. Servos beyond `senses` keep their last sense.
    pub fn sense(&mut self, senses: &[JointSense], dt_s: f64) {
        let n = self.link.servos.min(senses.len());
        self.senses.senses[..n].copy_from_slice(&senses[..n]);
        if dt_s.is_finite() && dt_s > 0.0 {
            self.senses.time_s += dt_s;
        }
        let _ = self.link.senses.force_push(self.senses);
    }
}

impl Drop for DriveHandle {
    fn drop(&mut self) {
        self.link
            .taken
            .store(false, std::sync::atomic::Ordering::Release);
    }
}
