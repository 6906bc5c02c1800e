//! The temporal lobe (thesis 3.3.2.3): what the objects are, from their features. Its models
//! are trained offline (`bica perception train`) on the world's labelled samples and loaded by
//! the daemon.
//!
//! - [`mlp`]: the thesis's network, one hidden layer of 10, trained by SGD with momentum.
//! - [`models`]: the colour and shape networks in their versioned file.

pub mod mlp;
pub mod models;
