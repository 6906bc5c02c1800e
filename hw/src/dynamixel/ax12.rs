//! The AX-12A's control table and its units (AX-12A e-manual).
//!
//! 50 bytes: an EEPROM part (addresses 0-23, kept through power cycles) and a RAM part (24-49).
//! Two-byte values are little-endian. What the values mean in radians, rad/s and fractions of
//! the torque is [`crate::units`].

/// Bytes in the control table.
pub const TABLE_SIZE: usize = 50;

/// The model number an AX-12A reports at address 0.
pub const MODEL_NUMBER: u16 = 12;

/// Where a register lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Memory {
    /// Kept through power cycles.
    Eeprom,
    /// Reset at power-up.
    Ram,
}

/// One register of the control table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Register {
    /// Its name, as `bica dxl` spells it.
    pub name: &'static str,
    /// Its first address.
    pub address: u8,
    /// 1 or 2 bytes.
    pub size: u8,
    /// EEPROM or RAM.
    pub memory: Memory,
    /// Whether it can be written.
    pub writable: bool,
    /// The factory value (`None`: set by the servo itself, as present values are).
    pub default: Option<u16>,
    /// The lowest and highest value a write may carry.
    pub range: (u16, u16),
}

const fn reg(
    name: &'static str,
    address: u8,
    size: u8,
    writable: bool,
    default: Option<u16>,
    range: (u16, u16),
) -> Register {
    Register {
        name,
        address,
        size,
        memory: if address < 24 {
            Memory::Eeprom
        } else {
            Memory::Ram
        },
        writable,
        default,
        range,
    }
}

/// The registers.
pub mod registers {
    use super::{Register, reg};

    /// Model number (12).
    pub const MODEL_NUMBER: Register = reg("model_number", 0, 2, false, Some(12), (0, 65535));
    /// Firmware version.
    pub const FIRMWARE: Register = reg("firmware", 2, 1, false, None, (0, 255));
    /// The servo's ID.
    pub const ID: Register = reg("id", 3, 1, true, Some(1), (0, 253));
    /// Baud rate code: baud = 2,000,000 / (value + 1).
    pub const BAUD_RATE: Register = reg("baud_rate", 4, 1, true, Some(1), (0, 254));
    /// Delay before a reply, in 2 us units.
    pub const RETURN_DELAY: Register = reg("return_delay", 5, 1, true, Some(250), (0, 254));
    /// Clockwise angle limit (raw position).
    pub const CW_ANGLE_LIMIT: Register = reg("cw_angle_limit", 6, 2, true, Some(0), (0, 1023));
    /// Counter-clockwise angle limit (raw position).
    pub const CCW_ANGLE_LIMIT: Register = reg("ccw_angle_limit", 8, 2, true, Some(1023), (0, 1023));
    /// Highest temperature before the overheating error, degrees C.
    pub const TEMPERATURE_LIMIT: Register =
        reg("temperature_limit", 11, 1, true, Some(70), (0, 150));
    /// Lowest supply voltage, 0.1 V.
    pub const MIN_VOLTAGE: Register = reg("min_voltage", 12, 1, true, Some(60), (50, 250));
    /// Highest supply voltage, 0.1 V.
    pub const MAX_VOLTAGE: Register = reg("max_voltage", 13, 1, true, Some(140), (50, 250));
    /// Torque at power-up, of 1023.
    pub const MAX_TORQUE: Register = reg("max_torque", 14, 2, true, Some(1023), (0, 1023));
    /// Which instructions get a reply: 0 PING only, 1 PING and READ, 2 all.
    pub const STATUS_RETURN_LEVEL: Register =
        reg("status_return_level", 16, 1, true, Some(2), (0, 2));
    /// Error bits that blink the LED.
    pub const ALARM_LED: Register = reg("alarm_led", 17, 1, true, Some(36), (0, 127));
    /// Error bits that turn the torque off.
    pub const SHUTDOWN: Register = reg("shutdown", 18, 1, true, Some(36), (0, 127));
    /// Torque on (1) or off (0).
    pub const TORQUE_ENABLE: Register = reg("torque_enable", 24, 1, true, Some(0), (0, 1));
    /// LED on (1) or off (0).
    pub const LED: Register = reg("led", 25, 1, true, Some(0), (0, 1));
    /// Clockwise compliance margin.
    pub const CW_COMPLIANCE_MARGIN: Register =
        reg("cw_compliance_margin", 26, 1, true, Some(1), (0, 255));
    /// Counter-clockwise compliance margin.
    pub const CCW_COMPLIANCE_MARGIN: Register =
        reg("ccw_compliance_margin", 27, 1, true, Some(1), (0, 255));
    /// Clockwise compliance slope.
    pub const CW_COMPLIANCE_SLOPE: Register =
        reg("cw_compliance_slope", 28, 1, true, Some(32), (0, 254));
    /// Counter-clockwise compliance slope.
    pub const CCW_COMPLIANCE_SLOPE: Register =
        reg("ccw_compliance_slope", 29, 1, true, Some(32), (0, 254));
    /// Goal position (raw).
    pub const GOAL_POSITION: Register = reg("goal_position", 30, 2, true, None, (0, 1023));
    /// Moving speed (0 = as fast as it goes).
    pub const MOVING_SPEED: Register = reg("moving_speed", 32, 2, true, Some(0), (0, 1023));
    /// Torque limit, of 1023 (starts at max_torque).
    pub const TORQUE_LIMIT: Register = reg("torque_limit", 34, 2, true, None, (0, 1023));
    /// Present position (raw).
    pub const PRESENT_POSITION: Register = reg("present_position", 36, 2, false, None, (0, 1023));
    /// Present speed (bit 10: clockwise).
    pub const PRESENT_SPEED: Register = reg("present_speed", 38, 2, false, None, (0, 2047));
    /// Present load (bit 10: clockwise).
    pub const PRESENT_LOAD: Register = reg("present_load", 40, 2, false, None, (0, 2047));
    /// Present supply voltage, 0.1 V.
    pub const PRESENT_VOLTAGE: Register = reg("present_voltage", 42, 1, false, None, (0, 255));
    /// Present temperature, degrees C.
    pub const PRESENT_TEMPERATURE: Register =
        reg("present_temperature", 43, 1, false, None, (0, 255));
    /// A registered (REG_WRITE) write is waiting for ACTION.
    pub const REGISTERED: Register = reg("registered", 44, 1, false, Some(0), (0, 1));
    /// The servo is moving to its goal.
    pub const MOVING: Register = reg("moving", 46, 1, false, Some(0), (0, 1));
    /// Locks the EEPROM until power-down (1).
    pub const LOCK: Register = reg("lock", 47, 1, true, Some(0), (0, 1));
    /// Least current to the motor.
    pub const PUNCH: Register = reg("punch", 48, 2, true, Some(32), (0, 1023));

