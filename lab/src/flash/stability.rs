//! Stiff and extreme cases of the electric flash.

use crate::harness::stability::StabilityCase;

/// Every stiff case of the flash.
pub fn cases() -> Vec<StabilityCase> {
    Vec::new()
}
