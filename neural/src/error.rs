//! Parameter errors: caught at construction, so a running model never turns into NaN.

/// A parameter that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{model}: {param} = {value} is invalid ({expected})")]
pub struct ParamError {
    /// Which model.
    pub model: &'static str,
    /// Which parameter.
    pub param: &'static str,
    /// Its value, as text.
    pub value: String,
    /// What would be accepted.
    pub expected: &'static str,
}

/// Checks one parameter.
pub(crate) fn check(
    model: &'static str,
    param: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), ParamError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ParamError {
            model,
            param,
            value: value.to_string(),
            expected,
        })
    }
}

/// Checks that every value of an input is finite.
pub(crate) fn check_finite(
    model: &'static str,
    param: &'static str,
    values: &[f64],
) -> Result<(), ParamError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(ParamError {
            model,
            param,
            value: format!("{} at index {i}", values[i]),
            expected: "finite numbers",
        }),
    }
}
