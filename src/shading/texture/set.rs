//! [`TextureSet`]: the decoded images of a scene's materials, budgeted before anything
//! is decoded.
//!
//! Every distinct image (a file or embedded bytes, once per colour space) is planned
//! first ([`TextureSet::plan`]): its header gives its size, and its pyramid's bytes
//! ([`pyramid_bytes`]) are checked against the per-texture budget, then the sum over
//! the images against the scene's ([`Limits`]). Only then are the images decoded, in
//! parallel, each decoder held to the per-texture budget as well.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::Arc;

use rayon::prelude::*;

use super::decode::{dimensions, pyramid_bytes};
use super::{MaterialTextures, MipMap, Texture};
use crate::memory::{Bytes, Limits};
use crate::shading::material::Material;
use crate::shading::texture::TextureRef;
use crate::{Error, Result};

/// Decoded textures of a scene's materials, indexed like the materials.
#[derive(Clone, Debug, Default)]
pub struct TextureSet {
    materials: Vec<Option<MaterialTextures>>,
}

/// What identifies a decoded image: its file (or embedded label) and colour space.
type ImageKey = (PathBuf, bool);

/// One distinct image a scene decodes, as read from its header.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlannedImage {
    /// The image file, or the embedded image's label.
    pub path: PathBuf,
    /// Decoded as sRGB colour (else as linear data).
    pub srgb: bool,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Bytes it takes decoded, with its pyramid ([`pyramid_bytes`]).
    pub bytes: u64,
}

/// The distinct images `materials` use, in a fixed order (so that the first error
/// reported is always the same one).
fn wanted(materials: &[Material]) -> BTreeMap<ImageKey, &TextureRef> {
    let mut wanted = BTreeMap::new();
    for r in materials.iter().flat_map(Material::textures).filter(|r| r.procedural.is_none()) {
        wanted.entry((r.path.clone(), r.srgb)).or_insert(r);
    }
    wanted
}

/// The encoded bytes of `r`: embedded, or read from its (regular) file.
fn encoded(r: &TextureRef) -> Result<Cow<'_, [u8]>> {
    match &r.embedded {
        Some(e) => Ok(Cow::Borrowed(&e.bytes[..])),
        None => crate::files::read(&r.path)
            .map(Cow::Owned)
            .map_err(|e| Error::load(&r.path, format!("cannot read texture: {e}"))),
    }
}

/// `r`'s size from its header, checked against the per-texture budget.
fn plan_one(r: &TextureRef, limits: &Limits) -> Result<PlannedImage> {
    let bytes = encoded(r)?;
    let (width, height) =
        dimensions(&bytes).map_err(|e| Error::load(&r.path, format!("cannot decode texture: {e}")))?;
    let need = pyramid_bytes(width, height);
    if need > limits.per_texture {
        return Err(Error::load(
            &r.path,
            format!(
                "texture {width}×{height} needs {} as linear float with its mip maps, over the per-texture \
                 budget of {} (raise it with --texture-budget or [render] texture_budget)",
                Bytes(need),
                Bytes(limits.per_texture)
            ),
        ));
    }
    Ok(PlannedImage { path: r.path.clone(), srgb: r.srgb, width, height, bytes: need })
}

/// Checks the sum of `images` against the scene's texture budget; the error names
/// the largest image.
fn check_total(images: &[PlannedImage], limits: &Limits) -> Result<()> {
    let total: u64 = images.iter().map(|i| i.bytes).sum();
    if total <= limits.textures {
        return Ok(());
    }
    let Some(largest) = images.iter().rev().max_by_key(|i| i.bytes) else { return Ok(()) };
    // The textures' total is the memory limit's when that is the smaller.
    let over = if limits.textures == limits.memory {
        limits.memory_phrase()
    } else {
        format!(
            "the scene's texture budget of {} (raise it with --texture-budget or [render] texture_budget)",
            Bytes(limits.textures)
        )
    };
    let (w, h) = (largest.width, largest.height);
    let message = match images.len() {
        1 => format!("texture {w}×{h} needs {} as linear float with its mip maps, over {over}", Bytes(total)),
        n => format!(
            "the scene's {n} textures need {} together as linear float with their mip maps (this one, the \
             largest, is {w}×{h}: {}), over {over}",
            Bytes(total),
            Bytes(largest.bytes)
        ),
    };
    Err(Error::load(&largest.path, message))
}

