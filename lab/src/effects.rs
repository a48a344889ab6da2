//! The lab's part of each effect (its bench sweep, stiff cases and showcase frame), in one list that a test
//! checks against the product's registry (`sfumato::effects::registry`): an effect the product
//! compiles in without a lab entry fails `every_registered_effect_has_a_lab_entry`.

use crate::harness::bench::BenchFn;
use crate::harness::stability::StabilityCase;
use crate::showcase::ShowcaseFn;

/// One effect's measuring and verifying parts.
#[derive(Clone, Copy)]
pub struct LabEffect {
    /// The effect's `sfumato::Effect::NAME`.
    pub name: &'static str,
    /// Its error-against-time sweep (`bench`, rows `effect=<name>`).
    pub bench: BenchFn,
    /// Its stiff and extreme cases (`stability` and `cargo test`).
    pub stability: fn() -> Vec<StabilityCase>,
    /// Its showcase frame (the `showcase` example; tiers side by side).
    pub showcase: ShowcaseFn,
}

/// The lab entry of every effect compiled in: one line per effect folder of `lab/src/`.
pub fn entries() -> Vec<LabEffect> {
    vec![
        #[cfg(feature = "fog")]
        crate::fog::LAB,
        #[cfg(feature = "flash")]
        crate::flash::LAB,
        #[cfg(feature = "glow")]
        crate::glow::LAB,
        #[cfg(feature = "sky")]
        crate::sky::LAB,
        #[cfg(feature = "water")]
        crate::water::LAB,
    ]
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_registered_effect_has_a_lab_entry() {
        let lab: Vec<&str> = super::entries().iter().map(|e| e.name).collect();
        for name in sfumato::effects::registry::names() {
            // the noise probe is the shared noise volume's debug view: measured by the harness
            if name != "noise_probe" {
                assert!(lab.contains(&name), "{name} has no lab entry");
            }
        }
    }
}
