//! glTF materials and textures to snell's Whitted models (the mapping is tabled in
//! the [`gltf`](crate::scene::load::gltf) module's documentation).
//!
//! Materials are converted when a primitive first uses them; unused ones are not
//! carried. Texture images are only referenced, never decoded here: an image that is
//! missing, outside the model's folder or not a regular file (a FIFO, a device), or
//! that has no source at all, is a warning and the texture is dropped, so the
//! untextured factor shows.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use serde::Deserialize;
use serde_json::Value;

use super::doc::Doc;
use crate::scene::load::diag::Warnings;
use crate::scene::load::uri::{UriTarget, gltf_uri};
use crate::shading::ior::Ior;
use crate::shading::material::{Attenuation, Conductor, Dielectric, Material, Model, Phong};
use crate::shading::texture::{EmbeddedImage, NormalMap, TextureRef, UvTransform, Wrap};
use crate::shading::thin_film::ThinFilm;
use crate::{Error, Result, files};

/// Metallic at or above this is a metal.
pub(crate) const METAL_THRESHOLD: f32 = 0.5;
/// Metals smoother than this are polished conductors (perfect specular reflection).
pub(crate) const MIRROR_ROUGHNESS: f32 = 0.3;
/// Specular reflectance of dielectrics at normal incidence (n = 1.5).
const DIELECTRIC_F0: f32 = 0.04;

