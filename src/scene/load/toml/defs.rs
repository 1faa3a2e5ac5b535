//! The TOML scene file's tables as serde types, and the `type = "..."` dispatch.
//!
//! Tables with a `type` key (`[material.NAME]`, `[[light]]`, `[[object]]`) are not
//! serde-tagged enums: those buffer their content and lose the position of unknown
//! keys. Instead the `type` key is taken out of the parsed table ([`DeTable`]) and the
//! rest is deserialized into that type's struct, so every error keeps its span.

use std::fmt;
use std::ops::Range;

use serde::Deserialize;
use serde::de::{self, IgnoredAny, MapAccess, SeqAccess, Visitor, value::MapAccessDeserializer};
use toml::Spanned;
use toml::de::{DeTable, DeValue, ValueDeserializer};

pub(crate) use crate::shading::material::params::{TextureDef as TexDef, Triple};

/// `[camera]`, or one of `[[camera]]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CameraDef {
    pub eye: Option<[f64; 3]>,
    pub target: Option<[f64; 3]>,
    pub up: Option<[f32; 3]>,
    /// Horizontal field of view, degrees.
    pub fov: Option<f32>,
    /// Vertical field of view, degrees.
    pub fov_y: Option<f32>,
    /// Orthographic: half the view's width.
    pub half_width: Option<f32>,
    /// Orthographic: half the view's height.
    pub half_height: Option<f32>,
    /// Use a camera of an included model, by index or name.
    pub gltf: Option<Spanned<CameraPick>>,
    /// The name the camera is selected by (default: the picked model camera's, else
    /// `camera N`).
    pub name: Option<Spanned<String>>,
}

/// A model's camera, by index or by name.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum CameraPick {
    Index(usize),
    Name(String),
}

impl<'de> Deserialize<'de> for CameraPick {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = CameraPick;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a camera index or name")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<CameraPick, E> {
                usize::try_from(v).map(CameraPick::Index).map_err(|_| E::custom("a camera index is 0 or more"))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<CameraPick, E> {
                Ok(CameraPick::Index(v as usize))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<CameraPick, E> {
                Ok(CameraPick::Name(v.to_owned()))
            }
        }
        d.deserialize_any(V)
    }
}

/// `[render]`: every field of [`RenderSettings`](crate::scene::RenderSettings), as
/// [`Overrides`](crate::scene::settings::Overrides). Words are read by the settings'
/// own parsers ([`FromStr`](std::str::FromStr)), as the command line's flags are.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RenderDef {
    pub width: Option<Spanned<u32>>,
    pub height: Option<Spanned<u32>>,
    pub spp: Option<Spanned<u32>>,
    pub max_depth: Option<u32>,
    pub accel: Option<Spanned<String>>,
    pub quality: Option<Spanned<String>>,
    pub fresnel: Option<Spanned<String>>,
    pub acne: Option<Spanned<AcneDef>>,
    pub spectral: Option<Spanned<SpectralDef>>,
    pub dispersion: Option<Spanned<String>>,
    pub camera_relative: Option<Spanned<String>>,
    pub throughput_cutoff: Option<Spanned<f32>>,
    pub light_samples: Option<Spanned<u32>>,
    pub transmissive_shadows: Option<bool>,
    pub threads: Option<usize>,
    pub memory_limit: Option<Spanned<BytesDef>>,
    pub texture_budget: Option<Spanned<BytesDef>>,
}

/// A size in bytes: a number of MiB, or a string with a unit (`"4 GiB"`), as
/// [`parse_size`](crate::scene::budget::parse_size) reads it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum BytesDef {
    MiB(f64),
    Text(String),
}

