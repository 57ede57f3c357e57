//! The three models this binary serves, each its FMI side only (its physics
//! knows nothing of FMI): the pedal around [`crate::system::PedalSystem`],
//! the bench around [`crate::vehicle::Vehicle`] and the driver around
//! [`crate::scenario`]. The generic layer they plug into is `fmi/`.

pub mod bench;
pub mod driver;
pub mod pedal;
