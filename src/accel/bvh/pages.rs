//! Huge pages for the tree's two big arrays, nodes and blocks.
//!
//! Incoherent rays touch nodes and blocks all over tens of megabytes (about 44 MB
//! for the dragon); with 4 KiB pages nearly every block a ray tests costs a TLB
//! miss and a page walk. On Linux an array of at least [`MIN_BYTES`] therefore
//! lives in an anonymous mapping marked `MADV_HUGEPAGE` before anything is written
//! to it, so that transparent huge pages (in the kernel's `madvise` or `always`
//! mode) back it with 2 MiB pages as it is filled. Embree does the same with its
//! own arrays, so the two backends are compared on equal terms.
//!
//! Smaller arrays, other systems, or a mapping the kernel refuses, get an ordinary
//! vector: the tree is the same either way, only where its bytes live differs. The
//! mapping is `memmap2`'s and the typed view `bytemuck`'s, so none of this needs
//! `unsafe` here.

use std::fmt;
use std::ops::Deref;

use bytemuck::Pod;
use rayon::prelude::*;

/// Size of the huge pages asked for (x86-64 and aarch64 with 4 KiB base pages).
pub const HUGE_PAGE: usize = 2 << 20;

/// Arrays smaller than this stay on ordinary pages (a mapping per small tree would
/// only cost system calls and address space, and gain nothing).
pub const MIN_BYTES: usize = HUGE_PAGE;

/// Where an array's elements live; see the module docs.
enum Storage<T> {
    /// An ordinary allocation.
    Heap(Vec<T>),
    /// An anonymous mapping marked for huge pages, holding `len` elements.
    #[cfg(target_os = "linux")]
    Huge { map: memmap2::MmapMut, len: usize },
}

/// A fixed-length array of plain-data elements, on huge pages when it is large
/// (see the module docs). Dereferences to a slice.
pub struct PageArray<T> {
    storage: Storage<T>,
}

impl<T: Pod + Send + Sync> PageArray<T> {
    /// The array of `f(0), …, f(n − 1)`, computed in parallel, on huge pages when
    /// `huge` and the array is at least [`MIN_BYTES`].
    pub fn from_fn(n: usize, huge: bool, f: impl Fn(usize) -> T + Sync + Send) -> Self {
        #[cfg(target_os = "linux")]
        if huge && let Some(mut map) = huge_mapping(n * size_of::<T>()) {
            let items: &mut [T] = bytemuck::cast_slice_mut(&mut map[..n * size_of::<T>()]);
            items.par_iter_mut().enumerate().for_each(|(i, item)| *item = f(i));
            return PageArray { storage: Storage::Huge { map, len: n } };
        }
        #[cfg(not(target_os = "linux"))]
        let _ = huge;
        PageArray { storage: Storage::Heap((0..n).into_par_iter().map(f).collect()) }
    }

    /// A copy of `items`, on huge pages when `huge` and it is large enough.
    pub fn copy(items: &[T], huge: bool) -> Self {
        Self::from_fn(items.len(), huge, |i| items[i])
    }

    /// True when the elements live in memory marked for huge pages.
    pub fn is_huge(&self) -> bool {
        match &self.storage {
            Storage::Heap(_) => false,
            #[cfg(target_os = "linux")]
            Storage::Huge { .. } => true,
        }
    }

    /// Bytes of memory the elements take (a mapping's whole pages).
    pub fn bytes(&self) -> usize {
        match &self.storage {
            Storage::Heap(v) => v.capacity() * size_of::<T>(),
            #[cfg(target_os = "linux")]
            Storage::Huge { map, .. } => map.len(),
        }
    }
}

/// A zeroed anonymous mapping of at least `bytes` bytes marked `MADV_HUGEPAGE`,
/// or none when the array is small or the kernel refuses the mapping. A refused
/// advice (no THP support) keeps the mapping: it then holds ordinary pages.
#[cfg(target_os = "linux")]
fn huge_mapping(bytes: usize) -> Option<memmap2::MmapMut> {
    if bytes < MIN_BYTES {
        return None;
    }
    let map = memmap2::MmapOptions::new().len(bytes).map_anon().ok()?;
    // Nothing has touched the pages yet, so they are faulted in as huge ones.
    let _ = map.advise(memmap2::Advice::HugePage);
    Some(map)
}

impl<T: Pod> Deref for PageArray<T> {
    type Target = [T];

    #[inline]
    fn deref(&self) -> &[T] {
        match &self.storage {
            Storage::Heap(v) => v,
            #[cfg(target_os = "linux")]
            Storage::Huge { map, len } => bytemuck::cast_slice(&map[..len * size_of::<T>()]),
        }
    }
}

impl<T: Pod> std::ops::DerefMut for PageArray<T> {
    #[inline]
    fn deref_mut(&mut self) -> &mut [T] {
        match &mut self.storage {
            Storage::Heap(v) => v,
            #[cfg(target_os = "linux")]
            Storage::Huge { map, len } => bytemuck::cast_slice_mut(&mut map[..*len * size_of::<T>()]),
        }
    }
}

