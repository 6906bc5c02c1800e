//! The robot's own body: its servos' present positions as joint angles, by the AX-12A's linear
//! scale (thesis 3.3.1: "joint position encoder values ... transformed to joint angle values via
//! linear scaling"): 1024 steps over 300 degrees, 0 at the middle of the range (raw 511.5 lies
//! half a step past it), positive counter-clockwise, as the robot description counts them.

use bica_hw::units;
use bica_shm_types::servo::{SERVO_COUNT, ServoStates};

/// The robot's joint angles, radians, by servo ID (index = ID - 1); `None` for a servo that did
/// not answer the motor daemon's last read.
pub type JointAngles = [Option<f32>; SERVO_COUNT];

/// The joint angles of one `ServoStates` frame.
pub fn joint_angles(states: &ServoStates) -> JointAngles {
    let mut out = [None; SERVO_COUNT];
    for ((o, &raw), &answered) in out
        .iter_mut()
        .zip(&states.present_position)
        .zip(&states.responded)
    {
        // a position beyond 10 bits is a damaged read, not an angle
        if answered == 1 && raw <= units::MAX_POSITION {
            *o = Some(units::position_to_rad(raw) as f32);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_scale_to_angles() {
        let mut s: ServoStates = bytemuck::Zeroable::zeroed();
        s.responded = [1; SERVO_COUNT];
        s.present_position[0] = 0;
        s.present_position[1] = 1023;
        s.present_position[2] = 512;
        // 820: 820 * 300 / 1023 - 150 = 90.469 degrees
        s.present_position[3] = 820;
        s.present_position[4] = 2000;
        s.responded[5] = 0;
        let a = joint_angles(&s);
        let deg = |i: usize| a[i].map(f32::to_degrees);
        assert!((deg(0).unwrap() + 150.0).abs() < 1e-4);
        assert!((deg(1).unwrap() - 150.0).abs() < 1e-4);
        assert!(
            (deg(2).unwrap() - 0.1466).abs() < 1e-3,
            "half a step past the middle"
        );
        assert!((deg(3).unwrap() - 90.469).abs() < 1e-3);
        assert_eq!(a[4], None, "beyond 10 bits");
        assert_eq!(a[5], None, "no answer");
    }
}
