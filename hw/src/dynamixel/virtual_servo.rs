//! A chain of virtual AX-12A servos: what each does with an instruction packet, and how it moves.
//! No I/O here: [`VirtualChain::handle`] takes one packet and gives the reply to send, if any;
//! [`VirtualChain::advance`] moves the servos on in time. The pseudo-terminal bus around it is
//! [`super::virtual_bus`].
//!
//! Modelled: the full control table per servo, status return level, REG_WRITE and ACTION, RESET,
//! SYNC_WRITE, broadcast, the EEPROM lock, the error bits (angle limit on a goal beyond the angle
//! limits, range, instruction, checksum, overheating beyond the temperature limit, input voltage
//! outside the voltage limits), and motion toward the goal at the moving speed (the datasheet's
//! 59 rpm no-load top speed at 12 V when the speed is 0 or above it), stopped by a zero torque
//! limit. Overheating and overload can also be injected ([`VirtualServo::inject`]); alarms act
//! through the shutdown register as on the servo: the torque goes off.
//!
//! A servo can instead be *driven* by a simulated joint ([`super::drive`]): it tells the joint
//! what its control table commands ([`VirtualServo::command`]) and reports what the joint did
//! ([`VirtualServo::sense`]): position, speed, load, and from them its temperature and the
//! supply voltage, with these models (their figures are assumptions unless a source is named):
//!
//! - **Current**: [`IDLE_CURRENT_A`] for the electronics plus a motor current proportional to
//!   the torque, [`STALL_CURRENT_A`] at [`STALL_TORQUE_NM`] (ROBOTIS e-manual, AX-12A: stall
//!   torque 1.5 N*m at 12 V, 1.5 A).
//! - **Voltage**: one supply for the chain, [`SUPPLY_V`] behind [`SUPPLY_RESISTANCE_OHM`] (the
//!   adapter, the daisy chain's thin wires and connectors): every servo reads 12 V minus that
//!   resistance times the chain's total current.
//! - **Temperature**: first order, toward a steady temperature that rises over [`AMBIENT_C`] with
//!   the square of the motor current (copper losses), reaching [`STALL_STEADY_C`] at stall, with
//!   the time constant [`THERMAL_TAU_S`]. A servo held at stall from ambient passes the factory
//!   70 C limit after about 3 minutes (the register reads 71 C from 70.5 C on:
//!   `tau * ln(65 / 29.5)` = 190 s), when the overheating alarm shuts its torque off; at half the
//!   stall torque it settles at 51 C; at rest it cools back to ambient.

use super::ax12::{Memory, Register, TABLE_SIZE, registers as r};
use super::drive::{JointSense, MotorCommand};
use super::protocol::{BROADCAST, Decoded, ErrorBits, Instruction, MAX_ID, Packet, Received};
use crate::units;

/// The AX-12A's top speed without load at 12 V (datasheet: 59 rpm), in position units per
/// second (1023 units per 300 degrees).
pub const TOP_SPEED_UNITS_S: f64 = 59.0 * 360.0 / 60.0 * 1023.0 / 300.0;

/// The AX-12A's stall torque at 12 V (ROBOTIS e-manual), N*m.
pub const STALL_TORQUE_NM: f64 = 1.5;

/// The current at stall (ROBOTIS e-manual: 1.5 A at 12 V); the motor current is taken as
/// proportional to the torque, this at [`STALL_TORQUE_NM`].
pub const STALL_CURRENT_A: f64 = 1.5;

/// A servo's own current beside its motor's (its electronics), A (assumed: the standby current
/// ROBOTIS gives for the AX series, 50 mA).
pub const IDLE_CURRENT_A: f64 = 0.05;

/// The chain's supply when nothing draws current, V.
pub const SUPPLY_V: f64 = 12.0;

/// The resistance between the supply and the servos, ohm (assumed: a 12 V adapter, the daisy
/// chain's thin wires and its connectors): 18 servos holding a standing robot at a fifth of their
/// stall torque each (6.3 A with the electronics) read 10.4 V.
pub const SUPPLY_RESISTANCE_OHM: f64 = 0.25;

/// The temperature a servo at rest settles at, degrees C (assumed: a servo's own reading in a
/// warm room, what the virtual servos have always reported at rest).
pub const AMBIENT_C: f64 = 35.0;

/// The temperature a servo held at stall (the full 1.5 N*m) would settle at, degrees C (assumed:
/// well above the 70 C limit, so a sustained stall trips the alarm as on the real servo).
pub const STALL_STEADY_C: f64 = 100.0;

/// The thermal time constant, s (assumed: a few minutes, as a small geared motor in a plastic
/// case heats and cools).
pub const THERMAL_TAU_S: f64 = 240.0;

/// The Bioloid Type A standing (IDs 1-18): ROBOTIS's standard stance, the last step of the
/// official motion file's "Stand up" and its "Walk Ready" page.
pub const STANDING: [u16; 18] = [
    235, 788, 279, 744, 462, 561, 358, 666, 507, 516, 341, 682, 240, 783, 647, 376, 507, 516,
];

/// The Bioloid Type A sitting (IDs 1-18): the last step of the official file's "Sit down".
pub const SITTING: [u16; 18] = [
    182, 841, 294, 729, 490, 533, 353, 670, 508, 515, 268, 755, 71, 952, 753, 270, 508, 515,
];

/// The positions of `ids` in `pose` (by ID, 1-18); an ID beyond the Bioloid's stands at 512.
pub fn pose(ids: &[u8], pose: &[u16; 18]) -> Vec<u16> {
    ids.iter()
        .map(|&id| {
            usize::from(id)
                .checked_sub(1)
                .and_then(|i| pose.get(i))
                .copied()
                .unwrap_or(512)
        })
        .collect()
}

/// The start positions of `ids` as a person names them: `standing`, `sitting`, or one raw
/// position (0-1023) per ID, comma-separated, in the order of `ids`.
pub fn parse_pose(text: &str, ids: &[u8]) -> Result<Vec<u16>, String> {
    match text.trim() {
        "standing" => return Ok(pose(ids, &STANDING)),
        "sitting" => return Ok(pose(ids, &SITTING)),
        _ => {}
    }
    let positions = text
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<u16>()
                .ok()
                .filter(|&v| v <= 1023)
                .ok_or_else(|| format!("`{}` is not a position (0-1023)", p.trim()))
        })
        .collect::<Result<Vec<u16>, String>>()?;
    if positions.len() != ids.len() {
        return Err(format!(
            "{} positions for {} servos (or `standing`, `sitting`)",
            positions.len(),
            ids.len()
        ));
    }
    Ok(positions)
}

/// Conditions a test can put a servo in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Injected {
    /// Hotter than its limit.
    pub overheating: bool,
    /// Loaded beyond its torque.
    pub overload: bool,
}

