//! The AX-12A's motor as the physics sees it: a servo command in, a joint motor's set-up out.
//!
//! The model (facts: the AX-12A datasheet, stall torque 1.5 N m and no-load speed 59 rpm at
//! 12 V, compliance margin and slope in position units):
//! - **Profile.** The servo moves a set-point toward the goal at the moving speed (0, or above
//!   the top speed: the top speed, 59 rpm = 6.18 rad/s); the joint is pulled toward the
//!   set-point, which never runs more than [`LEAD_UNITS`] ahead of the joint, so a blocked
//!   joint does not wind up a spring.
//! - **Compliance.** Within the margin of the set-point the motor pushes nothing; beyond it, the
//!   torque grows linearly over the slope (full torque `slope` units past the margin): a spring
//!   of stiffness `torque limit / slope` toward the set-point shifted back by the margin. The
//!   punch (a minimum torque just outside the margin) is not modelled.
//! - **Torque.** At most the torque limit (`torque_fraction * 1.5 N m`), and when the joint turns
//!   the way the motor pushes, less along the torque-speed line (zero at 59 rpm). The motor's
//!   back-EMF damps the joint (1.5 N m / 6.18 rad/s, scaled by the torque limit).
//! - **Torque off.** No drive: only the gearbox's friction (a small Coulomb-like torque).
//!
//! The physics (rapier's joint motor, force-based) applies this implicitly each step, which
//! keeps the stiff, light links stable at a few hundred hertz.

use bica_hw::dynamixel::drive::MotorCommand;
use bica_hw::dynamixel::virtual_servo::TOP_SPEED_UNITS_S;

use bica_hw::units::{RAD_PER_UNIT, units_to_rad};

/// Stall torque at 12 V, N m.
pub const STALL_TORQUE_NM: f64 = 1.5;
/// No-load speed at 12 V, rad/s (59 rpm).
pub const NO_LOAD_SPEED_RAD_S: f64 = 59.0 * 2.0 * std::f64::consts::PI / 60.0;
/// The gearbox's friction when the motor is off, N m.
pub const FRICTION_NM: f64 = 0.02;
/// How far the set-point may run ahead of the joint, units (about 25 degrees).
pub const LEAD_UNITS: f64 = 85.0;

/// What the joint motor is told for one step (joint angles in radians, servo's sense).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorDrive {
    /// Where the spring pulls, rad.
    pub target_rad: f64,
    /// The velocity the damper pulls toward, rad/s.
    pub target_vel_rad_s: f64,
    /// N m / rad.
    pub stiffness: f64,
    /// N m s / rad.
    pub damping: f64,
    /// The most torque the motor may apply this step, N m.
    pub max_torque_nm: f64,
}

/// One servo's motor state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// The profile's set-point, units.
    setpoint: f64,
}

impl Actuator {
    /// A motor whose joint stands at `units`.
    pub fn new(units: f64) -> Self {
        Self { setpoint: units }
    }

    /// The profile's set-point, units.
    pub fn setpoint(&self) -> f64 {
        self.setpoint
    }

