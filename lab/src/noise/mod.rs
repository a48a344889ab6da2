//! The noise volume's independent f64 reference and its showcase frame.

pub mod reference;
pub mod showcase;