impl<T: Pod + Send + Sync> Clone for PageArray<T> {
    /// A copy on the same kind of pages.
    fn clone(&self) -> Self {
        Self::copy(self, self.is_huge())
    }
}

impl<T: Pod + fmt::Debug> fmt::Debug for PageArray<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_hold_their_elements_on_either_kind_of_pages() {
        let small = PageArray::from_fn(1000, true, |i| i as u32 * 3);
        assert!(!small.is_huge(), "arrays under MIN_BYTES stay on the heap");
        assert_eq!(small.len(), 1000);
        assert!(small.iter().enumerate().all(|(i, &x)| x == i as u32 * 3));

        let n = 3 * MIN_BYTES / 4 + 5; // u32s: 3 MiB and 20 bytes, not a page multiple
        let huge = PageArray::from_fn(n, true, |i| i as u32 ^ 0x5a5a);
        let heap = PageArray::from_fn(n, false, |i| i as u32 ^ 0x5a5a);
        assert!(!heap.is_huge());
        assert_eq!(huge.is_huge(), cfg!(target_os = "linux"));
        assert_eq!(huge.len(), n);
        assert_eq!(&*huge, &*heap);
        let copy = huge.clone();
        assert_eq!(copy.is_huge(), huge.is_huge());
        assert_eq!(&*copy, &*huge);
        assert!(huge.bytes() >= n * 4 && huge.bytes() < n * 4 + 4096);
        assert!(PageArray::<u32>::from_fn(0, true, |_| 0).is_empty());
    }

    #[test]
    fn writes_through_the_mutable_view_land() {
        let mut a = PageArray::from_fn(MIN_BYTES, true, |_| 0u8);
        a[MIN_BYTES - 1] = 7;
        a[0] = 1;
        assert_eq!((a[0], a[1], a[MIN_BYTES - 1]), (1, 0, 7));
    }

    /// A tree big enough for huge pages gets them on Linux, and moving it to
    /// ordinary pages (and back) changes no answer, bit for bit.
    #[test]
    fn trees_on_either_kind_of_pages_answer_alike() {
        use rand::SeedableRng;

        use crate::accel::Accel;
        use crate::accel::bvh::tests_random::{random_ray, soup};
        use crate::accel::bvh::{Block, Bvh, BvhOptions};
        use crate::geom::Shape;

        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
        // 60k triangles: over 12k blocks, so the blocks alone pass MIN_BYTES.
        let shapes = vec![Shape::Triangles(std::sync::Arc::new(soup(&mut rng, 60_000)))];
        let huge = Bvh::build(&shapes, &BvhOptions::default());
        assert!(huge.block_count() * size_of::<Block>() >= MIN_BYTES);
        assert_eq!(huge.huge_pages(), cfg!(target_os = "linux"));
        let mut small = huge.clone();
        assert_eq!(small.huge_pages(), huge.huge_pages(), "a clone keeps its kind of pages");
        small.set_huge_pages(false);
        assert!(!small.huge_pages());
        assert!(small.memory_bytes() <= huge.memory_bytes() + 2 * 4096);
        let rays: Vec<_> = (0..2000).map(|_| random_ray(&mut rng, &shapes)).collect();
        let bits = |bvh: &Bvh| -> Vec<_> {
            rays.iter().map(|r| (bvh.intersect(r).map(|h| (h.t.to_bits(), h.prim_id)), bvh.occluded(r))).collect()
        };
        let expected = bits(&huge);
        assert!(expected.iter().filter(|(h, _)| h.is_some()).count() > 200, "too few hits to compare");
        assert_eq!(bits(&small), expected);
        small.set_huge_pages(true);
        assert_eq!(small.huge_pages(), huge.huge_pages());
        assert_eq!(bits(&small), expected);
    }

    /// The mapping is eligible for huge pages, as the kernel reports it in
    /// `/proc/self/smaps`, whenever transparent huge pages are not off.
    #[cfg(target_os = "linux")]
    #[test]
    fn large_arrays_are_eligible_for_huge_pages() {
        let Ok(mode) = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled") else { return };
        if mode.contains("[never]") {
            return;
        }
        let a = PageArray::from_fn(8 * HUGE_PAGE, true, |_| 1u8);
        assert!(a.is_huge());
        let addr = a.as_ptr() as usize + 4 * HUGE_PAGE;
        let smaps = std::fs::read_to_string("/proc/self/smaps").expect("smaps");
        let mut inside = false;
        let mut eligible = None;
        for line in smaps.lines() {
            let range = line.split_whitespace().next().and_then(|r| r.split_once('-'));
            if let Some((lo, hi)) = range
                && let (Ok(lo), Ok(hi)) = (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
            {
                inside = (lo..hi).contains(&addr);
            } else if inside && let Some(flag) = line.strip_prefix("THPeligible:") {
                eligible = Some(flag.trim() == "1");
            }
        }
        assert_eq!(eligible, Some(true), "the array's mapping is not eligible for huge pages (THP {})", mode.trim());
        assert!(a.iter().all(|&b| b == 1));
    }
}