/// One virtual AX-12A.
#[derive(Debug, Clone)]
pub struct VirtualServo {
    table: [u8; TABLE_SIZE],
    /// Where it is, in position units (finer than the register's).
    position: f64,
    /// A registered write: its first address, bytes and length.
    pending: Option<(u8, [u8; TABLE_SIZE], usize)>,
    injected: Injected,
    /// The thermal model's temperature, degrees C (finer than the register's).
    temperature_c: f64,
    /// The current it draws now (electronics and motor), A.
    current_a: f64,
}

impl VirtualServo {
    /// A servo fresh from the factory with ID `id`, at the middle of its range.
    pub fn new(id: u8) -> Self {
        let mut table = [0u8; TABLE_SIZE];
        for reg in r::ALL {
            if let Some(v) = reg.default {
                put(&mut table, reg, v);
            }
        }
        put(&mut table, r::FIRMWARE, 24);
        put(&mut table, r::ID, u16::from(id));
        put(&mut table, r::TORQUE_LIMIT, 1023);
        put(&mut table, r::PRESENT_VOLTAGE, 120);
        put(&mut table, r::PRESENT_TEMPERATURE, AMBIENT_C as u16);
        let mut s = Self {
            table,
            position: 512.0,
            pending: None,
            injected: Injected::default(),
            temperature_c: AMBIENT_C,
            current_a: IDLE_CURRENT_A,
        };
        s.publish(0.0);
        put(&mut s.table, r::GOAL_POSITION, 512);
        s
    }

    /// Puts the servo at `position` (0-1023), goal there too, as if a person had posed the robot
    /// before power-on.
    pub fn place(&mut self, position: u16) {
        let p = position.min(1023);
        self.position = f64::from(p);
        put(&mut self.table, r::GOAL_POSITION, p);
        self.publish(0.0);
    }

    /// Its ID.
    pub fn id(&self) -> u8 {
        self.table[usize::from(r::ID.address)]
    }

    /// One register's value.
    pub fn get(&self, reg: Register) -> u16 {
        reg.get(&self.table).unwrap_or(0)
    }

    /// The EEPROM part of its table (to persist).
    pub fn eeprom(&self) -> &[u8] {
        &self.table[..24]
    }

    /// Restores a persisted EEPROM part (24 bytes); refuses another length or a bad ID.
    pub fn set_eeprom(&mut self, bytes: &[u8]) -> bool {
        if bytes.len() != 24 || bytes[usize::from(r::ID.address)] > MAX_ID {
            return false;
        }
        self.table[..24].copy_from_slice(bytes);
        true
    }

    /// Puts the servo in (or out of) injected conditions: overheating is 80 C (beyond the
    /// factory limit of 70), its end back at [`AMBIENT_C`].
    pub fn inject(&mut self, injected: Injected) {
        self.injected = injected;
        let t = if injected.overheating {
            80.0
        } else {
            AMBIENT_C
        };
        self.set_temperature(t);
    }

    /// The temperature the thermal model has reached, degrees C.
    pub fn temperature_c(&self) -> f64 {
        self.temperature_c
    }

    /// The current it draws now (its electronics and its motor), A.
    pub fn current_a(&self) -> f64 {
        self.current_a
    }

    fn set_temperature(&mut self, t: f64) {
        self.temperature_c = t;
        put(
            &mut self.table,
            r::PRESENT_TEMPERATURE,
            t.round().clamp(0.0, 255.0) as u16,
        );
    }

    /// The error bits it reports now: the injected ones, overheating beyond its temperature
    /// limit, and input voltage outside its voltage limits.
    fn errors(&self) -> ErrorBits {
        let mut e = ErrorBits(0);
        if self.injected.overheating
            || self.get(r::PRESENT_TEMPERATURE) > self.get(r::TEMPERATURE_LIMIT)
        {
            e = e.union(ErrorBits::OVERHEATING);
        }
        if self.injected.overload {
            e = e.union(ErrorBits::OVERLOAD);
        }
        let v = self.get(r::PRESENT_VOLTAGE);
        if v < self.get(r::MIN_VOLTAGE) || v > self.get(r::MAX_VOLTAGE) {
            e = e.union(ErrorBits::INPUT_VOLTAGE);
        }
        e
    }

    /// Whether an alarm named in the shutdown register is on.
    fn shut_down(&self) -> bool {
        self.errors().0 & (self.get(r::SHUTDOWN) as u8) != 0
    }

    /// A shutdown condition takes the torque away, as the servo does: torque enable and the
    /// torque limit to 0 (the host must write both again once the alarm has cleared).
    fn apply_alarms(&mut self) {
        if self.shut_down() {
            put(&mut self.table, r::TORQUE_ENABLE, 0);
            put(&mut self.table, r::TORQUE_LIMIT, 0);
        }
    }

    /// The moving speed register as a top speed, position units per second (0, or anything
    /// above the no-load speed: the no-load speed).
    fn speed_limit(&self) -> f64 {
        match self.get(r::MOVING_SPEED) {
            0 => TOP_SPEED_UNITS_S,
            v => (units::speed_to_rad_s(v).to_degrees() * 1023.0 / 300.0).min(TOP_SPEED_UNITS_S),
        }
    }

    /// Moves toward the goal for `dt_s` seconds.
    pub fn advance(&mut self, dt_s: f64) {
        self.apply_alarms();
        let goal = f64::from(self.get(r::GOAL_POSITION));
        let on = self.get(r::TORQUE_ENABLE) == 1 && self.get(r::TORQUE_LIMIT) > 0;
        let speed = self.speed_limit();
        let mut velocity = 0.0;
        if on && dt_s > 0.0 {
            let step = (goal - self.position).clamp(-speed * dt_s, speed * dt_s);
            self.position += step;
            velocity = step / dt_s;
        }
        self.publish(velocity);
    }

    /// What the control table tells the motor now: torque on only while torque enable is set
    /// and no shutdown alarm is on; the torque limit as a fraction of the stall torque (0 after
    /// a shutdown); the goal, the moving speed as a top speed (0: the no-load speed), the
    /// compliance margins and slopes and the punch as they stand.
    pub fn command(&self) -> MotorCommand {
        let torque_on = self.get(r::TORQUE_ENABLE) == 1 && !self.shut_down();
        let limit = if self.shut_down() {
            0
        } else {
            self.get(r::TORQUE_LIMIT).min(1023)
        };
        MotorCommand {
            torque_on,
            goal: f64::from(self.get(r::GOAL_POSITION)),
            speed_limit_units_s: self.speed_limit(),
            torque_fraction: f64::from(limit) / 1023.0,
            cw_margin: self.get(r::CW_COMPLIANCE_MARGIN) as u8,
            ccw_margin: self.get(r::CCW_COMPLIANCE_MARGIN) as u8,
            cw_slope: self.get(r::CW_COMPLIANCE_SLOPE) as u8,
            ccw_slope: self.get(r::CCW_COMPLIANCE_SLOPE) as u8,
            punch: self.get(r::PUNCH),
        }
    }