impl<'de> Deserialize<'de> for BytesDef {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = BytesDef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number of MiB or a size with a unit, e.g. \"4 GiB\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<BytesDef, E> {
                Ok(BytesDef::MiB(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<BytesDef, E> {
                Ok(BytesDef::MiB(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<BytesDef, E> {
                Ok(BytesDef::MiB(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<BytesDef, E> {
                Ok(BytesDef::Text(v.to_owned()))
            }
        }
        d.deserialize_any(V)
    }
}

impl BytesDef {
    /// The size in bytes.
    pub(crate) fn bytes(&self) -> Result<u64, String> {
        match self {
            BytesDef::MiB(v) => crate::scene::budget::parse_size(&v.to_string()),
            BytesDef::Text(s) => crate::scene::budget::parse_size(s),
        }
    }
}

/// `acne = "robust"`, an epsilon (`1e-4` or `"1e-4"`), or the older `{ epsilon = 1e-4 }`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum AcneDef {
    /// A string, for [`AcneMethod`](crate::scene::settings::AcneMethod)'s parser.
    Word(String),
    /// A number or `{ epsilon = number }`: the epsilon.
    Epsilon(f64),
}

impl<'de> Deserialize<'de> for AcneDef {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Table {
            epsilon: f64,
        }
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = AcneDef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"robust\" or an epsilon")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<AcneDef, E> {
                Ok(AcneDef::Epsilon(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<AcneDef, E> {
                Ok(AcneDef::Epsilon(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<AcneDef, E> {
                Ok(AcneDef::Epsilon(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<AcneDef, E> {
                Ok(AcneDef::Word(v.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<AcneDef, A::Error> {
                Table::deserialize(MapAccessDeserializer::new(map)).map(|t| AcneDef::Epsilon(t.epsilon))
            }
        }
        d.deserialize_any(V)
    }
}

/// `spectral = "auto" | "rgb" | N`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum SpectralDef {
    /// A string, for [`SpectralMode`](crate::scene::settings::SpectralMode)'s parser.
    Word(String),
    /// A number of wavelengths.
    Wavelengths(i64),
}

impl<'de> Deserialize<'de> for SpectralDef {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = SpectralDef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"auto\", \"rgb\" or a number of wavelengths")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<SpectralDef, E> {
                Ok(SpectralDef::Wavelengths(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<SpectralDef, E> {
                Ok(SpectralDef::Wavelengths(i64::try_from(v).unwrap_or(i64::MAX)))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<SpectralDef, E> {
                Ok(SpectralDef::Word(v.to_owned()))
            }
        }
        d.deserialize_any(V)
    }
}

/// `transform = { translate, rotate, scale }` or `transform = { matrix }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TransformDef {
    pub translate: Option<[f64; 3]>,
    pub rotate: Option<RotateDef>,
    pub scale: Option<Triple>,
    /// Four rows, as written.
    pub matrix: Option<[[f64; 4]; 4]>,
}

/// `rotate = [x, y, z]` (degrees about X, then Y, then Z) or `{ axis, angle }`.
pub(crate) enum RotateDef {
    Euler([f32; 3]),
    AxisAngle(AxisAngle),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct AxisAngle {
    pub axis: [f32; 3],
    /// Degrees.
    pub angle: f32,
}

impl<'de> Deserialize<'de> for RotateDef {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RotateDef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("[x, y, z] in degrees or { axis = [x, y, z], angle = degrees }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<RotateDef, A::Error> {
                <[f32; 3]>::deserialize(de::value::SeqAccessDeserializer::new(seq)).map(RotateDef::Euler)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RotateDef, A::Error> {
                AxisAngle::deserialize(MapAccessDeserializer::new(map)).map(RotateDef::AxisAngle)
            }
        }
        d.deserialize_any(V)
    }
}

/// `[[light]] type = "point"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PointDef {
    pub position: [f64; 3],
    /// W/sr.
    pub intensity: f32,
    pub color: Option<Triple>,
    /// Kelvin: a blackbody instead of D65.
    pub temperature: Option<f32>,
    pub range: Option<f32>,
}

/// `[[light]] type = "spot"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SpotDef {
    pub position: [f64; 3],
    pub direction: Option<[f32; 3]>,
    pub target: Option<[f64; 3]>,
    /// W/sr on the axis.
    pub intensity: f32,
    pub color: Option<Triple>,
    /// Kelvin: a blackbody instead of D65.
    pub temperature: Option<f32>,
    /// Degrees (half-angle).
    pub inner_cone: Option<f32>,
    /// Degrees (half-angle).
    pub outer_cone: Option<f32>,
    pub range: Option<f32>,
}

/// `[[light]] type = "directional"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DirectionalDef {
    pub direction: [f32; 3],
    /// W/m².
    pub irradiance: f32,
    pub color: Option<Triple>,
    /// Kelvin: a blackbody instead of D65.
    pub temperature: Option<f32>,
}

/// `[[object]] type = "mesh"` and `[[include]]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MeshDef {
    pub file: Spanned<String>,
    pub material: Option<Spanned<String>>,
    pub transform: Option<Spanned<TransformDef>>,
    /// The model's up axis, turned to +Y before `transform`.
    pub up: Option<Spanned<String>>,
}

/// `[[include]]`: a model with its lights and cameras.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct IncludeDef {
    pub file: Spanned<String>,
    pub material: Option<Spanned<String>>,
    pub transform: Option<Spanned<TransformDef>>,
    /// The model's up axis, turned to +Y before `transform`.
    pub up: Option<Spanned<String>>,
    /// Take the model's lights (default true).
    pub lights: Option<bool>,
    /// Offer the model's cameras (default true).
    pub cameras: Option<bool>,
}

/// `[[object]] type = "sphere"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SphereDef {
    pub center: [f64; 3],
    pub radius: Spanned<f32>,
    pub material: Option<Spanned<String>>,
}

/// A plane's extent: one side length, or `[width, height]`.
pub(crate) type SizeDef = Spanned<SizeValue>;

/// See [`SizeDef`].
#[derive(Clone, Copy)]
pub(crate) struct SizeValue(pub [f32; 2]);

impl<'de> Deserialize<'de> for SizeValue {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SizeValue;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a side length or [width, height]")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<SizeValue, E> {
                Ok(SizeValue([v as f32; 2]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<SizeValue, E> {
                Ok(SizeValue([v as f32; 2]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<SizeValue, E> {
                Ok(SizeValue([v as f32; 2]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<SizeValue, A::Error> {
                <[f32; 2]>::deserialize(de::value::SeqAccessDeserializer::new(seq)).map(SizeValue)
            }
        }
        d.deserialize_any(V)
    }
}

/// `[[object]] type = "plane"`: a square or rectangle through `point`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PlaneDef {
    pub point: Option<[f64; 3]>,
    pub normal: Option<Spanned<[f32; 3]>>,
    pub size: SizeDef,
    pub material: Option<Spanned<String>>,
}

/// `[[object]] type = "quad"`: four corners, counter-clockwise seen from the front.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct QuadDef {
    pub vertices: Spanned<[[f64; 3]; 4]>,
    pub material: Option<Spanned<String>>,
}

/// `[[object]] type = "checkerboard"`: a plane of alternating tiles.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CheckerDef {
    pub point: Option<[f64; 3]>,
    pub normal: Option<Spanned<[f32; 3]>>,
    pub size: SizeDef,
    /// Tiles along each side.
    pub tiles: Option<Spanned<u32>>,
    pub materials: [Spanned<String>; 2],
}

/// The parts of the scene file deserialized in one go.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TopDef {
    // Taken out before, handled with `tagged`: listed so that messages name them.
    #[allow(dead_code)]
    pub camera: Option<IgnoredAny>,
    pub render: Option<RenderDef>,
    pub environment: Option<Spanned<super::environment::EnvironmentDef>>,
    #[serde(default)]
    pub include: Vec<Spanned<IncludeDef>>,
    #[allow(dead_code)]
    pub material: Option<IgnoredAny>,
    #[allow(dead_code)]
    pub light: Option<IgnoredAny>,
    #[allow(dead_code)]
    pub object: Option<IgnoredAny>,
}

/// A table with its `type` taken out: the type's name and span, and what remains.
pub(crate) struct Tagged<'i> {
    pub kind: String,
    pub span: Range<usize>,
    rest: DeTable<'i>,
}

/// Errors before a span is known (mapped to `file:line:col` by the caller).
pub(crate) type DefError = (Option<Range<usize>>, String);

impl<'i> Tagged<'i> {
    /// Splits `value` (a table) into its `type` and the rest; `what` names the table
    /// in messages, `kinds` lists the allowed types.
    pub(crate) fn split(value: Spanned<DeValue<'i>>, what: &str, kinds: &[&str]) -> Result<Self, DefError> {
        let span = value.span();
        let DeValue::Table(mut table) = value.into_inner() else {
            return Err((Some(span), format!("{what} must be a table")));
        };
        let list = kinds.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
        let Some(kind) = table.remove("type") else {
            return Err((Some(span), format!("{what}: missing field `type` (one of {list})")));
        };
        let kind_span = kind.span();
        let Some(name) = kind.get_ref().as_str().map(str::to_owned) else {
            return Err((Some(kind_span), format!("{what}: `type` must be a string (one of {list})")));
        };
        if !kinds.contains(&name.as_str()) {
            return Err((Some(kind_span), format!("unknown {what} type `{name}`, expected one of {list}")));
        }
        Ok(Tagged { kind: name, span, rest: table })
    }

    /// Deserializes the rest of the table as `T`.
    pub(crate) fn parse<T: Deserialize<'i>>(self) -> Result<T, toml::de::Error> {
        T::deserialize(ValueDeserializer::from(Spanned::new(self.span, DeValue::Table(self.rest))))
    }
}

/// Deserializes a whole table (one without `type`) as `T`.
pub(crate) fn parse_table<'i, T: Deserialize<'i>>(
    span: Range<usize>,
    table: DeTable<'i>,
) -> Result<T, toml::de::Error> {
    T::deserialize(ValueDeserializer::from(Spanned::new(span, DeValue::Table(table))))
}
