//! The one list of effects compiled in (each behind its cargo feature). [`crate::Scene`], the
//! Bevy plugin and the lab read it through [`for_each`]; no other module names an effect.

use super::Effect;

/// Something that does one thing per effect type ([`for_each`] calls it for every effect).
pub trait Visitor {
    /// Called once with each registered effect type.
    fn visit<E: Effect>(&mut self);
}

/// Calls `v.visit::<E>()` for every effect compiled in, in [`super::Stage`] order.
pub fn for_each(v: &mut impl Visitor) {
    v.visit::<crate::noise::NoiseProbe>();
    #[cfg(feature = "sky")]
    v.visit::<crate::effects::sky::Sky>();
    #[cfg(feature = "water")]
    v.visit::<crate::effects::water::Water>();
    #[cfg(feature = "fog")]
    v.visit::<crate::effects::fog::Fog>();
    #[cfg(feature = "flash")]
    v.visit::<crate::effects::flash::Flash>();
    #[cfg(feature = "glow")]
    v.visit::<crate::effects::glow::Glow>();
}

/// The names of every effect compiled in ([`Effect::NAME`]), in [`for_each`] order.
pub fn names() -> Vec<&'static str> {
    struct Names(Vec<&'static str>);
    impl Visitor for Names {
        fn visit<E: Effect>(&mut self) {
            self.0.push(E::NAME);
        }
    }
    let mut n = Names(Vec::new());
    for_each(&mut n);
    n.0
}