    /// What the joint did over the last `dt_s` seconds, as this servo reports it: present
    /// position (rounded, within 0-1023), present speed (0.111 rpm units, bit 10 set when turning
    /// clockwise, toward decreasing positions), present load (the effort as a share of the
    /// torque limit, 1023 at the limit, bit 10 set when clockwise), the moving flag; the thermal
    /// model moves on by `dt_s`, and the voltage is the supply's with this servo alone on it
    /// ([`VirtualChain::sense`] puts the whole chain's current on the supply). An alarm named in
    /// the shutdown register then takes the torque off.
    pub fn sense(&mut self, s: &JointSense, dt_s: f64) {
        self.take_sense(s, dt_s);
        self.set_supply(SUPPLY_V - SUPPLY_RESISTANCE_OHM * self.current_a);
        self.apply_alarms();
    }

    /// [`VirtualServo::sense`] without the voltage and the alarms.
    fn take_sense(&mut self, s: &JointSense, dt_s: f64) {
        // not a number from the physics: keep the last reading rather than report garbage
        if s.position_units.is_finite() {
            self.position = s.position_units;
        }
        let velocity = if s.velocity_units_s.is_finite() {
            s.velocity_units_s
        } else {
            0.0
        };
        let effort = if s.effort_nm.is_finite() {
            s.effort_nm
        } else {
            0.0
        };
        let pos = self.position.round().clamp(0.0, 1023.0) as u16;
        put(&mut self.table, r::PRESENT_POSITION, pos);
        put(&mut self.table, r::PRESENT_SPEED, speed_register(velocity));
        // load: the effort against the torque the limit allows (an injected overload: full)
        let limit_nm = f64::from(self.get(r::TORQUE_LIMIT).min(1023)) / 1023.0 * STALL_TORQUE_NM;
        let share = if limit_nm > 0.0 {
            effort.abs() / limit_nm
        } else if effort != 0.0 {
            1.0
        } else {
            0.0
        };
        let magnitude = if self.injected.overload {
            1023
        } else {
            (share * 1023.0).round().min(1023.0) as u16
        };
        let dir = if effort < 0.0 && magnitude > 0 {
            0x400
        } else {
            0
        };
        put(&mut self.table, r::PRESENT_LOAD, magnitude | dir);
        // moving: away from the goal by more than the compliance margin on that side, or
        // turning faster than 5 units (0.55 rpm)
        let goal = f64::from(self.get(r::GOAL_POSITION));
        let margin = if goal < self.position {
            self.get(r::CW_COMPLIANCE_MARGIN)
        } else {
            self.get(r::CCW_COMPLIANCE_MARGIN)
        };
        let away = (goal - self.position).abs() > f64::from(margin) + 0.5;
        let turning = self.get(r::PRESENT_SPEED) & 0x3FF >= 5;
        let moving = self.get(r::TORQUE_ENABLE) == 1 && (away || turning);
        put(&mut self.table, r::MOVING, u16::from(moving));
        // current and heat
        let motor_a = STALL_CURRENT_A * (effort.abs() / STALL_TORQUE_NM).min(1.0);
        self.current_a = IDLE_CURRENT_A + motor_a;
        if dt_s > 0.0 && dt_s.is_finite() {
            let steady =
                AMBIENT_C + (STALL_STEADY_C - AMBIENT_C) * (motor_a / STALL_CURRENT_A).powi(2);
            // the exact first-order step: stable for any dt
            let k = 1.0 - (-dt_s / THERMAL_TAU_S).exp();
            // an injected overheating holds the servo hot until it is cleared
            if !self.injected.overheating {
                self.set_temperature(self.temperature_c + (steady - self.temperature_c) * k);
            }
        }
    }

    /// The supply voltage it reads, V (stored in 0.1 V, within 0-25.5 V).
    fn set_supply(&mut self, volts: f64) {
        let v = (volts * 10.0).round().clamp(0.0, 255.0) as u16;
        put(&mut self.table, r::PRESENT_VOLTAGE, v);
    }

    /// Writes the present position, speed, load and moving flag from the model's state.
    fn publish(&mut self, velocity_units_s: f64) {
        let pos = self.position.round().clamp(0.0, 1023.0) as u16;
        put(&mut self.table, r::PRESENT_POSITION, pos);
        put(
            &mut self.table,
            r::PRESENT_SPEED,
            speed_register(velocity_units_s),
        );
        let load = if self.injected.overload { 1023 } else { 0 };
        put(&mut self.table, r::PRESENT_LOAD, load);
        let moving = (f64::from(self.get(r::GOAL_POSITION)) - self.position).abs() >= 0.5
            && self.get(r::TORQUE_ENABLE) == 1;
        put(&mut self.table, r::MOVING, u16::from(moving));
    }

    /// Applies a write of `data` from `address` on, as the servo checks it: every byte in the
    /// table, writable, unlocked, each register within its range; a goal beyond the angle
    /// limits is refused with the angle-limit bit. Returns the error bits and whether the
    /// EEPROM changed.
    fn write(&mut self, address: u8, data: &[u8]) -> (ErrorBits, bool) {
        let start = usize::from(address);
        let end = start + data.len();
        if data.is_empty() || end > TABLE_SIZE {
            return (ErrorBits::RANGE, false);
        }
        let mut next = self.table;
        next[start..end].copy_from_slice(data);
        let locked = self.get(r::LOCK) == 1;
        let mut eeprom = false;
        for reg in r::ALL {
            let (a, b) = (
                usize::from(reg.address),
                usize::from(reg.address + reg.size),
            );
            if b <= start || a >= end {
                continue;
            }
            let value = reg.get(&next).unwrap_or(0);
            if !reg.writable || (locked && reg.memory == Memory::Eeprom) {
                return (ErrorBits::RANGE, false);
            }
            if value < reg.range.0 || value > reg.range.1 {
                return (ErrorBits::RANGE, false);
            }
            if reg == r::GOAL_POSITION {
                let (cw, ccw) = (
                    reg_of(&next, r::CW_ANGLE_LIMIT),
                    reg_of(&next, r::CCW_ANGLE_LIMIT),
                );
                if value < cw || value > ccw {
                    return (ErrorBits::ANGLE_LIMIT, false);
                }
            }
            eeprom |= reg.memory == Memory::Eeprom;
        }
        // writing a goal turns the torque on, as on the servo
        let goal = (usize::from(r::GOAL_POSITION.address), 2usize);
        if start < goal.0 + goal.1 && end > goal.0 {
            next[usize::from(r::TORQUE_ENABLE.address)] = 1;
        }
        self.table = next;
        (ErrorBits(0), eeprom)
    }

    fn reset(&mut self) {
        let fresh = VirtualServo::new(1);
        self.table = fresh.table;
        self.pending = None;
        // a reset does not cool the servo down
        self.set_temperature(self.temperature_c);
    }
}

/// A velocity (position units per second) as the present speed register: 0.111 rpm units,
/// bit 10 set when clockwise (decreasing positions).
fn speed_register(velocity_units_s: f64) -> u16 {
    let rpm = velocity_units_s.abs() * 300.0 / 1023.0 / 360.0 * 60.0;
    let units = ((rpm / units::RPM_PER_UNIT).round() as u16).min(1023);
    let dir = if velocity_units_s < 0.0 && units > 0 {
        0x400
    } else {
        0
    };
    units | dir
}

