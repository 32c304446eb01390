//! Why a part cannot be built or restored, naming the parameter or state field at fault
//! (the FMUs log these messages as they are).

use std::fmt;

/// A parameter or a saved state outside its range; the message names the field and its
/// value, e.g. "parameter `gear` = -1 must be > 0".
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HardwareError(String);

impl HardwareError {
    /// The error with this message.
    pub fn new(message: impl Into<String>) -> Self {
        HardwareError(message.into())
    }

    /// The message: which field, its value, what it must satisfy.
    pub fn message(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for HardwareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for HardwareError {}

/// What a parameter must satisfy besides being finite.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Range {
    /// Nothing more.
    Finite,
    /// > 0.
    Positive,
    /// >= 0.
    NonNegative,
    /// In (0, 1].
    UnitInterval,
}

/// `value` if it is in `range`, else the error "parameter `name` = value must be ..."
/// (a NaN or an infinity is told "must be finite", whatever the range).
pub(crate) fn check(name: &str, value: f64, range: Range) -> Result<f64, HardwareError> {
    let requirement = if !value.is_finite() {
        "finite"
    } else {
        match range {
            Range::Finite => return Ok(value),
            Range::Positive if value > 0.0 => return Ok(value),
            Range::NonNegative if value >= 0.0 => return Ok(value),
            Range::UnitInterval if value > 0.0 && value <= 1.0 => return Ok(value),
            Range::Positive => "> 0",
            Range::NonNegative => ">= 0",
            Range::UnitInterval => "in (0, 1]",
        }
    };
    Err(HardwareError(format!(
        "parameter `{name}` = {value} must be {requirement}"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_names_the_field_its_value_and_the_rule() {
        let e = check("gear", -1.0, Range::Positive).unwrap_err();
        assert_eq!(e.message(), "parameter `gear` = -1 must be > 0");
        assert_eq!(e.to_string(), e.message());
        let e = check("efficiency", 1.5, Range::UnitInterval).unwrap_err();
        assert_eq!(
            e.message(),
            "parameter `efficiency` = 1.5 must be in (0, 1]"
        );
        let e = check("bias", f64::NAN, Range::Finite).unwrap_err();
        assert_eq!(e.message(), "parameter `bias` = NaN must be finite");
        assert!(check("friction", f64::INFINITY, Range::NonNegative).is_err());
        assert_eq!(check("friction", 0.0, Range::NonNegative), Ok(0.0));
    }
}
