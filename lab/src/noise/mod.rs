//! The noise volume's independent f64 reference.

pub mod reference;