impl TextureSet {
    /// Reads the header of every distinct image `materials` use, without decoding
    /// any, and checks each and their sum against `limits`.
    ///
    /// # Errors
    /// [`Error::Load`] naming the image that cannot be read, whose header is broken, or
    /// that is over budget (for the sum: the largest image).
    pub fn plan(materials: &[Material], limits: &Limits) -> Result<Vec<PlannedImage>> {
        let planned: Vec<Result<PlannedImage>> =
            wanted(materials).into_par_iter().map(|(_, r)| plan_one(r, limits)).collect();
        let images = planned.into_iter().collect::<Result<Vec<_>>>()?;
        check_total(&images, limits)?;
        Ok(images)
    }

    /// Plans ([`Self::plan`]), then decodes every distinct image the materials use, in
    /// parallel, once each.
    ///
    /// # Errors
    /// As [`Self::plan`], and [`Error::Load`] naming an image that cannot be decoded.
    pub fn load(materials: &[Material], limits: &Limits) -> Result<Self> {
        Self::plan(materials, limits)?;
        let decoded: HashMap<ImageKey, Arc<MipMap>> = wanted(materials)
            .into_par_iter()
            .map(|(key, r)| {
                let bytes = encoded(r)?;
                let m = MipMap::decode(&bytes, r.srgb, limits.per_texture)
                    .map_err(|e| Error::load(&r.path, format!("cannot decode texture: {e}")))?;
                Ok((key, Arc::new(m)))
            })
            .collect::<Result<_>>()?;
        let texture = |r: &TextureRef| match &r.procedural {
            Some(p) => Texture::procedural((**p).clone(), r),
            None => Texture::image(decoded[&(r.path.clone(), r.srgb)].clone(), r),
        };
        let materials = materials
            .iter()
            .map(|m| {
                if !m.is_textured() {
                    return None;
                }
                let [d, s] = m.model.color_textures();
                let [thickness, factor] = m.model.film_textures();
                Some(MaterialTextures {
                    diffuse: d.map(texture),
                    specular: s.map(texture),
                    emission: m.emission_texture.as_ref().map(texture),
                    normal: m.normal_map.as_ref().map(|n| (texture(&n.texture), n.scale)),
                    bump: m.bump.as_ref().map(|b| (texture(&b.texture), b.scale)),
                    film: [thickness.map(texture), factor.map(texture)],
                })
            })
            .collect();
        Ok(TextureSet { materials })
    }

    /// The textures of material `id`, `None` for untextured materials.
    #[inline]
    #[must_use]
    pub fn get(&self, id: u32) -> Option<&MaterialTextures> {
        self.materials.get(id as usize).and_then(Option::as_ref)
    }

    /// True when no material has textures.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.materials.iter().all(Option::is_none)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;
    use crate::memory::{MIB, MachineMemory};
    use crate::shading::material::{Model, Phong};
    use crate::shading::texture::{Bump, Pattern, Procedural, TexSpace};

    fn dummy() -> Procedural {
        Procedural { pattern: Pattern::Checker, colors: [Rgb::ZERO; 2], space: TexSpace::Uv, frequency: 1.0 }
    }

    fn limits() -> Limits {
        Limits::with_machine(None, None, &MachineMemory::default())
    }

    /// A material whose emission is the image file `path`, in sRGB when `srgb`.
    fn emitting(path: &std::path::Path, srgb: bool) -> Material {
        Material {
            emission_texture: Some(TextureRef {
                procedural: None,
                path: path.into(),
                srgb,
                ..TextureRef::procedural("x", dummy())
            }),
            ..Material::default()
        }
    }

