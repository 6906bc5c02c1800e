//! The one error of the model: a configuration value it cannot run with.

use bica_neural::ParamError;
use thiserror::Error;

/// A refused configuration value, with the region and key it belongs to.
#[derive(Debug, Error, PartialEq)]
#[error("limbic config: {region}.{key}: {why}")]
pub struct ConfigError {
    /// `amygdala`, `hippocampus`, `basal_ganglia`, ...
    pub region: &'static str,
    /// The key within the region.
    pub key: &'static str,
    /// What is wrong.
    pub why: String,
}

impl ConfigError {
    /// A refusal of `region.key`.
    pub fn new(region: &'static str, key: &'static str, why: impl Into<String>) -> Self {
        Self {
            region,
            key,
            why: why.into(),
        }
    }

    /// A neural element's refusal, under the region's `field` key.
    pub fn from_param(region: &'static str, e: ParamError) -> Self {
        Self::new(region, "field", e.to_string())
    }
}
