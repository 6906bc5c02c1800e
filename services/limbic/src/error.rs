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

/// The numeric checks every region's parameters make: the first bad key is refused by name.
pub(crate) struct Checks {
    region: &'static str,
}

impl Checks {
    pub(crate) fn new(region: &'static str) -> Self {
        Self { region }
    }

    fn each<T: Into<f64> + Copy>(
        &self,
        values: &[(&'static str, T)],
        ok: impl Fn(f64) -> bool,
        why: &'static str,
    ) -> Result<(), ConfigError> {
        match values.iter().find(|(_, v)| !ok((*v).into())) {
            Some((key, _)) => Err(ConfigError::new(self.region, key, why)),
            None => Ok(()),
        }
    }

    /// Each value a finite number.
    pub(crate) fn finite<T: Into<f64> + Copy>(
        &self,
        values: &[(&'static str, T)],
    ) -> Result<(), ConfigError> {
        self.each(values, f64::is_finite, "must be a finite number")
    }

    /// Each value a finite number > 0.
    pub(crate) fn positive<T: Into<f64> + Copy>(
        &self,
        values: &[(&'static str, T)],
    ) -> Result<(), ConfigError> {
        self.each(
            values,
            |v| v.is_finite() && v > 0.0,
            "must be a finite number > 0",
        )
    }

    /// Each value a finite number >= 0.
    pub(crate) fn non_negative<T: Into<f64> + Copy>(
        &self,
        values: &[(&'static str, T)],
    ) -> Result<(), ConfigError> {
        self.each(
            values,
            |v| v.is_finite() && v >= 0.0,
            "must be a finite number >= 0",
        )
    }

    /// Each value in 0..=1.
    pub(crate) fn unit<T: Into<f64> + Copy>(
        &self,
        values: &[(&'static str, T)],
    ) -> Result<(), ConfigError> {
        self.each(values, |v| (0.0..=1.0).contains(&v), "must be in 0..=1")
    }
}
