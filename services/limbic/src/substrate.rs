//! What a region's plane computes on: a dynamic neural field, or a sheet of neural masses with
//! the same connections (thesis Table 4.4 compares the two). Either way a region sets an input,
//! steps, and reads a potential (above 0 where active) and an output rate per cell, so the
//! regions' readings (peaks, centroids, recall, costs) are the same code for both.

use bica_neural::ParamError;
use bica_neural::field::{FieldParams, MassField, MassTiming, NeuralField};
use serde::{Deserialize, Serialize};

/// The computational model of all three regions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// Dynamic neural fields (thesis eq 2.21-2.23): the architecture's model.
    #[default]
    Field,
    /// Neural masses (eq 2.14-2.19) coupled by the fields' kernels: the thesis's comparison.
    Mass,
}

impl ModelKind {
    /// Both, field first.
    pub const ALL: [ModelKind; 2] = [ModelKind::Field, ModelKind::Mass];

    /// The name the configuration uses.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Field => "field",
            ModelKind::Mass => "mass",
        }
    }
}

/// The model and, for neural masses, their synapses' time constants (ms).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelParams {
    /// `field` or `mass`.
    pub kind: ModelKind,
    /// The masses' synapses (not used by fields, whose `tau` is theirs).
    pub mass: MassTiming,
}

impl ModelParams {
    /// The given model with the default timing.
    pub fn of(kind: ModelKind) -> Self {
        Self {
            kind,
            ..Self::default()
        }
    }
}

/// A region's plane on the chosen model (each boxed: the two differ much in size).
#[derive(Debug)]
pub enum Substrate {
    /// A dynamic neural field.
    Field(Box<NeuralField>),
    /// A sheet of neural masses.
    Mass(Box<MassField>),
}

impl Substrate {
    /// At rest, shaped and wired by `params`.
    pub fn new(model: &ModelParams, params: FieldParams) -> Result<Self, ParamError> {
        Ok(match model.kind {
            ModelKind::Field => Substrate::Field(Box::new(NeuralField::new(params)?)),
            ModelKind::Mass => Substrate::Mass(Box::new(MassField::new(params, model.mass)?)),
        })
    }

    /// Which model this is.
    pub fn kind(&self) -> ModelKind {
        match self {
            Substrate::Field(_) => ModelKind::Field,
            Substrate::Mass(_) => ModelKind::Mass,
        }
    }

    /// Advances by `dt_ms` with one input value per cell. Never allocates.
    pub fn step(&mut self, dt_ms: f32, input: &[f32]) {
        match self {
            Substrate::Field(f) => f.step(dt_ms, input),
            Substrate::Mass(m) => m.step(dt_ms, input),
        }
    }

    /// The potential per cell (the field's u; the masses' y1 - y2 + h): above 0 where active.
    pub fn activation(&self) -> &[f32] {
        match self {
            Substrate::Field(f) => f.activation(),
            Substrate::Mass(m) => m.activation(),
        }
    }

    /// The output rate per cell, 0..1.
    pub fn output(&self) -> &[f32] {
        match self {
            Substrate::Field(f) => f.output(),
            Substrate::Mass(m) => m.output(),
        }
    }
}