fn reg_of(table: &[u8], reg: Register) -> u16 {
    reg.get(table).unwrap_or(0)
}

fn put(table: &mut [u8; TABLE_SIZE], reg: Register, value: u16) {
    let a = usize::from(reg.address);
    let bytes = value.to_le_bytes();
    table[a] = bytes[0];
    if reg.size == 2 {
        table[a + 1] = bytes[1];
    }
}

/// What an instruction did to one servo: error bits, whether the EEPROM changed, and the
/// parameters of its reply (bytes and length).
type Outcome = (ErrorBits, bool, [u8; TABLE_SIZE], usize);

const NOTHING: [u8; TABLE_SIZE] = [0; TABLE_SIZE];

/// What handling one packet did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Handled {
    /// The reply to send, if any.
    pub reply: Option<Packet>,
    /// Some servo's EEPROM changed (persist it).
    pub eeprom_changed: bool,
}

/// A chain of virtual servos on one bus.
#[derive(Debug, Clone)]
pub struct VirtualChain {
    servos: Vec<VirtualServo>,
    /// The baud-rate code the line runs at (`None`: every servo hears whatever its rate).
    line: Option<u8>,
    /// Driven by a simulated joint each: [`VirtualChain::advance`] does not move the servos.
    driven: bool,
}

impl VirtualChain {
    /// Servos with the given IDs, fresh from the factory.
    pub fn new(ids: &[u8]) -> Self {
        Self {
            servos: ids.iter().map(|&id| VirtualServo::new(id)).collect(),
            line: None,
            driven: false,
        }
    }

    /// Makes the chain driven (`true`: each servo's joint moves in a simulation, which hands
    /// its senses to [`VirtualChain::sense`]; [`VirtualChain::advance`] only lets the alarms act)
    /// or self-moving (`false`, the default).
    pub fn set_driven(&mut self, driven: bool) {
        self.driven = driven;
    }

    /// Whether the chain is driven.
    pub fn driven(&self) -> bool {
        self.driven
    }

    /// Each servo's [`VirtualServo::command`], in the chain's order, into `out` (as many as
    /// both have).
    pub fn commands(&self, out: &mut [MotorCommand]) {
        for (o, s) in out.iter_mut().zip(&self.servos) {
            *o = s.command();
        }
    }

    /// Hands each servo its joint's sense (in the chain's order; servos beyond `senses` keep
    /// their state), then puts the whole chain's current on the one supply: every servo reads
    /// [`SUPPLY_V`] less [`SUPPLY_RESISTANCE_OHM`] times the sum of all their currents. The
    /// alarms act last.
    pub fn sense(&mut self, senses: &[JointSense], dt_s: f64) {
        for (s, j) in self.servos.iter_mut().zip(senses) {
            s.take_sense(j, dt_s);
        }
        let amps: f64 = self.servos.iter().map(|s| s.current_a).sum();
        for s in &mut self.servos {
            s.set_supply(SUPPLY_V - SUPPLY_RESISTANCE_OHM * amps);
            s.apply_alarms();
        }
    }

    /// The servos.
    pub fn servos(&self) -> &[VirtualServo] {
        &self.servos
    }

    /// The servos, to inject conditions or restore EEPROMs.
    pub fn servos_mut(&mut self) -> &mut [VirtualServo] {
        &mut self.servos
    }

    /// The servo with ID `id`.
    pub fn servo(&self, id: u8) -> Option<&VirtualServo> {
        self.servos.iter().find(|s| s.id() == id)
    }

    /// The servo with ID `id`, to change.
    pub fn servo_mut(&mut self, id: u8) -> Option<&mut VirtualServo> {
        self.servos.iter_mut().find(|s| s.id() == id)
    }

    /// Sets the baud-rate code the line runs at: from now on only servos whose baud-rate
    /// register holds it hear packets (`None`: all do).
    pub fn set_line(&mut self, code: Option<u8>) {
        self.line = code;
    }

    /// Whether `s` hears the line.
    fn hears(line: Option<u8>, s: &VirtualServo) -> bool {
        line.is_none_or(|c| s.get(r::BAUD_RATE) == u16::from(c))
    }

    /// Whether `s` hears the line at its present rate.
    pub fn hears_line(&self, s: &VirtualServo) -> bool {
        Self::hears(self.line, s)
    }

    /// Moves every servo on by `dt_s` seconds; when driven, only lets the alarms act (the
    /// joints move in the simulation).
    pub fn advance(&mut self, dt_s: f64) {
        for s in &mut self.servos {
            if self.driven {
                s.apply_alarms();
            } else {
                s.advance(dt_s);
            }
        }
    }

    /// What the chain does with one decoded item from the wire.
    pub fn handle(&mut self, item: &Decoded) -> Handled {
        match item {
            Decoded::Packet(p) => self.instruction(p),
            Decoded::BadChecksum { id } => {
                // the addressed servo says so, if it replies at all
                let line = self.line;
                match self.servo(*id).filter(|s| Self::hears(line, s)) {
                    Some(s) if s.get(r::STATUS_RETURN_LEVEL) > 0 => Handled {
                        reply: Packet::status(*id, s.errors().union(ErrorBits::CHECKSUM), &[]).ok(),
                        eeprom_changed: false,
                    },
                    _ => Handled::default(),
                }
            }
            Decoded::Garbage(_) => Handled::default(),
        }
    }

