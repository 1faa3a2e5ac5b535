//! Material parameters as the loaders produce them. `shading` gives them behaviour.
//!
//! A material is one of the Whitted models ([`Model`]) plus what every surface may
//! have: emission, a normal map or bump map, and whether it is double-sided.

use std::path::PathBuf;
use std::sync::Arc;

use glam::{Vec2, Vec3};

/// Linear RGB (Rec. 709 primaries), as radiance or reflectance.
pub type Rgb = Vec3;

/// A surface's material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name from the file (for messages and statistics).
    pub name: String,
    /// The scattering model.
    pub model: Model,
    /// Emitted radiance (W·sr⁻¹·m⁻²), seen by camera and secondary rays.
    pub emission: Rgb,
    /// Texture multiplying `emission` (glTF `emissiveTexture`, sRGB).
    pub emission_texture: Option<TextureRef>,
    /// Tangent-space normal map (glTF `normalTexture`, OBJ `norm`).
    pub normal_map: Option<NormalMap>,
    /// Height map perturbing the shading normal (OBJ `bump`/`map_Bump`).
    pub bump: Option<Bump>,
    /// glTF `doubleSided`: informational for a ray tracer that culls nothing.
    pub double_sided: bool,
}

impl Default for Material {
    /// A grey Lambertian surface (ρ = 0.8).
    fn default() -> Self {
        Material {
            name: "default".into(),
            model: Model::Phong(Phong::default()),
            emission: Rgb::ZERO,
            emission_texture: None,
            normal_map: None,
            bump: None,
            double_sided: true,
        }
    }
}

/// The Whitted models.
#[derive(Clone, Debug, PartialEq)]
pub enum Model {
    /// Lambertian diffuse (ρ/π) plus a Blinn-Phong highlight and, optionally, a perfect
    /// mirror term weighted by `mirror` (Whitted's kₛ on the reflected ray).
    Phong(Phong),
    /// A perfect mirror: radiance kₛ·Lᵢ(r), r = d − 2(d·n)n (metals).
    Mirror {
        /// kₛ, per channel.
        reflectance: Rgb,
    },
    /// A dielectric interface (glass, water): Fresnel-weighted reflection and refraction.
    Dielectric(Dielectric),
}

/// Diffuse + Blinn-Phong parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Phong {
    /// Diffuse albedo ρ (Lambert: ρ/π).
    pub diffuse: Rgb,
    /// Texture multiplying `diffuse` (glTF baseColorTexture, OBJ `map_Kd`).
    pub diffuse_texture: Option<TextureRef>,
    /// Specular colour kₛ of the highlight.
    pub specular: Rgb,
    /// Texture multiplying `specular` (OBJ `map_Ks`).
    pub specular_texture: Option<TextureRef>,
    /// Blinn-Phong exponent (OBJ `Ns`).
    pub shininess: f32,
    /// Weight of a traced mirror reflection (OBJ illum 3, glTF metallic surfaces).
    pub mirror: Rgb,
}

impl Default for Phong {
    fn default() -> Self {
        Phong {
            diffuse: Rgb::splat(0.8),
            diffuse_texture: None,
            specular: Rgb::ZERO,
            specular_texture: None,
            shininess: 32.0,
            mirror: Rgb::ZERO,
        }
    }
}

/// A dielectric: index of refraction, tint and absorption.
#[derive(Clone, Debug, PartialEq)]
pub struct Dielectric {
    /// Index of refraction of the inside relative to vacuum, possibly wavelength-dependent.
    pub ior: Ior,
    /// Multiplies transmitted radiance at each crossing (glTF base colour of transmissive
    /// materials, OBJ `Tf`); white for clear glass.
    pub transmission_tint: Rgb,
    /// Multiplies reflected radiance; white for clear glass.
    pub reflection_tint: Rgb,
    /// Beer–Lambert absorption inside the volume.
    pub attenuation: Option<Attenuation>,
    /// A thin sheet (glTF `thickness` 0): rays pass straight through, refracted twice.
    pub thin_walled: bool,
}