    /// The drive for one step of `dt_s`, the joint at `units` turning at `units_s`.
    pub fn drive(&mut self, cmd: &MotorCommand, units: f64, units_s: f64, dt_s: f64) -> MotorDrive {
        let to_rad = units_to_rad;
        if !cmd.torque_on || !cmd.goal.is_finite() {
            // the profile restarts from where the joint is when the torque comes back
            self.setpoint = units;
            return MotorDrive {
                target_rad: to_rad(units),
                target_vel_rad_s: 0.0,
                stiffness: 0.0,
                damping: FRICTION_NM * 20.0,
                max_torque_nm: FRICTION_NM,
            };
        }
        let top = TOP_SPEED_UNITS_S;
        let speed = if cmd.speed_limit_units_s > 0.0 && cmd.speed_limit_units_s.is_finite() {
            cmd.speed_limit_units_s.min(top)
        } else {
            top
        };
        let goal = cmd.goal.clamp(0.0, 1023.0);
        let step = (goal - self.setpoint).clamp(-speed * dt_s, speed * dt_s);
        let moving = step.abs() > 1e-12;
        self.setpoint += step;
        // a blocked joint: the set-point waits for it
        self.setpoint = self.setpoint.clamp(units - LEAD_UNITS, units + LEAD_UNITS);
        let fraction = cmd.torque_fraction.clamp(0.0, 1.0);
        let limit = fraction * STALL_TORQUE_NM;
        let error = self.setpoint - units;
        let (margin, slope) = if error >= 0.0 {
            (f64::from(cmd.ccw_margin), f64::from(cmd.ccw_slope))
        } else {
            (f64::from(cmd.cw_margin), f64::from(cmd.cw_slope))
        };
        let slope_rad = slope.max(1.0) * RAD_PER_UNIT;
        let target = if error.abs() <= margin {
            units
        } else {
            self.setpoint - margin.copysign(error)
        };
        // along the torque-speed line when the joint already turns the way the motor pushes
        let omega = units_s * RAD_PER_UNIT;
        let max_torque = if error * units_s > 0.0 {
            limit * (1.0 - omega.abs() / NO_LOAD_SPEED_RAD_S).max(0.0)
        } else {
            limit
        };
        MotorDrive {
            target_rad: to_rad(target),
            target_vel_rad_s: if moving {
                step / dt_s * RAD_PER_UNIT
            } else {
                0.0
            },
            stiffness: limit / slope_rad,
            damping: limit / NO_LOAD_SPEED_RAD_S,
            max_torque_nm: max_torque,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_set_point_moves_at_the_moving_speed_and_stops_at_the_goal() {
        let mut a = Actuator::new(500.0);
        let mut cmd = MotorCommand::factory_hold(600.0);
        cmd.speed_limit_units_s = 100.0;
        for _ in 0..100 {
            a.drive(&cmd, a.setpoint(), 0.0, 0.01);
        }
        // 1 s at 100 units/s: at the goal, not beyond it
        assert!((a.setpoint() - 600.0).abs() < 1e-9, "{}", a.setpoint());
        let mut b = Actuator::new(500.0);
        b.drive(&cmd, 500.0, 0.0, 0.1);
        assert!((b.setpoint() - 510.0).abs() < 1e-9);
        // speed 0 is the top speed
        let mut c = Actuator::new(0.0);
        c.drive(&MotorCommand::factory_hold(1023.0), 0.0, 0.0, 0.05);
        assert!((c.setpoint() - TOP_SPEED_UNITS_S * 0.05).abs() < 1e-9);
        // a blocked joint: the set-point waits LEAD_UNITS ahead of it
        let mut d = Actuator::new(0.0);
        for _ in 0..10 {
            d.drive(&MotorCommand::factory_hold(1023.0), 0.0, 0.0, 0.05);
        }
        assert_eq!(d.setpoint(), LEAD_UNITS);
    }

    #[test]
    fn the_torque_follows_the_limit_the_compliance_and_the_speed() {
        let mut a = Actuator::new(500.0);
        let d = a.drive(&MotorCommand::factory_hold(500.0), 500.0, 0.0, 0.005);
        assert_eq!(d.max_torque_nm, 1.5);
        assert!((d.stiffness - 1.5 / (32.0 * RAD_PER_UNIT)).abs() < 1e-9);
        // within the margin no spring force: the target is the joint itself
        assert!((d.target_rad - (500.0 - 511.5) * RAD_PER_UNIT).abs() < 1e-12);
        let mut half = MotorCommand::factory_hold(500.0);
        half.torque_fraction = 0.5;
        half.ccw_slope = 64;
        let d = Actuator::new(500.0).drive(&half, 490.0, 0.0, 0.005);
        assert_eq!(d.max_torque_nm, 0.75);
        assert!((d.stiffness - 0.75 / (64.0 * RAD_PER_UNIT)).abs() < 1e-9);
        // 10 units behind with a margin of 1: the spring pulls to 499
        assert!((d.target_rad - (499.0 - 511.5) * RAD_PER_UNIT).abs() < 1e-9);
        // turning toward the goal at half the no-load speed: half the torque
        let half_speed = NO_LOAD_SPEED_RAD_S / 2.0 / RAD_PER_UNIT;
        let d = Actuator::new(500.0).drive(
            &MotorCommand::factory_hold(600.0),
            500.0,
            half_speed,
            0.005,
        );
        assert!((d.max_torque_nm - 0.75).abs() < 1e-9, "{d:?}");
        // braking: full torque
        let d = Actuator::new(500.0).drive(
            &MotorCommand::factory_hold(400.0),
            500.0,
            half_speed,
            0.005,
        );
        assert_eq!(d.max_torque_nm, 1.5);
    }

    #[test]
    fn torque_off_is_limp_and_restarts_from_the_joint() {
        let mut a = Actuator::new(500.0);
        let mut cmd = MotorCommand::factory_hold(800.0);
        cmd.torque_on = false;
        let d = a.drive(&cmd, 420.0, 5.0, 0.005);
        assert_eq!((d.stiffness, d.max_torque_nm), (0.0, FRICTION_NM));
        assert_eq!(a.setpoint(), 420.0);
        // a goal that is no number holds nothing either
        let d = a.drive(&MotorCommand::factory_hold(f64::NAN), 420.0, 0.0, 0.005);
        assert_eq!(d.stiffness, 0.0);
    }
}
