//! The media a ray is inside: a small fixed-size stack of (material, n) carried with
//! each ray, so nested dielectrics (glass in water) refract by the ratio of the two
//! media at each interface rather than against vacuum.
//!
//! Entering a dielectric (n_g·d < 0) pushes it; leaving one (n_g·d > 0) removes its
//! topmost entry. Outside everything the medium is vacuum, n = 1. The stack holds
//! [`IorStack::CAPACITY`] media; a push beyond that is dropped (the ray then sees the
//! outer media, as if the innermost object were not nested).

/// One medium: the material index and its index of refraction.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Medium {
    material: u32,
    ior: f32,
}

/// The stack of media along a ray's path, innermost on top.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IorStack {
    media: [Medium; IorStack::CAPACITY],
    len: u8,
}

impl Default for IorStack {
    fn default() -> Self {
        Self::VACUUM
    }
}

impl IorStack {
    /// Most media nested at once.
    pub const CAPACITY: usize = 6;

    /// Outside every object: vacuum (n = 1).
    pub const VACUUM: IorStack = IorStack { media: [Medium { material: u32::MAX, ior: 1.0 }; Self::CAPACITY], len: 0 };

    /// Number of media the ray is inside.
    #[must_use]
    pub fn depth(&self) -> usize {
        usize::from(self.len)
    }

    /// The material of the innermost medium, `None` in vacuum.
    #[must_use]
    pub fn top_material(&self) -> Option<u32> {
        self.len.checked_sub(1).map(|i| self.media[usize::from(i)].material)
    }

    /// n of the innermost medium (1 in vacuum).
    #[must_use]
    pub fn ior(&self) -> f32 {
        self.len.checked_sub(1).map_or(1.0, |i| self.media[usize::from(i)].ior)
    }

    /// The stack after entering `material` (index `ior`).
    #[must_use]
    pub fn entered(&self, material: u32, ior: f32) -> IorStack {
        let mut s = *self;
        if s.depth() < Self::CAPACITY {
            s.media[s.depth()] = Medium { material, ior };
            s.len += 1;
        }
        s
    }

    /// The stack after leaving `material`: its innermost entry removed (unchanged if
    /// the ray was not inside it, e.g. a camera inside glass or an open mesh).
    #[must_use]
    pub fn left(&self, material: u32) -> IorStack {
        let mut s = *self;
        if let Some(i) = s.media[..s.depth()].iter().rposition(|m| m.material == material) {
            let len = s.depth();
            // Every entry above i moves down one, over the whole fixed array (those at
            // len and above are vacuum): a copy of len − i − 1 entries was a memmove call.
            for j in 0..Self::CAPACITY - 1 {
                if j >= i {
                    s.media[j] = s.media[j + 1];
                }
            }
            s.media[len - 1] = Self::VACUUM.media[0];
            s.len -= 1;
        }
        s
    }

    /// n on the far side of the interface of `material` for a ray leaving it: the index
    /// of the innermost medium once `material` is left.
    #[must_use]
    pub fn ior_outside(&self, material: u32) -> f32 {
        // `self.left(material).ior()`, read off without building that stack.
        let len = self.depth();
        match self.media[..len].iter().rposition(|m| m.material == material) {
            None => self.ior(),
            Some(0) if len == 1 => 1.0,
            Some(i) if i + 1 == len => self.media[i - 1].ior,
            Some(_) => self.media[len - 1].ior,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glass_in_water_refracts_by_the_ratio() {
        let (water, glass) = (1, 2);
        let air = IorStack::VACUUM;
        assert_eq!(air.ior(), 1.0);
        let in_water = air.entered(water, 1.33);
        assert_eq!((in_water.ior(), in_water.top_material()), (1.33, Some(water)));
        let in_glass = in_water.entered(glass, 1.5);
        assert_eq!(in_glass.ior(), 1.5);
        // Leaving the glass goes back into water, not air.
        assert_eq!(in_glass.ior_outside(glass), 1.33);
        assert_eq!(in_glass.left(glass), in_water);
        assert_eq!(in_water.left(water), air);
    }

    #[test]
    fn leaving_an_unentered_medium_changes_nothing() {
        let s = IorStack::VACUUM.entered(3, 1.5);
        assert_eq!(s.left(7), s);
        assert_eq!(IorStack::VACUUM.left(3), IorStack::VACUUM);
        assert_eq!(IorStack::VACUUM.ior_outside(3), 1.0);
    }

    #[test]
    fn overlapping_media_leave_in_any_order() {
        // Two overlapping spheres: enter a, enter b, leave a, leave b.
        let s = IorStack::VACUUM.entered(1, 1.3).entered(2, 1.6);
        let s = s.left(1);
        assert_eq!((s.ior(), s.depth()), (1.6, 1));
        assert_eq!(s.left(2), IorStack::VACUUM);
    }

    /// `left` as a slice copy of the entries above the one left.
    fn left_by_copy(s: &IorStack, material: u32) -> IorStack {
        let mut s = *s;
        if let Some(i) = s.media[..s.depth()].iter().rposition(|m| m.material == material) {
            let len = s.depth();
            s.media.copy_within(i + 1..len, i);
            s.media[len - 1] = IorStack::VACUUM.media[0];
            s.len -= 1;
        }
        s
    }

    #[test]
    fn leaving_and_the_outer_index_agree_with_a_plain_copy_on_random_paths() {
        // Random walks of entering and leaving four materials (duplicates, overflow and
        // media left out of order included): `left` gives the slice copy's stack, and
        // `ior_outside` that stack's index, to the bit.
        let mut rng = crate::geom::SplitMix64(11);
        let mut seen_depths = [false; IorStack::CAPACITY + 1];
        for _ in 0..2000 {
            let mut s = IorStack::VACUUM;
            for _ in 0..12 {
                let m = (rng.next_u64() % 4) as u32;
                for k in 0..5 {
                    assert_eq!(s.left(k), left_by_copy(&s, k), "{s:?} leaving {k}");
                    assert_eq!(s.ior_outside(k).to_bits(), left_by_copy(&s, k).ior().to_bits(), "{s:?} leaving {k}");
                }
                s = if rng.next_u64().is_multiple_of(3) { s.left(m) } else { s.entered(m, 1.0 + rng.next_f32()) };
                seen_depths[s.depth()] = true;
            }
        }
        assert!(seen_depths.iter().all(|&d| d), "every depth reached: {seen_depths:?}");
    }

    #[test]
    fn overflow_drops_the_innermost_push() {
        let mut s = IorStack::VACUUM;
        for m in 0..IorStack::CAPACITY as u32 {
            s = s.entered(m, 1.0 + m as f32);
        }
        let full = s;
        assert_eq!(s.entered(99, 9.0), full);
        assert_eq!(full.depth(), IorStack::CAPACITY);
    }
}