    fn instruction(&mut self, p: &Received) -> Handled {
        let (id, params) = (p.id(), p.params());
        let Some(instruction) = Instruction::from_code(p.error().0) else {
            return self.reply_to(id, None, |_| (ErrorBits::INSTRUCTION, false, NOTHING, 0));
        };
        let i = Some(instruction);
        match instruction {
            Instruction::SyncWrite => {
                if id != BROADCAST || params.len() < 2 {
                    return Handled::default();
                }
                let (address, length) = (params[0], usize::from(params[1]));
                let (mut changed, line) = (false, self.line);
                if length > 0 {
                    for entry in params[2..].chunks_exact(length + 1) {
                        if let Some(s) = self.servo_mut(entry[0]).filter(|s| Self::hears(line, s)) {
                            changed |= s.write(address, &entry[1..]).1;
                        }
                    }
                }
                Handled {
                    reply: None,
                    eeprom_changed: changed,
                }
            }
            Instruction::Ping => self.reply_to(id, i, |_| (ErrorBits(0), false, NOTHING, 0)),
            Instruction::Read => {
                if params.len() != 2 {
                    return self.reply_to(id, i, |_| (ErrorBits::INSTRUCTION, false, NOTHING, 0));
                }
                let (a, n) = (usize::from(params[0]), usize::from(params[1]));
                self.reply_to(id, i, |s| {
                    if n == 0 || a + n > TABLE_SIZE {
                        return (ErrorBits::RANGE, false, NOTHING, 0);
                    }
                    let mut out = [0u8; TABLE_SIZE];
                    out[..n].copy_from_slice(&s.table[a..a + n]);
                    (ErrorBits(0), false, out, n)
                })
            }
            Instruction::Write => {
                let Some((&address, data)) = params.split_first() else {
                    return self.reply_to(id, i, |_| (ErrorBits::INSTRUCTION, false, NOTHING, 0));
                };
                self.reply_to(id, i, |s| {
                    let (e, changed) = s.write(address, data);
                    (e, changed, NOTHING, 0)
                })
            }
            Instruction::RegWrite => {
                let Some((&address, data)) = params.split_first() else {
                    return self.reply_to(id, i, |_| (ErrorBits::INSTRUCTION, false, NOTHING, 0));
                };
                self.reply_to(id, i, |s| {
                    if data.is_empty() || usize::from(address) + data.len() > TABLE_SIZE {
                        return (ErrorBits::RANGE, false, NOTHING, 0);
                    }
                    let mut bytes = [0u8; TABLE_SIZE];
                    bytes[..data.len()].copy_from_slice(data);
                    s.pending = Some((address, bytes, data.len()));
                    put(&mut s.table, r::REGISTERED, 1);
                    (ErrorBits(0), false, NOTHING, 0)
                })
            }
            Instruction::Action => self.reply_to(id, i, |s| match s.pending.take() {
                Some((address, bytes, n)) => {
                    put(&mut s.table, r::REGISTERED, 0);
                    let (e, changed) = s.write(address, &bytes[..n]);
                    (e, changed, NOTHING, 0)
                }
                None => (ErrorBits::INSTRUCTION, false, NOTHING, 0),
            }),
            Instruction::Reset => self.reply_to(id, i, |s| {
                s.reset();
                (ErrorBits(0), true, NOTHING, 0)
            }),
        }
    }