fn one() -> f32 {
    1.0
}
fn ones3() -> [f32; 3] {
    [1.0; 3]
}
fn ones4() -> [f32; 4] {
    [1.0; 4]
}
fn ones2() -> [f32; 2] {
    [1.0; 2]
}
fn default_ior() -> f32 {
    1.5
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct TexInfo {
    index: usize,
    #[serde(default)]
    tex_coord: u64,
    #[serde(default = "one")]
    scale: f32,
    #[serde(default)]
    extensions: Option<Value>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct TexTransform {
    #[serde(default)]
    offset: [f32; 2],
    #[serde(default)]
    rotation: f32,
    #[serde(default = "ones2")]
    scale: [f32; 2],
    tex_coord: Option<u64>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Pbr {
    #[serde(default = "ones4")]
    base_color_factor: [f32; 4],
    base_color_texture: Option<TexInfo>,
    #[serde(default = "one")]
    metallic_factor: f32,
    #[serde(default = "one")]
    roughness_factor: f32,
}

impl Default for Pbr {
    fn default() -> Self {
        Pbr { base_color_factor: [1.0; 4], base_color_texture: None, metallic_factor: 1.0, roughness_factor: 1.0 }
    }
}

#[derive(Deserialize, Default)]
#[serde(rename_all = "camelCase")]
struct Transmission {
    #[serde(default)]
    transmission_factor: f32,
}

#[derive(Deserialize)]
struct IorExt {
    #[serde(default = "default_ior")]
    ior: f32,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Volume {
    #[serde(default)]
    thickness_factor: f32,
    attenuation_distance: Option<f32>,
    #[serde(default = "ones3")]
    attenuation_color: [f32; 3],
}

#[derive(Deserialize)]
struct Dispersion {
    #[serde(default)]
    dispersion: f32,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Iridescence {
    #[serde(default)]
    iridescence_factor: f32,
    iridescence_texture: Option<TexInfo>,
    #[serde(default = "film_ior")]
    iridescence_ior: f32,
    #[serde(default = "film_min")]
    iridescence_thickness_minimum: f32,
    #[serde(default = "film_max")]
    iridescence_thickness_maximum: f32,
    iridescence_thickness_texture: Option<TexInfo>,
}

fn film_ior() -> f32 {
    1.3
}
fn film_min() -> f32 {
    100.0
}
fn film_max() -> f32 {
    400.0
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct EmissiveStrength {
    #[serde(default = "one")]
    emissive_strength: f32,
}

#[derive(Deserialize, Default)]
struct Extensions {
    #[serde(rename = "KHR_materials_transmission")]
    transmission: Option<Transmission>,
    #[serde(rename = "KHR_materials_ior")]
    ior: Option<IorExt>,
    #[serde(rename = "KHR_materials_volume")]
    volume: Option<Volume>,
    #[serde(rename = "KHR_materials_dispersion")]
    dispersion: Option<Dispersion>,
    #[serde(rename = "KHR_materials_emissive_strength")]
    emissive_strength: Option<EmissiveStrength>,
    #[serde(rename = "KHR_materials_iridescence")]
    iridescence: Option<Iridescence>,
}

#[derive(Deserialize, Default)]
#[serde(rename_all = "camelCase")]
struct MaterialJson {
    name: Option<String>,
    #[serde(default)]
    pbr_metallic_roughness: Pbr,
    normal_texture: Option<TexInfo>,
    emissive_texture: Option<TexInfo>,
    #[serde(default)]
    emissive_factor: [f32; 3],
    #[serde(default)]
    double_sided: bool,
    #[serde(default)]
    extensions: Extensions,
}

/// A UV set a material's texture reads: `texCoord` (or its `KHR_texture_transform`
/// override), unchecked: whether a primitive has that set is for the primitive to say.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct UvUse {
    /// The set index from the file.
    pub set: u64,
    /// The texture slot, as glTF names it (`baseColorTexture`, ...).
    pub slot: &'static str,
}

/// What a material asks of the primitives that use it.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Needs {
    /// The material, for messages: its name, else `material N`.
    pub material: String,
    /// UV sets its textures read, each once, in increasing order.
    pub uv_sets: Vec<UvUse>,
    /// The UV set of its normal map (tangents are then needed).
    pub normal_map_set: Option<u64>,
}

/// A material's texture slot: its glTF name and whether its texels are sRGB colours.
#[derive(Clone, Copy)]
struct Slot {
    name: &'static str,
    srgb: bool,
}

const BASE_COLOR: Slot = Slot { name: "baseColorTexture", srgb: true };
const EMISSIVE: Slot = Slot { name: "emissiveTexture", srgb: true };
const NORMAL: Slot = Slot { name: "normalTexture", srgb: false };
const IRIDESCENCE: Slot = Slot { name: "iridescenceTexture", srgb: false };
const IRIDESCENCE_THICKNESS: Slot = Slot { name: "iridescenceThicknessTexture", srgb: false };

/// An image resolved to a file (or a name for an embedded one) and its bytes if embedded.
type ResolvedImage = (PathBuf, Option<EmbeddedImage>);

/// Converts the materials a document's primitives use, once each.
pub(crate) struct Materials<'a> {
    doc: &'a Doc,
    /// glTF material index → (scene material index, needs).
    converted: Vec<Option<(u32, Needs)>>,
    default: Option<u32>,
    /// Resolved images: `None` not yet looked at, `Some(None)` unusable.
    images: Vec<Option<Option<ResolvedImage>>>,
    /// Embedded images by the bytes they hold (buffer, offset, length): images on one
    /// range share its copy and its name, so that it is also decoded once.
    embedded: HashMap<(usize, usize, usize), ResolvedImage>,
    /// Bytes copied out of the buffers for `embedded`, which may not exceed what the
    /// buffers hold: overlapping views cannot multiply a file's size.
    embedded_bytes: usize,
    /// The converted materials, in scene order.
    pub out: Vec<Material>,
}

/// Blinn-Phong exponent for a roughness: 2/α² − 2 with α = roughness², in [1, 10⁴].
pub(crate) fn shininess(roughness: f32) -> f32 {
    let a = (roughness * roughness).max(1e-3);
    (2.0 / (a * a) - 2.0).clamp(1.0, 1e4)
}

impl<'a> Materials<'a> {
    /// An empty converter for `doc`.
    pub(crate) fn new(doc: &'a Doc) -> Self {
        Materials {
            doc,
            converted: vec![None; doc.document.materials().len()],
            default: None,
            images: vec![None; doc.document.images().len()],
            embedded: HashMap::new(),
            embedded_bytes: 0,
            out: Vec::new(),
        }
    }

    /// The scene material for glTF material `index` (`None`: the primitive has none,
    /// and gets [`Material::default`]), converting it on first use.
    pub(crate) fn get(&mut self, index: Option<usize>, warnings: &mut Warnings) -> Result<(u32, Needs)> {
        let Some(i) = index else {
            let d = *self.default.get_or_insert_with(|| {
                self.out.push(Material::default());
                (self.out.len() - 1) as u32
            });
            return Ok((d, Needs::default()));
        };
        if let Some(done) = self.converted.get(i).cloned().flatten() {
            return Ok(done);
        }
        let (material, needs) = self.convert(i, warnings)?;
        self.out.push(material);
        let entry = ((self.out.len() - 1) as u32, needs);
        if let Some(slot) = self.converted.get_mut(i) {
            *slot = Some(entry.clone());
        }
        Ok(entry)
    }

    fn convert(&mut self, i: usize, warnings: &mut Warnings) -> Result<(Material, Needs)> {
        let raw = self.doc.json_item("materials", i).cloned().unwrap_or(Value::Null);
        let m: MaterialJson =
            serde_json::from_value(raw).map_err(|e| Error::load(&self.doc.path, format!("material {i}: {e}")))?;
        let name = m.name.clone().unwrap_or_else(|| format!("material {i}"));
        let mut needs = Needs {
            material: m.name.as_ref().map_or_else(|| name.clone(), |n| format!("material {i} '{n}'")),
            ..Needs::default()
        };
        let pbr = &m.pbr_metallic_roughness;
        let base = Vec3::from_slice(&pbr.base_color_factor[..3]);
        let (metallic, roughness) = (pbr.metallic_factor.clamp(0.0, 1.0), pbr.roughness_factor.clamp(0.0, 1.0));
        let ext = &m.extensions;
        let transmission = ext.transmission.as_ref().map_or(0.0, |t| t.transmission_factor);
        let model = if transmission > 0.0 {
            let n = ext.ior.as_ref().map_or(1.5, |x| x.ior);
            let n = if n == 0.0 { f32::INFINITY } else { n };
            let bad_ior = |e: String| Error::load(&self.doc.path, format!("{}: {e}", needs.material));
            if n < 1.0 {
                return Err(bad_ior(format!("KHR_materials_ior: ior {n} is below 1 (glTF allows 0 or at least 1)")));
            }
            let ior = match ext.dispersion.as_ref().map_or(0.0, |d| d.dispersion) {
                d if d > 0.0 && n.is_finite() => Ior::Abbe { n_d: n, v_d: 20.0 / d },
                _ => Ior::Constant(n),
            };
            ior.check().map_err(bad_ior)?;
            let volume = ext.volume.as_ref().filter(|v| v.thickness_factor > 0.0);
            let attenuation = volume.and_then(|v| {
                let d = v.attenuation_distance.filter(|d| d.is_finite() && *d > 0.0)?;
                Some(Attenuation { color: Vec3::from(v.attenuation_color), distance: d })
            });
            Model::Dielectric(Dielectric {
                ior,
                transmission_tint: base,
                reflection_tint: Vec3::ONE,
                attenuation,
                thin_walled: volume.is_none(),
                film: self.film(&m, &mut needs, warnings)?,
            })
        } else if metallic >= METAL_THRESHOLD && roughness < MIRROR_ROUGHNESS {
            // The base colour is the metal's reflectance at normal incidence (glTF's
            // metallic BRDF, F₀ = base); its F rises to white at grazing incidence.
            Model::Conductor(Conductor { film: self.film(&m, &mut needs, warnings)?, ..Conductor::from_f0(base) })
        } else {
            self.warn_film_ignored(&m, &needs, warnings);
            let texture =
                pbr.base_color_texture.as_ref().and_then(|t| self.texture(t, BASE_COLOR, &mut needs, warnings));
            let metal = metallic >= METAL_THRESHOLD;
            Model::Phong(Phong {
                diffuse: base * (1.0 - metallic),
                diffuse_texture: texture.clone(),
                specular: Vec3::splat(DIELECTRIC_F0 * (1.0 - metallic)) + base * metallic,
                specular_texture: if metal { texture } else { None },
                shininess: shininess(roughness),
                mirror: if !metal && roughness < MIRROR_ROUGHNESS { Vec3::splat(DIELECTRIC_F0) } else { Vec3::ZERO },
            })
        };
        let strength = ext.emissive_strength.as_ref().map_or(1.0, |e| e.emissive_strength);
        let emission = Vec3::from(m.emissive_factor) * strength;
        let emission_texture = if emission == Vec3::ZERO {
            None
        } else {
            m.emissive_texture.as_ref().and_then(|t| self.texture(t, EMISSIVE, &mut needs, warnings))
        };
        let normal_map = m.normal_texture.as_ref().and_then(|t| {
            let (texture, set) = self.texture_with_set(t, NORMAL, &mut needs, warnings)?;
            needs.normal_map_set = Some(set);
            Some(NormalMap { texture, scale: t.scale })
        });
        needs.uv_sets.sort_by_key(|u| u.set);
        needs.uv_sets.dedup_by_key(|u| u.set);
        let (light, bump, double_sided) = (emission != Vec3::ZERO, None, m.double_sided);
        let material = Material { name, model, emission, emission_texture, light, normal_map, bump, double_sided };
        Ok((material, needs))
    }

    /// The warning for a film on a material that renders as Phong, which has no
    /// Fresnel interface for it.
    fn warn_film_ignored(&self, m: &MaterialJson, needs: &Needs, warnings: &mut Warnings) {
        if m.extensions.iridescence.as_ref().is_some_and(|i| i.iridescence_factor > 0.0) {
            warnings.add(
                &self.doc.path,
                format!(
                    "{}: KHR_materials_iridescence ignored: the film needs a dielectric (transmission) or a \
                     polished metal (metallic ≥ {METAL_THRESHOLD}, roughness < {MIRROR_ROUGHNESS}); this one renders as Phong",
                    needs.material
                ),
            );
        }
    }

    /// The thin film of `m`'s `KHR_materials_iridescence`, `None` without one or when
    /// it changes nothing (factor 0, or no thickness).
    fn film(&mut self, m: &MaterialJson, needs: &mut Needs, warnings: &mut Warnings) -> Result<Option<ThinFilm>> {
        let Some(i) = &m.extensions.iridescence else { return Ok(None) };
        let at = |key: &str, v: f32, rule: &str| {
            Error::load(&self.doc.path, format!("{}: KHR_materials_iridescence: {key} {v} {rule}", needs.material))
        };
        let (min, max) = (i.iridescence_thickness_minimum, i.iridescence_thickness_maximum);
        for (key, v) in [("iridescenceThicknessMinimum", min), ("iridescenceThicknessMaximum", max)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(at(key, v, "is not a thickness in nm (0 or more)"));
            }
        }
        let ior = i.iridescence_ior;
        if !(ior.is_finite() && ior >= 1.0) {
            return Err(at("iridescenceIor", ior, "is below 1 or not finite"));
        }
        let factor = i.iridescence_factor;
        if !factor.is_finite() {
            return Err(at("iridescenceFactor", factor, "is not finite"));
        }
        let mut film = ThinFilm {
            thickness: max,
            thickness_min: min,
            ior,
            factor: factor.clamp(0.0, 1.0),
            thickness_texture: None,
            factor_texture: None,
        };
        if film.is_inert() {
            return Ok(None);
        }
        film.factor_texture =
            i.iridescence_texture.as_ref().and_then(|t| self.texture(t, IRIDESCENCE, needs, warnings));
        film.thickness_texture = i
            .iridescence_thickness_texture
            .as_ref()
            .and_then(|t| self.texture(t, IRIDESCENCE_THICKNESS, needs, warnings));
        Ok((!film.is_inert()).then_some(film))
    }

    /// A texture reference for `info` in `slot`, or `None` (with a warning) when its
    /// image is unusable. Records the UV set in `needs`.
    fn texture(
        &mut self,
        info: &TexInfo,
        slot: Slot,
        needs: &mut Needs,
        warnings: &mut Warnings,
    ) -> Option<TextureRef> {
        self.texture_with_set(info, slot, needs, warnings).map(|(t, _)| t)
    }

    /// [`Self::texture`] and the UV set as the file gives it.
    fn texture_with_set(
        &mut self,
        info: &TexInfo,
        slot: Slot,
        needs: &mut Needs,
        warnings: &mut Warnings,
    ) -> Option<(TextureRef, u64)> {
        let doc = self.doc;
        let texture = doc.document.textures().nth(info.index)?;
        let image = texture.source();
        let (path, embedded) = self.image(image.index(), warnings)?;
        let sampler = texture.sampler();
        let wrap = |w: gltf::texture::WrappingMode| match w {
            gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
            gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        };
        let nearest = sampler.mag_filter() == Some(gltf::texture::MagFilter::Nearest);
        let transform = info.extensions.as_ref().and_then(|e| e.get("KHR_texture_transform")).and_then(|t| {
            match serde_json::from_value::<TexTransform>(t.clone()) {
                Ok(t) => Some(t),
                Err(e) => {
                    warnings.add(&doc.path, format!("texture {}: KHR_texture_transform ignored: {e}", info.index));
                    None
                }
            }
        });
        let uv_set = transform.as_ref().and_then(|t| t.tex_coord).unwrap_or(info.tex_coord);
        let transform = transform.map_or_else(UvTransform::default, |t| UvTransform {
            offset: Vec2::from(t.offset),
            rotation: t.rotation,
            scale: Vec2::from(t.scale),
        });
        needs.uv_sets.push(UvUse { set: uv_set, slot: slot.name });
        let texture = TextureRef {
            path,
            embedded,
            // Sets past u32 are refused when a primitive reads them (see `gltf::primitive`).
            uv_set: u32::try_from(uv_set).unwrap_or(u32::MAX),
            srgb: slot.srgb,
            wrap: [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())],
            nearest,
            transform,
            procedural: None,
        };
        Some((texture, uv_set))
    }

    /// Resolves image `i` once: a file in the model's folder, or embedded bytes.
    ///
    /// Read from the raw JSON rather than through `gltf::Image::source`, which
    /// panics on the two broken forms: an image with neither `uri` nor `bufferView`
    /// is a missing texture, and a `bufferView` image without the `mimeType` glTF
    /// requires is kept when its bytes are PNG or JPEG (the formats glTF allows; the
    /// decoder reads the format from the bytes), else dropped like a missing one.
    fn image(&mut self, i: usize, warnings: &mut Warnings) -> Option<ResolvedImage> {
        if let Some(Some(done)) = self.images.get(i) {
            return done.clone();
        }
        let resolved = self.resolve(i, warnings);
        if let Some(slot) = self.images.get_mut(i) {
            *slot = Some(resolved.clone());
        }
        resolved
    }

    fn resolve(&mut self, i: usize, warnings: &mut Warnings) -> Option<ResolvedImage> {
        let doc = self.doc;
        let json = doc.json_item("images", i)?;
        let label = PathBuf::from(format!("{}#images[{i}]", doc.path.display()));
        let mime_type = json.get("mimeType").and_then(Value::as_str).map(str::to_owned);
        let dropped = |warnings: &mut Warnings, why: String| {
            warnings.add(&doc.path, format!("image {i}: {why}; texture dropped (untextured)"));
            None
        };
        if let Some(v) = json.get("bufferView") {
            // The index was checked before the document was built.
            let view = v.as_u64().and_then(|v| doc.document.views().nth(v as usize))?;
            let bytes = match doc.view_bytes(&view) {
                Ok(bytes) => bytes,
                Err(e) => return dropped(warnings, e.to_string()),
            };
            if mime_type.is_none() {
                let missing = "no mimeType (glTF requires one for a bufferView image)";
                let what = match image::guess_format(bytes) {
                    Ok(image::ImageFormat::Png) => "PNG",
                    Ok(image::ImageFormat::Jpeg) => "JPEG",
                    _ => return dropped(warnings, format!("{missing}, and its bytes are not PNG or JPEG")),
                };
                warnings.add(&doc.path, format!("image {i}: {missing}; read as {what}, as its bytes say"));
            }
            let key = (view.buffer().index(), view.offset(), view.length());
            if let Some(done) = self.embedded.get(&key) {
                return Some(done.clone());
            }
            if self.embedded_bytes + bytes.len() > doc.buffer_bytes {
                let why = format!(
                    "its buffer view overlaps other images' (they would copy more than the {} bytes the buffers hold)",
                    doc.buffer_bytes
                );
                return dropped(warnings, why);
            }
            self.embedded_bytes += bytes.len();
            let resolved = (label, Some(EmbeddedImage { bytes: Arc::from(bytes), mime_type }));
            self.embedded.insert(key, resolved.clone());
            return Some(resolved);
        }
        let Some(uri) = json.get("uri").and_then(Value::as_str) else {
            return dropped(warnings, "has neither uri nor bufferView".into());
        };
        match gltf_uri(&doc.dir, uri) {
            Ok(UriTarget::Data(bytes, mime)) => {
                Some((label, Some(EmbeddedImage { bytes: Arc::from(bytes), mime_type: mime.or(mime_type) })))
            }
            Ok(UriTarget::File(path)) => match files::check_regular(&path) {
                Ok(()) => Some((path, None)),
                Err(e) => dropped(warnings, format!("'{uri}' {e}")),
            },
            Err(e) => dropped(warnings, e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shininess_from_roughness() {
        assert_eq!(shininess(1.0), 1.0);
        assert_eq!(shininess(0.5), 30.0);
        assert_eq!(shininess(0.0), 1e4);
    }
}
