//! The Bioloid's body: its description ([`description`], the project's URDF read into links and
//! joints with servo IDs), its rigid-body physics in rapier3d ([`physics`]) and the AX-12A motor
//! model that drives each joint ([`actuator`]).

pub mod actuator;
pub mod description;
pub mod physics;
#[cfg(test)]
mod tests;

pub use actuator::Actuator;
pub use description::{Joint, Link, LinkShape, RobotDescription};
pub use physics::{Body, BodyConfig, BodyStatus};

/// Why a robot description or a body was refused.
#[derive(Debug, thiserror::Error)]
pub enum BodyError {
    /// The servo joints or their limits (bica-hw's reading of the same file).
    #[error(transparent)]
    Joints(#[from] bica_hw::bioloid::DescriptionError),
    /// A link cannot be simulated.
    #[error("robot description {path}: link {link}: {why}")]
    Link {
        /// The file.
        path: String,
        /// The link's name.
        link: String,
        /// What is wrong.
        why: String,
    },
    /// A joint cannot be simulated.
    #[error("robot description {path}: joint {joint}: {why}")]
    Joint {
        /// The file.
        path: String,
        /// The joint's name.
        joint: String,
        /// What is wrong.
        why: String,
    },
    /// The body's configuration is unusable.
    #[error("body configuration: {0}")]
    Config(String),
}