impl Default for Dielectric {
    /// Clear glass, n = 1.5.
    fn default() -> Self {
        Dielectric {
            ior: Ior::Constant(1.5),
            transmission_tint: Rgb::ONE,
            reflection_tint: Rgb::ONE,
            attenuation: None,
            thin_walled: false,
        }
    }
}

/// Beer–Lambert attenuation as glTF's `KHR_materials_volume` gives it: light that
/// travels `distance` inside keeps `color` of its radiance; σ = −ln(color)/distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    /// Remaining fraction per channel after `distance`.
    pub color: Rgb,
    /// Distance (scene units) at which `color` remains.
    pub distance: f32,
}

/// Index of refraction n(λ), λ in nanometres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ior {
    /// The same n at every wavelength. glTF's `ior = 0` (infinite) is `f32::INFINITY`.
    Constant(f32),
    /// Cauchy: n = A + B/λ² + C/λ⁴, λ in micrometres.
    Cauchy {
        /// A.
        a: f32,
        /// B (µm²).
        b: f32,
        /// C (µm⁴).
        c: f32,
    },
    /// Sellmeier: n² = 1 + Σ Bᵢλ²/(λ² − Cᵢ), λ in micrometres.
    Sellmeier {
        /// B₁..B₃.
        b: [f32; 3],
        /// C₁..C₃ (µm²).
        c: [f32; 3],
    },
    /// glTF `KHR_materials_dispersion`: n_d at 587.6 nm and Abbe number V_d.
    Abbe {
        /// n at the helium d line.
        n_d: f32,
        /// Abbe number (20/`dispersion`).
        v_d: f32,
    },
}

impl Ior {
    /// True when n varies with wavelength (the scene then needs spectral rendering).
    #[must_use]
    pub fn is_dispersive(&self) -> bool {
        !matches!(self, Ior::Constant(_))
    }
}

/// A reference to an image texture, with how to sample it.
///
/// Texture coordinates follow glTF's convention: (0, 0) is the top-left corner of the
/// image, v grows downwards (the OBJ loader flips `vt` to match).
#[derive(Clone, Debug, PartialEq)]
pub struct TextureRef {
    /// The image file (already resolved and confined to the asset's folder). For an
    /// embedded image, a name for messages: the model file and the image, e.g.
    /// `Box.glb#images[0]`.
    pub path: PathBuf,
    /// The encoded image itself when the model file embeds it (a GLB buffer view or a
    /// `data:` URI); `None` for an image file at `path`.
    pub embedded: Option<EmbeddedImage>,
    /// Which UV set (glTF TEXCOORD_n).
    pub uv_set: u32,
    /// True for colour data stored sRGB-encoded; false for linear data (normals, heights).
    pub srgb: bool,
    /// Wrap mode in u and v.
    pub wrap: [Wrap; 2],
    /// Magnification filter is nearest (else bilinear).
    pub nearest: bool,
    /// `KHR_texture_transform` (or OBJ `-o`/`-s`): uv' = offset + R(rotation)·(scale ⊙ uv).
    pub transform: UvTransform,
    /// A procedural pattern instead of an image (`path` is then only a name for
    /// messages and `embedded` is `None`).
    pub procedural: Option<Box<Procedural>>,
}

impl TextureRef {
    /// A procedural texture named `name` (for messages).
    #[must_use]
    pub fn procedural(name: &str, procedural: Procedural) -> Self {
        TextureRef {
            path: PathBuf::from(name),
            embedded: None,
            uv_set: 0,
            srgb: false,
            wrap: [Wrap::Repeat; 2],
            nearest: false,
            transform: UvTransform::default(),
            procedural: Some(Box::new(procedural)),
        }
    }

    /// True when looking the texture up needs the hit's texture coordinates (images and
    /// UV-space procedurals; 3D procedurals only need the position).
    #[must_use]
    pub fn uses_uv(&self) -> bool {
        self.procedural.as_ref().is_none_or(|p| p.space == TexSpace::Uv)
    }
}

