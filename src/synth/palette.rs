//! The synthetic person's colours: clothing, skin and hair drawn from everyday sets.

use serde::Serialize;

use super::rng::Rng;

/// Clothing and skin colours (0-255 RGB).
#[derive(Clone, Copy, Debug, Serialize)]
pub(crate) struct Palette {
    pub(crate) trousers: [f32; 3],
    pub(crate) shirt: [f32; 3],
    pub(crate) skin: [f32; 3],
    pub(crate) hair: [f32; 3],
    pub(crate) shoes: [f32; 3],
    /// Whether the sleeves reach the wrist (otherwise the forearm is bare).
    pub(crate) long_sleeves: bool,
}

/// Everyday clothing colours (0-255 RGB): jeans, charcoal, khaki, black, brown, grey trousers; shirts in
/// assorted mid tones; a range of skin tones.
pub(crate) fn draw_palette(rng: &mut Rng) -> Palette {
    const TROUSERS: [[f32; 3]; 6] = [
        [48.0, 62.0, 98.0],
        [62.0, 62.0, 68.0],
        [118.0, 102.0, 74.0],
        [36.0, 36.0, 42.0],
        [88.0, 70.0, 54.0],
        [96.0, 98.0, 104.0],
    ];
    const SHIRTS: [[f32; 3]; 7] = [
        [168.0, 44.0, 42.0],
        [44.0, 112.0, 66.0],
        [60.0, 88.0, 150.0],
        [196.0, 170.0, 90.0],
        [120.0, 60.0, 120.0],
        [210.0, 120.0, 60.0],
        [90.0, 130.0, 140.0],
    ];
    const SKIN: [[f32; 3]; 5] = [
        [236.0, 192.0, 160.0],
        [222.0, 170.0, 136.0],
        [196.0, 136.0, 100.0],
        [150.0, 96.0, 64.0],
        [104.0, 66.0, 44.0],
    ];
    const HAIR: [[f32; 3]; 4] = [
        [30.0, 24.0, 20.0],
        [84.0, 56.0, 32.0],
        [150.0, 120.0, 70.0],
        [110.0, 110.0, 110.0],
    ];
    const SHOES: [[f32; 3]; 3] = [[28.0, 28.0, 30.0], [70.0, 44.0, 30.0], [52.0, 52.0, 60.0]];
    let pick = |rng: &mut Rng, set: &[[f32; 3]]| {
        let c = set[rng.index(set.len())];
        let j = rng.range(0.9, 1.1) as f32;
        c.map(|v| (v * j).min(255.0))
    };
    Palette {
        trousers: pick(rng, &TROUSERS),
        shirt: pick(rng, &SHIRTS),
        skin: pick(rng, &SKIN),
        hair: pick(rng, &HAIR),
        shoes: pick(rng, &SHOES),
        long_sleeves: rng.chance(0.5),
    }
}
