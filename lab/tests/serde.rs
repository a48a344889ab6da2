//! Every settings type and input round-trips through a RON scene file (feature `serde`), and a
//! file that names only some fields takes the type's `Default` for the rest.

use serde::de::DeserializeOwned;
use serde::Serialize;

fn round_trip<T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(name: &str, v: &T) {
    let text = ron::to_string(v).unwrap_or_else(|e| panic!("{name}: {e}"));
    let back: T = ron::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
    assert_eq!(&back, v, "{name} changed through {text}");
}

#[cfg(feature = "glow")]
#[test]
fn glow_presets_round_trip() {
    use sfumato::effects::glow::Glow;
    for (n, g) in [
        ("NATURAL", Glow::NATURAL),
        ("CLASSIC", Glow::CLASSIC),
        ("THRESHOLDED", Glow::THRESHOLDED),
        ("NATURAL_RG11B10", Glow::NATURAL_RG11B10),
    ] {
        round_trip(n, &g);
    }
    let g: Glow = ron::from_str("(intensity: 0.25)").unwrap();
    assert_eq!(
        g,
        Glow {
            intensity: 0.25,
            ..Glow::default()
        }
    );
}

#[cfg(feature = "fog")]
#[test]
fn fog_presets_and_lights_round_trip() {
    use sfumato::effects::fog::{Fog, FogLight};
    for (n, f) in [
        ("INTEGRATED", Fog::INTEGRATED),
        ("CLASSIC", Fog::CLASSIC),
        ("MARCHED", Fog::MARCHED),
        ("MIST", Fog::MIST),
        ("THICK", Fog::THICK),
    ] {
        round_trip(n, &f);
    }
    round_trip("STREET_LIGHT", &FogLight::STREET_LIGHT);
    round_trip("LAVA", &FogLight::LAVA);
    let f: Fog = ron::from_str("(tier: Classic)").unwrap();
    assert_eq!(
        f,
        Fog {
            tier: sfumato::effects::fog::FogTier::Classic,
            ..Fog::default()
        }
    );
}

#[cfg(feature = "flash")]
#[test]
fn flash_presets_and_beams_round_trip() {
    use sfumato::effects::flash::{Flash, FlashBeam};
    for (n, f) in [
        ("ARC", Flash::ARC),
        ("TESLA_COIL", Flash::TESLA_COIL),
        ("STORM_BOLT", Flash::STORM_BOLT),
        ("CLASSIC", Flash::CLASSIC),
    ] {
        round_trip(n, &f);
    }
    round_trip("beam", &FlashBeam::default());
}

#[cfg(feature = "water")]
#[test]
fn water_presets_and_planes_round_trip() {
    use sfumato::effects::water::{Water, WaterPlane};
    for (n, w) in [
        ("CALM_SEA", Water::CALM_SEA),
        ("CLASSIC", Water::CLASSIC),
        ("POOL", Water::POOL),
        ("CHOPPY", Water::CHOPPY),
        ("STORM", Water::STORM),
    ] {
        round_trip(n, &w);
    }
    round_trip("plane", &WaterPlane::DEFAULT);
}

#[cfg(feature = "sky")]
#[test]
fn sky_presets_round_trip() {
    use sfumato::effects::sky::Sky;
    for (n, s) in [
        ("CLEAR_NOON", Sky::CLEAR_NOON),
        ("SCATTERED", Sky::SCATTERED),
        ("OVERCAST", Sky::OVERCAST),
        ("SUNSET", Sky::SUNSET),
        ("FROM_ORBIT", Sky::FROM_ORBIT),
        ("CLASSIC", Sky::CLASSIC),
    ] {
        round_trip(n, &s);
    }
}

#[test]
fn noise_settings_round_trip() {
    use sfumato::noise::{NoiseProbe, NoiseVolumeDesc};
    round_trip("probe", &NoiseProbe::DEFAULT);
    round_trip("ALU probe", &NoiseProbe::ALU);
    round_trip("volume", &NoiseVolumeDesc::default());
}
