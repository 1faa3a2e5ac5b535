//! The sRGB transfer function (IEC 61966-2-1:1999), for 8-bit output of linear radiance.
//!
//! V = 12.92·L for L ≤ 0.0031308, else V = 1.055·L^(1/2.4) − 0.055; 8-bit code
//! ⌊255·V + ½⌋ (round half up) after clamping L to [0, 1]. So 0 → 0, 1 → 255 and
//! 0.5 → V = 0.735357…, 255·V = 187.516… → 188.

/// Encodes linear `l` (clamped to [0, 1]; NaN as 0) to sRGB V in [0, 1].
#[inline]
#[must_use]
pub fn encode(l: f32) -> f32 {
    let l = if l.is_nan() { 0.0 } else { l.clamp(0.0, 1.0) };
    if l <= 0.003_130_8 { 12.92 * l } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 }
}

/// Decodes sRGB V in [0, 1] to linear: V/12.92 for V ≤ 0.04045, else ((V + 0.055)/1.055)^2.4.
#[inline]
#[must_use]
pub fn decode(v: f32) -> f32 {
    if v <= 0.040_45 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
}

/// Linear `l` to an 8-bit sRGB code: ⌊255·encode(l) + ½⌋.
#[inline]
#[must_use]
pub fn to_u8(l: f32) -> u8 {
    (255.0 * encode(l) + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values_encode_exactly() {
        assert_eq!(to_u8(0.0), 0);
        assert_eq!(to_u8(1.0), 255);
        // 1.055·0.5^(1/2.4) − 0.055 = 0.7353569…; ·255 = 187.516 → 188.
        assert!((encode(0.5) - 0.735_357).abs() < 1e-6);
        assert_eq!(to_u8(0.5), 188);
        assert_eq!(to_u8(0.18), 118, "middle grey: 255·0.46135 = 117.64");
        assert_eq!(to_u8(-1.0), 0);
        assert_eq!(to_u8(7.0), 255);
        assert_eq!(to_u8(f32::NAN), 0);
        assert_eq!(to_u8(f32::INFINITY), 255);
    }

    #[test]
    fn encode_is_continuous_at_the_knee_and_inverts() {
        let k = 0.003_130_8f32;
        assert!((12.92 * k - (1.055 * k.powf(1.0 / 2.4) - 0.055)).abs() < 1e-6);
        for i in 0..=100 {
            let l = i as f32 / 100.0;
            assert!((decode(encode(l)) - l).abs() < 1e-5);
        }
        // Every 8-bit code decodes to a value that encodes back to it.
        for code in 0..=255u8 {
            assert_eq!(to_u8(decode(f32::from(code) / 255.0)), code);
        }
    }
}
