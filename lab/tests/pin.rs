//! Bit-exact pins of the default outputs (glow Bloom and Classic, fog's three tiers): a hash of
//! every output pixel's bits per case, compared with the hashes an earlier commit wrote on the
//! same adapter (`tests/pins/<adapter>.txt`). Refactors that must not change a pixel prove it
//! here: pin at the old commit (`SFUMATO_PIN=write cargo test --test pin`), then run the test at
//! the new one on the same adapter. An adapter with no pin file checks that two renders of every
//! case are bit-identical and says that nothing was compared with an older commit.

use std::path::PathBuf;

use glam::DVec3;
use sfumato_lab::context::HeadlessContext;

const F16: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// FNV-1a over the bits of every channel.
fn hash(px: &[[f32; 4]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in px {
        for c in p {
            for b in c.to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

/// A smooth-plus-spiky HDR scene (blobs, a few fireflies, a NaN and an Inf).
fn scene(w: u32, h: u32) -> Vec<[f32; 4]> {
    let mut v = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (u, t) = (
                (f64::from(x) + 0.5) / f64::from(w),
                (f64::from(y) + 0.5) / f64::from(h),
            );
            let b1 = 12.0 * (-((u - 0.35).powi(2) + (t - 0.5).powi(2)) * 150.0).exp();
            let b2 = 3.0 * (-((u - 0.7).powi(2) + (t - 0.3).powi(2)) * 400.0).exp();
            let spark = if (x * 7 + y * 13) % 97 == 0 {
                40.0
            } else {
                0.0
            };
            v.push([
                (b1 + 0.2 * b2 + spark) as f32,
                (0.6 * b1 + b2) as f32,
                (0.2 * b1 + 2.0 * b2 + 0.01) as f32,
                1.0,
            ]);
        }
    }
    v[3] = [f32::NAN, 1.0, 1.0, 1.0];
    v[(w + 5) as usize] = [f32::INFINITY, 0.0, 0.0, 1.0];
    v
}

fn adapter_slug(ctx: &HeadlessContext) -> String {
    ctx.info
        .name
        .to_lowercase()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect::<String>()
        .split('_')
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join("_")
}

/// Every pinned case: (name, output pixels).
fn cases(ctx: &HeadlessContext) -> Vec<(String, Vec<[f32; 4]>)> {
    let mut out = Vec::new();
    #[cfg(feature = "glow")]
    {
        use sfumato::effects::glow::Glow;
        use sfumato_lab::glow::render_glow_in_place;
        let glows = [
            ("natural", Glow::NATURAL),
            ("classic", Glow::CLASSIC),
            ("thresholded", Glow::THRESHOLDED),
            (
                "natural_mips3",
                Glow {
                    mips: 3,
                    ..Glow::NATURAL
                },
            ),
            (
                "natural_mips1",
                Glow {
                    mips: 1,
                    ..Glow::NATURAL
                },
            ),
            (
                "natural_nocap",
                Glow {
                    max_mip_dimension: None,
                    ..Glow::NATURAL
                },
            ),
            ("natural_rg11b10", Glow::NATURAL_RG11B10),
        ];
        // 1100×40 puts level 1 at a quarter of the target under the default 512 px cap.
        for (w, h) in [(97u32, 61u32), (1100, 40)] {
            let color = scene(w, h);
            for (name, g) in glows {
                for in_place in [true, false] {
                    if in_place && !ctx.color_read_write(F16) {
                        continue;
                    }
                    let (px, _) =
                        render_glow_in_place(ctx, g, &color, None, w, h, F16, in_place).unwrap();
                    let path = if in_place { "inplace" } else { "copy" };
                    out.push((format!("glow_{name}_{w}x{h}_{path}"), px));
                }
            }
        }
    }
    #[cfg(feature = "fog")]
    {
        use sfumato::effects::fog::{Fog, FogTier};
        use sfumato_lab::fog::stability::{render_case_path, with_tier, FogCase};
        use sfumato_lab::fog::synthetic::{street_lights, Projection, SyntheticFrame};
        // The presets as a user gets them (Marched: the noise volume, jitter, half resolution),
        // and the ALU-noise full-resolution march the tests use.
        let tiers = [
            ("classic", Fog::CLASSIC, None),
            ("integrated", Fog::INTEGRATED, None),
            ("marched", Fog::MARCHED, None),
            ("marched_alu_full", Fog::INTEGRATED, Some(FogTier::Marched)),
        ];
        for (name, fog, tier) in tiers {
            for proj in [Projection::Standard, Projection::ReverseInfinite] {
                let mut case = FogCase {
                    fog,
                    lights: street_lights(4, DVec3::ZERO),
                    frame: SyntheticFrame::street(48, 32, DVec3::ZERO, proj),
                };
                if let Some(t) = tier {
                    case = with_tier(case, t);
                }
                for in_place in [true, false] {
                    if in_place && !ctx.color_read_write(F16) {
                        continue;
                    }
                    let px = render_case_path(ctx, &case, in_place).unwrap();
                    let path = if in_place { "inplace" } else { "copy" };
                    out.push((format!("fog_{name}_{proj:?}_{path}"), px));
                }
            }
        }
    }
    out
}

#[test]
fn default_outputs_match_the_pinned_hashes() {
    let ctx = HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let dir = std::env::var_os("SFUMATO_PIN_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pins"));
    let file = dir.join(format!("{}.txt", adapter_slug(&ctx)));
    let got: Vec<(String, u64)> = cases(&ctx)
        .into_iter()
        .map(|(n, px)| (n, hash(&px)))
        .collect();
    assert!(got.len() >= 8, "too few pinned cases: {}", got.len());
    if std::env::var("SFUMATO_PIN").as_deref() == Ok("write") {
        std::fs::create_dir_all(&dir).unwrap();
        let text: String = got.iter().map(|(n, h)| format!("{n} {h:016x}\n")).collect();
        std::fs::write(&file, text).unwrap();
        eprintln!("pinned {} cases to {}", got.len(), file.display());
        return;
    }
    match std::fs::read_to_string(&file) {
        Ok(text) => {
            let mut compared = 0;
            for line in text.lines() {
                let (name, want) = line.split_once(' ').expect("`name hash` lines");
                let Some((_, h)) = got.iter().find(|(n, _)| n == name) else {
                    continue; // a feature left out of this build
                };
                assert_eq!(
                    format!("{h:016x}"),
                    want,
                    "{name}: pixels differ from the pin in {}",
                    file.display()
                );
                compared += 1;
            }
            assert_eq!(
                compared,
                got.len(),
                "cases without a pin in {}",
                file.display()
            );
        }
        Err(_) => {
            eprintln!(
                "no pin file {} for this adapter: checking that two renders are bit-identical",
                file.display()
            );
            let again: Vec<u64> = cases(&ctx).iter().map(|(_, px)| hash(px)).collect();
            for ((n, h), h2) in got.iter().zip(again) {
                assert_eq!(*h, h2, "{n}: two renders differ");
            }
        }
    }
}
