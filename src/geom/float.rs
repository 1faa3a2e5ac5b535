//! Floating-point error helpers (pbrt-v4, "Managing rounding error").

/// Machine epsilon as pbrt uses it: half the spacing of floats at 1.0 (2⁻²⁴).
pub const MACHINE_EPSILON: f32 = f32::EPSILON * 0.5;

/// γₙ = nε/(1 − nε), the bound on the relative error of n rounded operations.
#[inline]
#[must_use]
pub const fn gamma(n: i32) -> f32 {
    (n as f32 * MACHINE_EPSILON) / (1.0 - n as f32 * MACHINE_EPSILON)
}

/// The next representable float above `v` (+∞ stays, −0 goes to the smallest positive).
#[inline]
#[must_use]
pub fn next_float_up(v: f32) -> f32 {
    if v.is_infinite() && v > 0.0 {
        return v;
    }
    let v = if v == -0.0 { 0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v >= 0.0 { bits + 1 } else { bits - 1 };
    f32::from_bits(bits)
}

/// The next representable float below `v` (−∞ stays, +0 goes to the smallest negative).
#[inline]
#[must_use]
pub fn next_float_down(v: f32) -> f32 {
    if v.is_infinite() && v < 0.0 {
        return v;
    }
    let v = if v == 0.0 { -0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v > 0.0 { bits - 1 } else { bits + 1 };
    f32::from_bits(bits)
}

/// How many representable floats lie between `a` and `b`: 0 when they are equal
/// (+0 and −0 too), 1 for neighbours, counted across zero; `u32::MAX` when either is
/// NaN. The measure for "equal within n ulps" when rounding, not the value, may differ.
#[must_use]
pub fn ulps_between(a: f32, b: f32) -> u32 {
    if a.is_nan() || b.is_nan() {
        return u32::MAX;
    }
    // Floats ordered as integers: non-negative ones by their bits, negative ones mirrored.
    let key = |x: f32| {
        let bits = i64::from(x.to_bits() as i32);
        if bits < 0 { i64::from(i32::MIN) - bits } else { bits }
    };
    u32::try_from((key(a) - key(b)).unsigned_abs()).unwrap_or(u32::MAX)
}

/// The spacing of floats at `x`: the distance from `|x|` to the next float up.
#[must_use]
pub fn ulp(x: f32) -> f32 {
    let a = x.abs();
    next_float_up(a) - a
}

/// Test helper: `a` and `b` within `max_ulps` ([`ulps_between`]), else a panic saying
/// both values, their distance and `why` that tolerance.
#[cfg(test)]
#[track_caller]
pub(crate) fn assert_ulps(a: f32, b: f32, max_ulps: u32, why: &str) {
    let d = ulps_between(a, b);
    assert!(d <= max_ulps, "{a:e} and {b:e} are {d} ulps apart, more than {max_ulps} ({why})");
}

/// Test helper: vectors equal within `max_ulps` per component, in ulps of the larger
/// of the two vectors' largest components (a component that should be 0 may come out
/// as ±1e-9 from a different rounding: ulps of 0 itself would reject that).
#[cfg(test)]
#[track_caller]
pub(crate) fn assert_vec_ulps(a: glam::Vec3, b: glam::Vec3, max_ulps: u32, why: &str) {
    let scale = ulp(a.abs().max_element().max(b.abs().max_element()));
    let worst = (a - b).abs().max_element() / scale;
    assert!(
        worst <= max_ulps as f32,
        "{a} and {b} differ by {worst} ulps of their largest component, more than {max_ulps} ({why})"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ulps_count_floats_between() {
        assert_eq!(ulps_between(1.0, 1.0), 0);
        assert_eq!(ulps_between(0.0, -0.0), 0);
        assert_eq!(ulps_between(1.0, next_float_up(1.0)), 1);
        assert_eq!(ulps_between(next_float_down(1.0), 1.0), 1);
        assert_eq!(ulps_between(0.99999994, 1.0), 1, "the AVX2 t of the Embree unit test");
        assert_eq!(ulps_between(f32::from_bits(1), -f32::from_bits(1)), 2, "across zero");
        assert_eq!(ulps_between(-1.0, -next_float_up(1.0)), 1);
        assert_eq!(ulps_between(f32::MAX, f32::INFINITY), 1);
        assert_eq!(ulps_between(f32::NAN, 1.0), u32::MAX);
        assert_eq!(ulps_between(f32::NEG_INFINITY, f32::INFINITY), 2 * 0x7f80_0000);
        assert_eq!(ulp(1.0), f32::EPSILON);
        assert_eq!(ulp(-2.0), 2.0 * f32::EPSILON);
    }

    #[test]
    #[should_panic(expected = "2 ulps apart, more than 1 (why)")]
    fn assert_ulps_says_why() {
        assert_ulps(1.0, next_float_up(next_float_up(1.0)), 1, "why");
    }

    #[test]
    fn next_float_steps_one_ulp() {
        assert_eq!(next_float_up(1.0), 1.0 + f32::EPSILON);
        assert_eq!(next_float_down(1.0), 1.0 - f32::EPSILON / 2.0);
        assert_eq!(next_float_up(0.0), f32::from_bits(1));
        assert_eq!(next_float_up(-0.0), f32::from_bits(1));
        assert_eq!(next_float_down(0.0), -f32::from_bits(1));
        assert_eq!(next_float_up(-1.0), -1.0 + f32::EPSILON / 2.0);
        assert_eq!(next_float_up(f32::INFINITY), f32::INFINITY);
        assert_eq!(next_float_down(f32::NEG_INFINITY), f32::NEG_INFINITY);
        assert_eq!(next_float_up(f32::MAX), f32::INFINITY);
    }

    #[test]
    fn gamma_matches_definition() {
        assert_eq!(gamma(0), 0.0);
        let g3 = 3.0 * MACHINE_EPSILON / (1.0 - 3.0 * MACHINE_EPSILON);
        assert_eq!(gamma(3), g3);
        assert!(gamma(7) > 7.0 * MACHINE_EPSILON);
    }
}
