//! The motor cortex (thesis section 4.2.5): the basal ganglia's chosen action becomes a gesture,
//! played as a keyframe motion on the robot's servos.
//!
//! - [`mtn`]: ROBOTIS RoboPlus Motion files (`.mtn`), the format Bioloid owners have.
//! - [`gestures`]: the thesis's gestures as a built-in library of motion pages.
//! - [`motion`]: playing a motion's pages in time, with smooth interpolation between keyframes.
//! - [`safety`]: the command watchdog and the answers to the servos' alarms.

pub mod gestures;
pub mod motion;
pub mod mtn;
pub mod safety;