    /// Every register, by address.
    pub const ALL: [Register; 32] = [
        MODEL_NUMBER,
        FIRMWARE,
        ID,
        BAUD_RATE,
        RETURN_DELAY,
        CW_ANGLE_LIMIT,
        CCW_ANGLE_LIMIT,
        TEMPERATURE_LIMIT,
        MIN_VOLTAGE,
        MAX_VOLTAGE,
        MAX_TORQUE,
        STATUS_RETURN_LEVEL,
        ALARM_LED,
        SHUTDOWN,
        TORQUE_ENABLE,
        LED,
        CW_COMPLIANCE_MARGIN,
        CCW_COMPLIANCE_MARGIN,
        CW_COMPLIANCE_SLOPE,
        CCW_COMPLIANCE_SLOPE,
        GOAL_POSITION,
        MOVING_SPEED,
        TORQUE_LIMIT,
        PRESENT_POSITION,
        PRESENT_SPEED,
        PRESENT_LOAD,
        PRESENT_VOLTAGE,
        PRESENT_TEMPERATURE,
        REGISTERED,
        MOVING,
        LOCK,
        PUNCH,
    ];
}

impl Register {
    /// The register named `name` (as in [`registers`], lower case).
    pub fn by_name(name: &str) -> Option<Register> {
        registers::ALL.into_iter().find(|r| r.name == name)
    }

    /// The register starting at `address`.
    pub fn at(address: u8) -> Option<Register> {
        registers::ALL.into_iter().find(|r| r.address == address)
    }

    /// Its value in `table` (the whole control table, or a read of it starting at address 0).
    pub fn get(&self, table: &[u8]) -> Option<u16> {
        let a = usize::from(self.address);
        match self.size {
            1 => table.get(a).map(|&b| u16::from(b)),
            _ => Some(u16::from_le_bytes([*table.get(a)?, *table.get(a + 1)?])),
        }
    }