    /// Runs `act` on the addressed servo (every servo for broadcast) and builds its reply as
    /// its status return level allows (0: PING only, 1: PING and READ, 2: all; never to
    /// broadcast). `act` gives the error bits, whether the EEPROM changed, and the parameters
    /// to return.
    fn reply_to(
        &mut self,
        id: u8,
        instruction: Option<Instruction>,
        mut act: impl FnMut(&mut VirtualServo) -> Outcome,
    ) -> Handled {
        let (mut handled, line) = (Handled::default(), self.line);
        for s in self
            .servos
            .iter_mut()
            .filter(|s| id == BROADCAST || s.id() == id)
            .filter(|s| Self::hears(line, s))
        {
            // the level the instruction arrived under, even if it changes it
            let level = s.get(r::STATUS_RETURN_LEVEL);
            let (errors, changed, params, n) = act(s);
            handled.eeprom_changed |= changed;
            let replies = match instruction {
                Some(Instruction::Ping) => true,
                Some(Instruction::Read) => level >= 1,
                _ => level >= 2,
            };
            if id != BROADCAST && replies {
                // from the ID it has now (a write of the ID answers from the new one)
                let error = s.errors().union(errors);
                handled.reply = Packet::status(s.id(), error, &params[..n]).ok();
            }
        }
        handled
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamixel::protocol::Decoder;

    /// Sends `p` to the chain (through the decoder, as the wire does); returns the reply.
    fn send(chain: &mut VirtualChain, p: Packet) -> Option<Received> {
        let mut d = Decoder::new();
        d.push(p.as_bytes());
        let mut reply = None;
        while let Some(item) = d.decode() {
            reply = chain.handle(&item).reply;
        }
        let reply = reply?;
        let mut d = Decoder::new();
        d.push(reply.as_bytes());
        match d.decode() {
            Some(Decoded::Packet(r)) => Some(r),
            other => panic!("the reply does not decode: {other:?}"),
        }
    }

    fn word(r: &Received) -> u16 {
        u16::from_le_bytes([r.params()[0], r.params()[1]])
    }

    #[test]
    fn poses_parse_by_name_or_as_positions_and_bad_ones_are_named() {
        assert_eq!(parse_pose("sitting", &[13, 1]).unwrap(), [71, 182]);
        assert_eq!(parse_pose("standing", &[1, 40]).unwrap(), [235, 512]);
        assert_eq!(parse_pose("1, 1023", &[1, 2]).unwrap(), [1, 1023]);
        assert!(
            parse_pose("1,1024", &[1, 2])
                .unwrap_err()
                .contains("`1024`")
        );
        assert!(
            parse_pose("1", &[1, 2])
                .unwrap_err()
                .contains("1 positions for 2")
        );
        assert!(
            parse_pose("squatting", &[1])
                .unwrap_err()
                .contains("squatting")
        );
    }

    #[test]
    fn ping_read_and_write_answer_as_an_ax12a_does() {
        let mut c = VirtualChain::new(&[1, 2]);
        let pong = send(&mut c, Packet::ping(2).unwrap()).expect("a reply");
        assert_eq!(
            (pong.id(), pong.error(), pong.params()),
            (2, ErrorBits(0), &[][..])
        );
        assert!(send(&mut c, Packet::ping(BROADCAST).unwrap()).is_none());
        assert!(
            send(&mut c, Packet::ping(3).unwrap()).is_none(),
            "no such servo"
        );
        let model = send(&mut c, Packet::read(1, 0, 2).unwrap()).unwrap();
        assert_eq!(word(&model), super::super::ax12::MODEL_NUMBER);
        let pos = send(&mut c, Packet::read(1, 36, 2).unwrap()).unwrap();
        assert_eq!(word(&pos), 512);
        // read past the table's end: range error
        let bad = send(&mut c, Packet::read(1, 49, 2).unwrap()).unwrap();
        assert_eq!(bad.error(), ErrorBits::RANGE);
        // a write is acknowledged; read-only and out-of-range writes are refused
        let ok = send(&mut c, Packet::write(1, 25, &[1]).unwrap()).unwrap();
        assert_eq!(ok.error(), ErrorBits(0));
        assert_eq!(c.servo(1).unwrap().get(r::LED), 1);
        let ro = send(&mut c, Packet::write(1, 36, &[0, 1]).unwrap()).unwrap();
        assert_eq!(ro.error(), ErrorBits::RANGE);
        let big = send(&mut c, Packet::write(1, 30, &[0x00, 0x04]).unwrap()).unwrap();
        assert_eq!(big.error(), ErrorBits::RANGE, "1024 is beyond 1023");
        // an unknown instruction
        let odd = send(&mut c, Packet::status(1, ErrorBits(0x07), &[]).unwrap()).unwrap();
        assert_eq!(odd.error(), ErrorBits::INSTRUCTION);
    }

    #[test]
    fn a_goal_is_reached_at_the_moving_speed_and_refused_beyond_the_angle_limits() {
        let mut c = VirtualChain::new(&[1]);
        // 100 units of 0.111 rpm = 66.6 deg/s = 227.1 position units per second
        send(&mut c, Packet::write(1, 32, &100u16.to_le_bytes()).unwrap()).unwrap();
        let goal = 512 + 227;
        let ack = send(
            &mut c,
            Packet::write(1, 30, &(goal as u16).to_le_bytes()).unwrap(),
        );
        assert_eq!(ack.unwrap().error(), ErrorBits(0));
        assert_eq!(
            c.servo(1).unwrap().get(r::TORQUE_ENABLE),
            1,
            "a goal turns torque on"
        );
        for _ in 0..50 {
            c.advance(0.01);
        }
        let s = c.servo(1).unwrap();
        let half = f64::from(s.get(r::PRESENT_POSITION));
        assert!(
            (half - (512.0 + 227.1 / 2.0)).abs() <= 1.5,
            "after 0.5 s: {half}"
        );
        assert_eq!(s.get(r::MOVING), 1);
        // present speed: 100 units, counter-clockwise
        assert!((i32::from(s.get(r::PRESENT_SPEED)) - 100).abs() <= 1);
        for _ in 0..60 {
            c.advance(0.01);
        }
        let s = c.servo(1).unwrap();
        assert_eq!(s.get(r::PRESENT_POSITION), goal as u16);
        assert_eq!(s.get(r::MOVING), 0);
        // angle limits 200..800: a goal at 900 is refused and the servo stays
        send(&mut c, Packet::write(1, 6, &[200, 0, 0x20, 0x03]).unwrap()).unwrap();
        let refused = send(&mut c, Packet::write(1, 30, &900u16.to_le_bytes()).unwrap());
        assert_eq!(refused.unwrap().error(), ErrorBits::ANGLE_LIMIT);
        assert_eq!(c.servo(1).unwrap().get(r::GOAL_POSITION), goal as u16);
    }

    #[test]
    fn status_return_level_decides_who_answers() {
        let mut c = VirtualChain::new(&[4]);
        // level 0: only PING answers (the write that sets it still answers under level 2)
        assert!(send(&mut c, Packet::write(4, 16, &[0]).unwrap()).is_some());
        assert!(send(&mut c, Packet::write(4, 25, &[1]).unwrap()).is_none());
        assert!(send(&mut c, Packet::read(4, 36, 2).unwrap()).is_none());
        assert!(send(&mut c, Packet::ping(4).unwrap()).is_some());
        // level 1: READ answers too, WRITE does not
        assert!(send(&mut c, Packet::write(4, 16, &[1]).unwrap()).is_none());
        assert!(send(&mut c, Packet::read(4, 36, 2).unwrap()).is_some());
        assert!(send(&mut c, Packet::write(4, 25, &[0]).unwrap()).is_none());
    }

    #[test]
    fn reg_write_waits_for_action_and_sync_write_reaches_each_servo() {
        let mut c = VirtualChain::new(&[1, 2]);
        for id in [1, 2] {
            send(&mut c, Packet::reg_write(id, 25, &[1]).unwrap()).unwrap();
            assert_eq!(c.servo(id).unwrap().get(r::LED), 0, "not yet");
            assert_eq!(c.servo(id).unwrap().get(r::REGISTERED), 1);
        }
        assert!(send(&mut c, Packet::action(BROADCAST).unwrap()).is_none());
        for id in [1, 2] {
            assert_eq!(c.servo(id).unwrap().get(r::LED), 1);
            assert_eq!(c.servo(id).unwrap().get(r::REGISTERED), 0);
        }
        // ACTION without REG_WRITE: instruction error
        let e = send(&mut c, Packet::action(1).unwrap()).unwrap();
        assert_eq!(e.error(), ErrorBits::INSTRUCTION);
        // SYNC_WRITE goal and speed: each servo takes its own entry, none answers
        let entries: [(u8, &[u8]); 2] = [
            (1, &[0x00, 0x01, 0x50, 0x00]),
            (2, &[0x00, 0x03, 0x60, 0x00]),
        ];
        assert!(send(&mut c, Packet::sync_write(30, 4, &entries).unwrap()).is_none());
        assert_eq!(c.servo(1).unwrap().get(r::GOAL_POSITION), 0x100);
        assert_eq!(c.servo(2).unwrap().get(r::GOAL_POSITION), 0x300);
        assert_eq!(c.servo(2).unwrap().get(r::MOVING_SPEED), 0x60);
    }

    #[test]
    fn id_changes_reset_lock_checksum_errors_and_injected_faults() {
        let mut c = VirtualChain::new(&[1]);
        // a new ID answers from the new ID and changes the EEPROM
        let mut d = Decoder::new();
        d.push(Packet::write(1, 3, &[9]).unwrap().as_bytes());
        let handled = c.handle(&d.decode().unwrap());
        assert!(handled.eeprom_changed);
        assert_eq!(handled.reply.unwrap().id(), 9);
        assert!(c.servo(9).is_some());
        // RESET: back to ID 1
        send(&mut c, Packet::reset(9).unwrap()).unwrap();
        assert!(c.servo(1).is_some());
        // the lock: EEPROM writes refused until power-down, RAM still fine
        send(&mut c, Packet::write(1, 47, &[1]).unwrap()).unwrap();
        let locked = send(&mut c, Packet::write(1, 5, &[10]).unwrap()).unwrap();
        assert_eq!(locked.error(), ErrorBits::RANGE);
        assert_eq!(
            send(&mut c, Packet::write(1, 25, &[1]).unwrap())
                .unwrap()
                .error(),
            ErrorBits(0)
        );
        // a corrupted packet: the servo names the checksum error
        let mut bytes = Packet::write(1, 25, &[0]).unwrap().as_bytes().to_vec();
        bytes[6] ^= 0x01;
        let mut d = Decoder::new();
        d.push(&bytes);
        let item = d.decode().unwrap();
        let reply = c.handle(&item).reply.expect("a checksum error reply");
        assert_eq!(ErrorBits(reply.code()), ErrorBits::CHECKSUM);
        // overheating: reported in every reply, and the shutdown takes the torque away
        send(&mut c, Packet::write(1, 30, &600u16.to_le_bytes()).unwrap()).unwrap();
        c.servo_mut(1).unwrap().inject(Injected {
            overheating: true,
            overload: false,
        });
        c.advance(0.01);
        let hot = send(&mut c, Packet::ping(1).unwrap()).unwrap();
        assert_eq!(hot.error(), ErrorBits::OVERHEATING);
        let s = c.servo(1).unwrap();
        assert_eq!((s.get(r::TORQUE_ENABLE), s.get(r::TORQUE_LIMIT)), (0, 0));
        assert!(s.get(r::PRESENT_TEMPERATURE) > s.get(r::TEMPERATURE_LIMIT));
        // the EEPROM round-trips, and a bad one is refused
        let eeprom = c.servo(1).unwrap().eeprom().to_vec();
        let mut other = VirtualServo::new(5);
        assert!(other.set_eeprom(&eeprom));
        assert_eq!(other.id(), 1);
        assert!(!other.set_eeprom(&eeprom[..10]));
    }

    /// A servo on its own at `at`, torque on with the goal there.
    fn held(at: u16) -> VirtualServo {
        let mut s = VirtualServo::new(1);
        s.place(at);
        s.write(r::TORQUE_ENABLE.address, &[1]);
        s
    }

    fn sensed(position: f64, velocity: f64, effort: f64) -> JointSense {
        JointSense {
            position_units: position,
            velocity_units_s: velocity,
            effort_nm: effort,
        }
    }

    #[test]
    fn the_command_follows_torque_enable_limit_speed_compliance_and_alarms() {
        let mut s = VirtualServo::new(1);
        s.place(300);
        // at power-on: torque off, goal where it stands, full torque limit, no-load speed
        let c = s.command();
        assert!(!c.torque_on);
        assert_eq!(c.goal, 300.0);
        assert_eq!(c.torque_fraction, 1.0);
        assert_eq!(c.speed_limit_units_s, TOP_SPEED_UNITS_S);
        assert_eq!(
            (c.cw_margin, c.ccw_margin, c.cw_slope, c.ccw_slope),
            (1, 1, 32, 32)
        );
        assert_eq!(c.punch, 32);
        // a goal turns the torque on; moving speed 100 (11.1 rpm) is 227.1 units/s
        assert_eq!(
            s.write(r::GOAL_POSITION.address, &400u16.to_le_bytes()).0,
            ErrorBits(0)
        );
        assert_eq!(
            s.write(r::MOVING_SPEED.address, &100u16.to_le_bytes()).0,
            ErrorBits(0)
        );
        assert_eq!(
            s.write(r::TORQUE_LIMIT.address, &512u16.to_le_bytes()).0,
            ErrorBits(0)
        );
        s.write(r::CW_COMPLIANCE_MARGIN.address, &[4, 6, 64, 128]);
        s.write(r::PUNCH.address, &100u16.to_le_bytes());
        let c = s.command();
        assert!(c.torque_on);
        assert_eq!(c.goal, 400.0);
        assert!(
            (c.speed_limit_units_s - 227.1).abs() < 0.1,
            "{}",
            c.speed_limit_units_s
        );
        assert!((c.torque_fraction - 512.0 / 1023.0).abs() < 1e-12);
        assert_eq!(
            (c.cw_margin, c.ccw_margin, c.cw_slope, c.ccw_slope),
            (4, 6, 64, 128)
        );
        assert_eq!(c.punch, 100);
        // a moving speed above the no-load speed is the no-load speed
        s.write(r::MOVING_SPEED.address, &1023u16.to_le_bytes());
        assert_eq!(s.command().speed_limit_units_s, TOP_SPEED_UNITS_S);
        // torque enable 0: off, whatever the rest
        s.write(r::TORQUE_ENABLE.address, &[0]);
        assert!(!s.command().torque_on);
        s.write(r::TORQUE_ENABLE.address, &[1]);
        // an overheating alarm (in the shutdown register by default) takes the torque away at
        // once, before any advance, and the advance then clears both registers
        s.inject(Injected {
            overheating: true,
            overload: false,
        });
        let c = s.command();
        assert!(!c.torque_on);
        assert_eq!(c.torque_fraction, 0.0);
        s.advance(0.01);
        assert_eq!((s.get(r::TORQUE_ENABLE), s.get(r::TORQUE_LIMIT)), (0, 0));
        // an alarm left out of the shutdown register only reports
        let mut t = held(500);
        t.write(r::SHUTDOWN.address, &[0]);
        t.inject(Injected {
            overheating: false,
            overload: true,
        });
        assert!(t.command().torque_on);
        assert!(t.errors().0 & ErrorBits::OVERLOAD.0 != 0);
    }

    #[test]
    fn sensed_speed_and_load_carry_their_direction_in_bit_10_and_scale_to_the_torque_limit() {
        let mut s = held(500);
        // 227.1 units/s counter-clockwise (increasing) is 100 speed units, no direction bit
        s.sense(&sensed(510.4, 227.1, 0.75), 0.01);
        assert_eq!(s.get(r::PRESENT_POSITION), 510);
        assert!((i32::from(s.get(r::PRESENT_SPEED)) - 100).abs() <= 1);
        // half the stall torque against the full limit: 511.5 of 1023
        assert!((i32::from(s.get(r::PRESENT_LOAD)) - 512).abs() <= 1);
        // clockwise: bit 10 on both
        s.sense(&sensed(489.6, -227.1, -0.75), 0.01);
        assert_eq!(s.get(r::PRESENT_POSITION), 490);
        assert_eq!(s.get(r::PRESENT_SPEED) & 0x400, 0x400);
        assert!((i32::from(s.get(r::PRESENT_SPEED) & 0x3FF) - 100).abs() <= 1);
        assert_eq!(s.get(r::PRESENT_LOAD) & 0x400, 0x400);
        assert!(units::load_to_fraction(s.get(r::PRESENT_LOAD)) < -0.49);
        // the load is of the torque limit: the same 0.75 N*m at a limit of half is full load
        s.write(r::TORQUE_LIMIT.address, &512u16.to_le_bytes());
        s.sense(&sensed(500.0, 0.0, 0.75), 0.01);
        assert!(s.get(r::PRESENT_LOAD) >= 1021, "{}", s.get(r::PRESENT_LOAD));
        // a quarter of that limit's torque: a quarter of the scale
        s.sense(&sensed(500.0, 0.0, 1.5 * 512.0 / 1023.0 / 4.0), 0.01);
        assert!((i32::from(s.get(r::PRESENT_LOAD)) - 256).abs() <= 1);
        // beyond the limit (the joint pushed): saturated at 1023, never into the direction bit
        s.sense(&sensed(500.0, 0.0, 3.0), 0.01);
        assert_eq!(s.get(r::PRESENT_LOAD), 1023);
        // still, resting: no speed, no load, and the position held within 0-1023
        s.sense(&sensed(-7.0, 0.0, 0.0), 0.01);
        assert_eq!(
            (
                s.get(r::PRESENT_POSITION),
                s.get(r::PRESENT_SPEED),
                s.get(r::PRESENT_LOAD)
            ),
            (0, 0, 0)
        );
        s.sense(&sensed(1100.0, 0.0, 0.0), 0.01);
        assert_eq!(s.get(r::PRESENT_POSITION), 1023);
        // not a number from the physics: the last reading stays, nothing garbled
        s.sense(&sensed(f64::NAN, f64::INFINITY, f64::NAN), 0.01);
        assert_eq!(
            (
                s.get(r::PRESENT_POSITION),
                s.get(r::PRESENT_SPEED),
                s.get(r::PRESENT_LOAD)
            ),
            (1023, 0, 0)
        );
        // moving: far from the goal, or turning; still within the margin is not moving
        let mut m = held(500);
        m.sense(&sensed(500.4, 0.0, 0.1), 0.01);
        assert_eq!(m.get(r::MOVING), 0);
        m.sense(&sensed(520.0, 0.0, 0.1), 0.01);
        assert_eq!(m.get(r::MOVING), 1);
        m.sense(&sensed(500.0, 50.0, 0.1), 0.01);
        assert_eq!(m.get(r::MOVING), 1);
    }

    #[test]
    fn a_stalled_servo_heats_up_trips_its_alarm_and_cools_at_rest() {
        let mut s = held(500);
        let dt = 0.01;
        // half the stall torque for 30 minutes: it settles near 51 C, no alarm
        for _ in 0..180_000 {
            s.sense(&sensed(500.0, 0.0, 0.75), dt);
        }
        let warm = s.temperature_c();
        assert!((warm - 51.25).abs() < 0.5, "{warm}");
        assert!(s.command().torque_on);
        // a full stall: warmer every minute, the 70 C limit passed after about 186 s of it
        let mut last = s.temperature_c();
        let mut tripped_at = None;
        for step in 1..=60_000u32 {
            s.sense(&sensed(500.0, 0.0, 1.5), dt);
            let t = f64::from(step) * dt;
            if step % 3000 == 0 {
                assert!(s.temperature_c() > last + 1.0, "at {t} s");
                last = s.temperature_c();
            }
            if s.errors().0 & ErrorBits::OVERHEATING.0 != 0 {
                tripped_at = Some(t);
                break;
            }
        }
        let at = tripped_at.expect("the overheating alarm");
        // from 51 C rather than 35 C: sooner than from cold, by the model's own solution
        let expected = THERMAL_TAU_S * ((STALL_STEADY_C - warm) / (STALL_STEADY_C - 70.5)).ln();
        assert!(
            (at - expected).abs() < 2.0,
            "tripped at {at} s, expected {expected}"
        );
        assert_eq!(s.get(r::PRESENT_TEMPERATURE), 71);
        // the shutdown register took the torque off: the joint goes limp
        assert_eq!((s.get(r::TORQUE_ENABLE), s.get(r::TORQUE_LIMIT)), (0, 0));
        assert!(!s.command().torque_on);
        // limp, no effort: it cools toward ambient, the alarm clears below the limit
        for _ in 0..60_000 {
            s.sense(&sensed(480.0, 0.0, 0.0), dt);
        }
        assert!(s.temperature_c() < 70.0 && s.temperature_c() > AMBIENT_C);
        assert_eq!(s.errors(), ErrorBits(0));
        for _ in 0..600_000 {
            s.sense(&sensed(480.0, 0.0, 0.0), dt);
        }
        assert!(
            (s.temperature_c() - AMBIENT_C).abs() < 0.5,
            "{}",
            s.temperature_c()
        );
        // the torque stays off until the host writes it back (as the servo's shutdown does)
        assert!(!s.command().torque_on);
        s.write(r::TORQUE_LIMIT.address, &1023u16.to_le_bytes());
        s.write(r::TORQUE_ENABLE.address, &[1]);
        assert!(s.command().torque_on);
        // and one step of an hour is as stable as many small ones
        let mut big = held(500);
        big.sense(&sensed(500.0, 0.0, 1.5), 3600.0);
        assert!((big.temperature_c() - STALL_STEADY_C).abs() < 0.1);
    }

    #[test]
    fn the_supply_sags_with_the_whole_chains_current() {
        let mut c = VirtualChain::new(&[1, 2, 3]);
        c.set_driven(true);
        let rest = [sensed(512.0, 0.0, 0.0); 3];
        c.sense(&rest, 0.01);
        // 3 x 50 mA through 0.25 ohm: 11.96 V, 120 in 0.1 V
        for s in c.servos() {
            assert_eq!(s.get(r::PRESENT_VOLTAGE), 120);
        }
        // one servo at stall: 1.5 A more on everyone's supply, 0.375 V down, for all three
        let one = [sensed(512.0, 0.0, 1.5), rest[1], rest[2]];
        c.sense(&one, 0.01);
        let volts: Vec<u16> = c
            .servos()
            .iter()
            .map(|s| s.get(r::PRESENT_VOLTAGE))
            .collect();
        assert_eq!(volts, [116, 116, 116]);
        // all three at stall, clockwise: 4.65 A, 10.84 V
        c.sense(&[sensed(512.0, 0.0, -1.5); 3], 0.01);
        let v = c.servos()[2].get(r::PRESENT_VOLTAGE);
        assert_eq!(v, 108);
        let amps: f64 = c.servos().iter().map(VirtualServo::current_a).sum();
        assert!((amps - 4.65).abs() < 1e-9);
        // a servo sensed alone reads its own current only
        let mut s = held(512);
        s.sense(&sensed(512.0, 0.0, 1.5), 0.01);
        assert_eq!(s.get(r::PRESENT_VOLTAGE), 116);
        // a voltage limit above the sagging supply: the input voltage alarm
        s.write(r::MIN_VOLTAGE.address, &[118]);
        s.sense(&sensed(512.0, 0.0, 1.5), 0.01);
        assert_eq!(s.errors(), ErrorBits::INPUT_VOLTAGE);
        s.sense(&sensed(512.0, 0.0, 0.0), 0.01);
        assert_eq!(s.errors(), ErrorBits(0));
    }

    #[test]
    fn a_driven_chain_does_not_move_itself_but_its_alarms_still_act() {
        let mut c = VirtualChain::new(&[1]);
        c.set_driven(true);
        assert!(c.driven());
        send(&mut c, Packet::write(1, 30, &700u16.to_le_bytes()).unwrap()).unwrap();
        for _ in 0..100 {
            c.advance(0.01);
        }
        assert_eq!(
            c.servo(1).unwrap().get(r::PRESENT_POSITION),
            512,
            "not moved"
        );
        let mut out = [MotorCommand::default(); 1];
        c.commands(&mut out);
        assert!(out[0].torque_on);
        assert_eq!(out[0].goal, 700.0);
        // the joint moves it, and a read says where
        c.sense(&[sensed(650.2, 120.0, 0.3)], 0.01);
        let pos = send(&mut c, Packet::read(1, 36, 2).unwrap()).unwrap();
        assert_eq!(word(&pos), 650);
        // an injected overheating shuts the torque off on the next advance
        c.servo_mut(1).unwrap().inject(Injected {
            overheating: true,
            overload: false,
        });
        c.advance(0.01);
        let s = c.servo(1).unwrap();
        assert_eq!((s.get(r::TORQUE_ENABLE), s.get(r::TORQUE_LIMIT)), (0, 0));
        c.commands(&mut out);
        assert!(!out[0].torque_on);
        // not driven: the servo moves itself again
        c.servo_mut(1).unwrap().inject(Injected::default());
        c.set_driven(false);
        send(
            &mut c,
            Packet::write(1, 34, &1023u16.to_le_bytes()).unwrap(),
        )
        .unwrap();
        send(&mut c, Packet::write(1, 30, &700u16.to_le_bytes()).unwrap()).unwrap();
        for _ in 0..100 {
            c.advance(0.01);
        }
        assert_eq!(c.servo(1).unwrap().get(r::PRESENT_POSITION), 700);
    }
}