    /// A black `size`×`size` grey PNG.
    fn grey_png(dir: &std::path::Path, name: &str, size: u32) -> PathBuf {
        let path = dir.join(name);
        image::GrayImage::new(size, size).save(&path).unwrap();
        path
    }

    #[test]
    fn untextured_materials_get_nothing_and_images_decode_once() {
        let plain = Material::default();
        let set = TextureSet::load(&[plain.clone(), plain], &limits()).unwrap();
        assert!(set.is_empty() && set.get(0).is_none());
        let m = Material {
            bump: Some(Bump { texture: TextureRef::procedural("n", dummy()), scale: 1.0 }),
            model: Model::Phong(Phong {
                diffuse_texture: Some(TextureRef::procedural("c", dummy())),
                ..Phong::default()
            }),
            ..Material::default()
        };
        let set = TextureSet::load(&[Material::default(), m], &limits()).unwrap();
        assert!(set.get(0).is_none());
        let t = set.get(1).unwrap();
        assert!(t.diffuse.is_some() && t.bump.is_some() && t.normal.is_none());
        // A missing image is an error naming it.
        let m = emitting(std::path::Path::new("/nonexistent/t.png"), true);
        let e = TextureSet::load(&[m], &limits()).unwrap_err().to_string();
        assert_eq!(e, "/nonexistent/t.png: cannot read texture: not found");
    }

    #[test]
    fn images_are_planned_from_their_headers_and_budgeted() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (grey_png(dir.path(), "a.png", 64), grey_png(dir.path(), "b.png", 32));
        let materials = [emitting(&a, true), emitting(&a, false), emitting(&b, true), emitting(&a, true)];
        let plan = TextureSet::plan(&materials, &limits()).unwrap();
        // a.png twice (sRGB and linear), b.png once; 64² → 5461 texels with the pyramid.
        let sizes: Vec<_> = plan.iter().map(|i| (i.width, i.srgb, i.bytes)).collect();
        assert_eq!(sizes, [(64, false, 5461 * 16), (64, true, 5461 * 16), (32, true, 1365 * 16)]);
        // Per texture: a.png is 87 376 B, over a budget of 80 000 B.
        let small = Limits { per_texture: 80_000, ..limits() };
        let e = TextureSet::load(&materials, &small).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "{}: texture 64×64 needs 85.3 KiB as linear float with its mip maps, over the per-texture \
                 budget of 78.1 KiB (raise it with --texture-budget or [render] texture_budget)",
                a.display()
            )
        );
        // Together: 2·87 376 + 21 840 = 196 592 B, over a memory limit of 150 000 B...
        let tight = Limits::with_machine(Some(150_000), Some(8 * MIB), &MachineMemory::default());
        let e = TextureSet::plan(&materials, &tight).unwrap_err().to_string();
        let together = "the scene's 3 textures need 192.0 KiB together as linear float with their mip maps \
                        (this one, the largest, is 64×64: 85.3 KiB), over";
        assert_eq!(
            e,
            format!(
                "{}: {together} the memory limit of 146.5 KiB; raise it with --memory-limit or [render] memory_limit",
                a.display()
            )
        );
        // ... or over the textures' own budget.
        let budget = Limits { memory: u64::MAX, memory_source: None, per_texture: 8 * MIB, textures: 150_000 };
        let e = TextureSet::load(&materials, &budget).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "{}: {together} the scene's texture budget of 146.5 KiB (raise it with --texture-budget or \
                 [render] texture_budget)",
                a.display()
            )
        );
        // Within budget, each image is decoded once per colour space.
        let set = TextureSet::load(&materials, &limits()).unwrap();
        assert!((0..4).all(|m| set.get(m).is_some_and(|t| t.emission.is_some())));
    }
}
