//! The computational neural tissue of the thesis (chapter 2): every limbic region is built from
//! spiking neurons, neural masses and dynamic neural fields, shaped by a few learning rules.
//!
//! A pure library: no I/O, no threads of its own, no allocation inside any `step`, and the same
//! output bit for bit for the same seed. Each element follows the cedar / COSIVINA pattern:
//! plain serde parameters with defaults and validation, construction (`new`) that refuses bad
//! parameters with a [`ParamError`], and a `step` that advances time.

pub mod analysis;
pub mod error;
pub mod fastmath;
pub mod field;
pub mod hodgkin_huxley;
pub mod integrate;
pub mod izhikevich;
pub mod jansen_rit;
pub mod learning;
pub mod network;
pub mod noise;
pub mod synapse;

pub use error::ParamError;