    /// The bytes of `value` for a write, or `None` when it is outside the register's range.
    pub fn encode(&self, value: u16) -> Option<([u8; 2], usize)> {
        if value < self.range.0 || value > self.range.1 {
            return None;
        }
        Some((value.to_le_bytes(), usize::from(self.size)))
    }
}

/// The baud rate a baud-rate code selects: 2,000,000 / (code + 1).
pub fn baud_of_code(code: u8) -> u32 {
    2_000_000 / (u32::from(code) + 1)
}

/// The code whose rate is nearest `baud`, if one is within 2 % of it (what two UARTs tolerate
/// between them): 57,600 finds code 34 (57,142), 1,500,000 none.
pub fn code_of_baud(baud: u32) -> Option<u8> {
    let rate = |c: u8| 2_000_000.0 / (f64::from(c) + 1.0);
    let off = |c: u8| (rate(c) - f64::from(baud)).abs() / f64::from(baud.max(1));
    (0..=254u8)
        .min_by(|&a, &b| off(a).total_cmp(&off(b)))
        .filter(|&c| off(c) <= 0.02)
}

/// The return delay a register value stands for, in microseconds (2 us per unit).
pub fn return_delay_us(value: u8) -> u32 {
    2 * u32::from(value)
}

#[cfg(test)]
mod tests {
    use super::registers::{
        ALL, GOAL_POSITION, MIN_VOLTAGE, PRESENT_TEMPERATURE, PUNCH, RETURN_DELAY,
        STATUS_RETURN_LEVEL,
    };
    use super::*;

    #[test]
    fn the_table_has_the_manuals_addresses_sizes_and_defaults() {
        // contiguous where the manual is, no overlaps, all within 50 bytes
        let mut used = [false; TABLE_SIZE];
        for r in ALL {
            for a in r.address..r.address + r.size {
                assert!(!used[usize::from(a)], "{} overlaps at {a}", r.name);
                used[usize::from(a)] = true;
            }
            assert_eq!(r.memory == Memory::Eeprom, r.address < 24, "{}", r.name);
            assert_eq!(Register::by_name(r.name), Some(r));
            assert_eq!(Register::at(r.address), Some(r));
        }
        assert_eq!((GOAL_POSITION.address, GOAL_POSITION.size), (30, 2));
        assert_eq!((PRESENT_TEMPERATURE.address, PUNCH.address), (43, 48));
        assert_eq!(registers::MODEL_NUMBER.default, Some(super::MODEL_NUMBER));
        assert_eq!(RETURN_DELAY.default, Some(250));
        assert_eq!(STATUS_RETURN_LEVEL.default, Some(2));
        assert_eq!(Register::by_name("goal"), None);
        assert_eq!(Register::at(31), None, "the high byte of goal position");
        // a two-byte value is little-endian
        let mut table = [0u8; TABLE_SIZE];
        table[30] = 0x00;
        table[31] = 0x02;
        assert_eq!(GOAL_POSITION.get(&table), Some(512));
        assert_eq!(GOAL_POSITION.get(&table[..31]), None, "cut short");
        assert_eq!(GOAL_POSITION.encode(512), Some(([0x00, 0x02], 2)));
        assert_eq!(GOAL_POSITION.encode(1024), None);
        assert_eq!(MIN_VOLTAGE.encode(49), None);
    }

    #[test]
    fn baud_codes_follow_2_mbps_over_code_plus_one() {
        assert_eq!(baud_of_code(1), 1_000_000);
        assert_eq!(baud_of_code(3), 500_000);
        assert_eq!(baud_of_code(16), 117_647);
        assert_eq!(baud_of_code(207), 9_615);
        assert_eq!(code_of_baud(1_000_000), Some(1));
        assert_eq!(code_of_baud(117_647), Some(16));
        // 57,600 is 0.8 % from 57,142: the servo and the PC still understand each other
        assert_eq!(code_of_baud(57_600), Some(34));
        // 38,400 is 0.2 % from 38,462 (code 51); 1.5 M and 700 k are far from any rate
        assert_eq!(code_of_baud(38_400), Some(51));
        assert_eq!(code_of_baud(1_500_000), None);
        assert_eq!(code_of_baud(700_000), None);
        assert_eq!(return_delay_us(250), 500);
    }
}
