//! What a material says of its textures: an image (a file or embedded bytes) or a
//! procedural pattern, and how to sample it (UV set, colour space, wrap, transform);
//! normal and bump maps. [`super::TextureSet`] turns these into textures to look up.

use std::path::PathBuf;
use std::sync::Arc;

use glam::Vec2;

use crate::color::Rgb;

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
