//! The AX-12A's units, and the one place bica turns them into physical quantities and back.
//!
//! Positions run 0-1023 over 300 degrees; speeds and loads carry their direction in bit 10
//! (set = clockwise). Angles are radians from the middle of the range (raw 511.5), positive
//! counter-clockwise, the direction positions grow. The motor daemon, the robot's pointing, the
//! simulated world and perception all convert here: the integer functions for what crosses the
//! bus, the continuous ones (`units_*`) for the world's joints, which move between raw steps.
//!
//! The Bioloid's left servos are mounted mirror-wise: a left joint at raw `p` stands as its
//! right partner does at [`mirrored`]`(p)`.

use std::f64::consts::{PI, TAU};

/// The highest raw position.
pub const MAX_POSITION: u16 = 1023;

/// The angle the positions span, in degrees.
pub const RANGE_DEG: f64 = 300.0;

/// The raw position of angle 0: the middle of the range.
pub const CENTRE: f64 = 511.5;

/// Radians per raw position step: 300 degrees over 1023 steps.
pub const RAD_PER_UNIT: f64 = RANGE_DEG * PI / 180.0 / MAX_POSITION as f64;

/// Revolutions per minute per unit of moving speed.
pub const RPM_PER_UNIT: f64 = 0.111;

/// A position on the continuous raw scale (between steps, beyond the ends) in radians.
pub fn units_to_rad(units: f64) -> f64 {
    (units - CENTRE) * RAD_PER_UNIT
}

/// An angle on the continuous raw scale, neither rounded nor clamped.
pub fn rad_to_units(rad: f64) -> f64 {
    rad / RAD_PER_UNIT + CENTRE
}

/// The raw position of the mirror-mounted partner servo standing the same way.
pub fn mirrored(raw: u16) -> u16 {
    MAX_POSITION - raw.min(MAX_POSITION)
}

/// [`mirrored`] on the continuous raw scale.
pub fn mirrored_units(units: f64) -> f64 {
    f64::from(MAX_POSITION) - units
}

/// A raw position as an angle in radians from the middle of the range (positive
/// counter-clockwise): 0 and 1023 are -150 and +150 degrees.
pub fn position_to_rad(raw: u16) -> f64 {
    units_to_rad(f64::from(raw.min(MAX_POSITION)))
}

/// The raw position nearest to `rad`, or `None` outside +-150 degrees (or not a number).
pub fn rad_to_position(rad: f64) -> Option<u16> {
    // a rounding error's worth past either end still counts as the end
    let deg = rad.to_degrees() + RANGE_DEG / 2.0;
    if !(-1e-9..=RANGE_DEG + 1e-9).contains(&deg) {
        return None;
    }
    Some((deg.clamp(0.0, RANGE_DEG) * f64::from(MAX_POSITION) / RANGE_DEG).round() as u16)
}

/// A moving-speed value in rad/s (0 stands for "as fast as it goes", returned as 0).
pub fn speed_to_rad_s(raw: u16) -> f64 {
    f64::from(raw & 0x3FF) * RPM_PER_UNIT * TAU / 60.0
}

/// The moving-speed value nearest to `rad_s` (at least 1: 0 would mean "no limit"), or `None`
/// when it is negative, not a number, or beyond the top of the scale (1023 units, 11.9 rad/s).
pub fn rad_s_to_speed(rad_s: f64) -> Option<u16> {
    let units = rad_s * 60.0 / (RPM_PER_UNIT * TAU);
    if !(0.0..=1023.5).contains(&units) {
        return None;
    }
    Some((units.round() as u16).clamp(1, 1023))
}

/// A present speed in rad/s, positive counter-clockwise (bit 10 set = clockwise).
pub fn present_speed_to_rad_s(raw: u16) -> f64 {
    let magnitude = speed_to_rad_s(raw);
    if raw & 0x400 != 0 {
        -magnitude
    } else {
        magnitude
    }
}

/// A present load as a fraction of the maximum torque, positive counter-clockwise.
pub fn load_to_fraction(raw: u16) -> f64 {
    let magnitude = f64::from(raw & 0x3FF) / 1023.0;
    if raw & 0x400 != 0 {
        -magnitude
    } else {
        magnitude
    }
}

/// A voltage register's value in volts (0.1 V units).
pub fn volts(raw: u8) -> f64 {
    f64::from(raw) / 10.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_convert_at_hand_computed_values() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(position_to_rad(0), -150f64.to_radians()));
        assert!(close(position_to_rad(1023), 150f64.to_radians()));
        // 512 is half a step past the middle: 300 / 1023 / 2 degrees
        assert!(close(
            position_to_rad(512),
            (150.0f64 / 1023.0).to_radians()
        ));
        assert_eq!(rad_to_position(0.0), Some(512), "511.5 rounds up");
        assert_eq!(rad_to_position(150f64.to_radians()), Some(1023));
        assert_eq!(rad_to_position(-150f64.to_radians()), Some(0));
        assert_eq!(rad_to_position(2.7), None, "beyond 150 degrees");
        assert_eq!(rad_to_position(f64::NAN), None);
        for raw in [0, 1, 300, 511, 512, 1022, 1023] {
            assert_eq!(rad_to_position(position_to_rad(raw)), Some(raw));
        }
        // 1023 units of 0.111 rpm = 113.553 rpm = 11.891 rad/s
        assert!(close(speed_to_rad_s(1023), 113.553 * TAU / 60.0));
        assert_eq!(rad_s_to_speed(speed_to_rad_s(300)), Some(300));
        assert_eq!(
            rad_s_to_speed(0.0),
            Some(1),
            "never 0, which means no limit"
        );
        assert_eq!(rad_s_to_speed(-1.0), None);
        assert_eq!(rad_s_to_speed(20.0), None);
        // direction in bit 10: clockwise is negative
        assert!(close(
            present_speed_to_rad_s(0x400 | 100),
            -speed_to_rad_s(100)
        ));
        assert!(close(load_to_fraction(1023), 1.0));
        assert!(close(load_to_fraction(0x400 | 512), -512.0 / 1023.0));
        assert!(close(volts(120), 12.0));
    }

    #[test]
    fn the_continuous_scale_agrees_with_the_integer_one() {
        for raw in [0u16, 1, 300, 511, 512, 1022, 1023] {
            let units = f64::from(raw);
            assert!((units_to_rad(units) - position_to_rad(raw)).abs() < 1e-12);
            assert!((rad_to_units(units_to_rad(units)) - units).abs() < 1e-9);
            assert_eq!(mirrored(mirrored(raw)), raw);
            assert_eq!(f64::from(mirrored(raw)), mirrored_units(units));
        }
        assert_eq!(units_to_rad(CENTRE), 0.0);
        assert_eq!(mirrored(2000), 0, "beyond the scale mirrors as its end");
        // one step is 300/1023 degrees
        assert!((RAD_PER_UNIT.to_degrees() - 300.0 / 1023.0).abs() < 1e-12);
    }
}