/// A procedural texture: a pattern value f ∈ [0, 1] at a point, as the colour
/// (1 − f)·`colors[0]` + f·`colors[1]`, as a bump height f, or as a mix factor.
#[derive(Clone, Debug, PartialEq)]
pub struct Procedural {
    /// What f is.
    pub pattern: Pattern,
    /// The colours f mixes (f = 0 gives the first).
    pub colors: [Rgb; 2],
    /// Where the pattern lives.
    pub space: TexSpace,
    /// Multiplies the coordinates first (the pattern's frequency: features per unit).
    pub frequency: f32,
}

/// Procedural patterns (see [`crate::shading::texture::procedural`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pattern {
    /// Alternating unit cells (squares in UV, cubes in 3D).
    Checker,
    /// Perlin's improved noise remapped to [0, 1].
    Noise,
    /// Fractional Brownian motion: Σ 2⁻ⁱ·noise(2ⁱ·p) over `octaves`, remapped to [0, 1].
    Fbm {
        /// Number of octaves (1 to 16).
        octaves: u32,
    },
    /// Perlin's turbulence: Σ 2⁻ⁱ·|noise(2ⁱ·p)|.
    Turbulence {
        /// Number of octaves (1 to 16).
        octaves: u32,
    },
    /// Marble: ½ + ½·sin(x + `strength`·turbulence(p)), veins across x.
    Marble {
        /// Turbulence octaves.
        octaves: u32,
        /// How far the veins are pushed around.
        strength: f32,
    },
    /// Wood: rings around the y axis, fract(r + `strength`·noise(p)), r = √(x² + z²).
    Wood {
        /// How much the rings wobble.
        strength: f32,
    },
}

/// Where a procedural texture is evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TexSpace {
    /// The texture coordinates (u, v, 0) (after the UV transform).
    Uv,
    /// The 3D position of the hit in the scene's (object) space.
    #[default]
    Object,
}

/// Encoded image bytes stored inside a model file, shared by every texture using them.
#[derive(Clone, PartialEq)]
pub struct EmbeddedImage {
    /// The encoded file (PNG, JPEG, ...), as it would be on disk.
    pub bytes: Arc<[u8]>,
    /// The MIME type the model gives (`image/png`, `image/jpeg`), if any.
    pub mime_type: Option<String>,
}

impl std::fmt::Debug for EmbeddedImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EmbeddedImage")
            .field("bytes", &format_args!("[{} bytes]", self.bytes.len()))
            .field("mime_type", &self.mime_type)
            .finish()
    }
}

/// Texture wrap modes (glTF samplers).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// Tile.
    #[default]
    Repeat,
    /// Clamp to the edge texel.
    ClampToEdge,
    /// Tile, mirroring every other copy.
    MirroredRepeat,
}

/// An affine UV transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Added last.
    pub offset: Vec2,
    /// Rotation in radians, counter-clockwise.
    pub rotation: f32,
    /// Applied first.
    pub scale: Vec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform { offset: Vec2::ZERO, rotation: 0.0, scale: Vec2::ONE }
    }
}

/// A tangent-space normal map: green is +Y (glTF), scaled in x and y by `scale`.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalMap {
    /// The map (linear data).
    pub texture: TextureRef,
    /// glTF `normalTexture.scale`.
    pub scale: f32,
}

/// A bump (height) map: the surface is displaced along its normal by h·`scale`, with
/// h the map's first channel (or a procedural's value), in scene units per unit h.
#[derive(Clone, Debug, PartialEq)]
pub struct Bump {
    /// The height map (linear data).
    pub texture: TextureRef,
    /// Height multiplier (OBJ `-bm`).
    pub scale: f32,
}

impl Material {
    /// True when the material reads any texture (its hits then get texture coordinates).
    #[must_use]
    pub fn is_textured(&self) -> bool {
        self.textures().next().is_some()
    }

    /// Every texture the material reads.
    pub fn textures(&self) -> impl Iterator<Item = &TextureRef> {
        let (d, s) = match &self.model {
            Model::Phong(p) => (p.diffuse_texture.as_ref(), p.specular_texture.as_ref()),
            _ => (None, None),
        };
        [
            d,
            s,
            self.emission_texture.as_ref(),
            self.normal_map.as_ref().map(|n| &n.texture),
            self.bump.as_ref().map(|b| &b.texture),
        ]
        .into_iter()
        .flatten()
    }
}
