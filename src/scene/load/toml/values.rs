//! The values of a scene file: materials, dispersion, render settings, transforms,
//! lights and the camera, checked and converted (see [`scene_file`](crate::scene::load::toml)).

use std::f32::consts::PI;
use std::ops::Range;
use std::str::FromStr;

use glam::{DVec3, Mat3, Mat4, Quat, Vec2, Vec3};
use toml::Spanned;
use toml::de::DeValue;

use super::Builder;
use super::defs::*;
use crate::Result;
use crate::scene::defaults::DEFAULT_FOV_X_DEGREES;
use crate::scene::settings::{Overrides, acne_epsilon, spectral_wavelengths};
use crate::scene::{Camera, Fov, Projection, SceneCamera};
use crate::shading::light::{BLACKBODY_KELVIN, Illuminant, Light};
use crate::shading::material::Material;
use crate::shading::material::params::{MODEL_TYPES, Params};
use crate::shading::texture::{Pattern, Procedural, TexSpace, TextureRef, UvTransform, Wrap};

/// Procedural texture patterns, in [`Pattern`]'s order.
const PATTERNS: &[&str] = &["checker", "noise", "fbm", "turbulence", "marble", "wood"];
const LIGHT_TYPES: &[&str] = &["point", "spot", "directional", "quad", "disk", "sphere"];
impl Builder<'_> {
    pub(super) fn color(&self, t: Option<Triple>, default: Vec3, span: Range<usize>, what: &str) -> Result<Vec3> {
        let v = t.map_or(default, |t| t.0);
        if !v.is_finite() || v.min_element() < 0.0 {
            return Err(self.err(span, format!("{what} must be finite and not negative")));
        }
        Ok(v)
    }

    /// `[material.NAME]` tables: each model reads its own keys
    /// ([`Material::from_params`]).
    pub(super) fn materials(&mut self, value: Spanned<DeValue<'_>>) -> Result<()> {
        let span = value.span();
        let DeValue::Table(table) = value.into_inner() else {
            return Err(self.err(span, "`material` must be a table of named materials: write [material.NAME]"));
        };
        for (name, def) in table.iter() {
            let tagged = Tagged::split(def.clone(), &format!("material `{}`", name.get_ref()), MODEL_TYPES)
                .map_err(|e| self.def_error(e))?;
            let kind = tagged.kind.clone();
            let span = tagged.span.clone();
            let mut params = MaterialParams { builder: self, name: name.get_ref(), span, table: Some(tagged) };
            let material = Material::from_params(&kind, &mut params)?;
            self.scene.materials.push(material);
            self.names.insert(name.get_ref().to_string(), (self.scene.materials.len() - 1) as u32);
        }
        Ok(())
    }

    /// A texture table: `file` (an image, relative to the scene file) or `pattern`.
    pub(super) fn texture(&self, def: &Spanned<TexDef>, srgb: bool, what: &str) -> Result<TextureRef> {
        let d = def.get_ref();
        let bad = |span: Range<usize>, m: &str| self.err(span, format!("{what}: {m}"));
        let word = |w: &Option<Spanned<String>>, options: &[&str]| -> Result<Option<usize>> {
            let Some(w) = w else { return Ok(None) };
            options
                .iter()
                .position(|o| o == w.get_ref())
                .map(Some)
                .ok_or_else(|| bad(w.span(), &format!("'{}' is not one of {}", w.get_ref(), options.join(", "))))
        };
        let scale = match &d.scale {
            Some(s) if !(s.get_ref().is_finite() && *s.get_ref() > 0.0) => {
                return Err(bad(s.span(), "scale must be positive"));
            }
            Some(s) => *s.get_ref(),
            None => 1.0,
        };
        let wrap = match word(&d.wrap, &["repeat", "clamp", "mirror"])? {
            Some(1) => Wrap::ClampToEdge,
            Some(2) => Wrap::MirroredRepeat,
            _ => Wrap::Repeat,
        };
        let nearest = word(&d.filter, &["linear", "nearest"])? == Some(1);
        let space = match word(&d.space, &["uv", "object"])? {
            Some(0) => TexSpace::Uv,
            _ => TexSpace::Object,
        };
        let octaves = match &d.octaves {
            Some(o) if !(1..=16).contains(o.get_ref()) => return Err(bad(o.span(), "octaves must be 1 to 16")),
            Some(o) => *o.get_ref(),
            None => 4,
        };
        let strength = d.strength.as_ref().map_or(Ok(None), |s| {
            if s.get_ref().is_finite() { Ok(Some(*s.get_ref())) } else { Err(bad(s.span(), "strength must be finite")) }
        })?;
        match (&d.file, &d.pattern) {
            (Some(file), None) => {
                let path = self.resolve(file)?;
                if let Err(e) = crate::files::check_regular(&path) {
                    return Err(bad(file.span(), &crate::scene::load::diag::file_problem(file.get_ref(), &e)));
                }
                Ok(TextureRef {
                    path,
                    embedded: None,
                    uv_set: 0,
                    srgb,
                    wrap: [wrap; 2],
                    nearest,
                    transform: UvTransform { scale: Vec2::splat(scale), ..UvTransform::default() },
                    procedural: None,
                })
            }
            (None, Some(p)) => {
                let pattern = match word(&d.pattern, PATTERNS)? {
                    Some(0) => Pattern::Checker,
                    Some(1) => Pattern::Noise,
                    Some(2) => Pattern::Fbm { octaves },
                    Some(3) => Pattern::Turbulence { octaves },
                    Some(4) => Pattern::Marble { octaves, strength: strength.unwrap_or(5.0) },
                    _ => Pattern::Wood { strength: strength.unwrap_or(1.0) },
                };
                let colors = match d.colors {
                    Some([a, b]) => [
                        self.color(Some(a), Vec3::ZERO, def.span(), &format!("{what}: colors"))?,
                        self.color(Some(b), Vec3::ZERO, def.span(), &format!("{what}: colors"))?,
                    ],
                    None => [Vec3::ZERO, Vec3::ONE],
                };
                let procedural = Procedural { pattern, colors, space, frequency: scale };
                Ok(TextureRef::procedural(p.get_ref(), procedural))
            }
            _ => Err(bad(def.span(), "give either `file` (an image) or `pattern`")),
        }
    }

    pub(super) fn settings(&mut self, r: &RenderDef) -> Result<()> {
        let overrides = self.overrides(r)?;
        overrides.check().map_err(|e| {
            let crate::Error::Setting { key, message } = e else { return e };
            let span = match key {
                "width" => r.width.as_ref().map(Spanned::span),
                "height" => r.height.as_ref().map(Spanned::span),
                "spp" => r.spp.as_ref().map(Spanned::span),
                "throughput_cutoff" => r.throughput_cutoff.as_ref().map(Spanned::span),
                "light_samples" => r.light_samples.as_ref().map(Spanned::span),
                "acne" => r.acne.as_ref().map(Spanned::span),
                "spectral" => r.spectral.as_ref().map(Spanned::span),
                _ => None,
            };
            match span {
                Some(span) => self.err(span, message),
                None => crate::Error::load(self.path, message),
            }
        })?;
        self.scene.settings.apply(&overrides);
        Ok(())
    }

    /// `[render]`'s values, each parsed as the command line's flag is.
    fn overrides(&self, r: &RenderDef) -> Result<Overrides> {
        let value = |v: &Option<Spanned<u32>>| v.as_ref().map(|v| *v.get_ref());
        let size = |v: &Option<Spanned<BytesDef>>, name: &str| {
            v.as_ref().map(|v| v.get_ref().bytes().map_err(|e| self.err(v.span(), format!("{name}: {e}")))).transpose()
        };
        let acne = r.acne.as_ref().map(|a| {
            match a.get_ref() {
                AcneDef::Word(w) => w.parse(),
                AcneDef::Epsilon(e) => acne_epsilon(*e as f32),
            }
            .map_err(|e| self.err(a.span(), e.to_string()))
        });
        let spectral = r.spectral.as_ref().map(|sp| {
            match sp.get_ref() {
                SpectralDef::Word(w) => w.parse(),
                SpectralDef::Wavelengths(n) => spectral_wavelengths(*n),
            }
            .map_err(|e| self.err(sp.span(), e.to_string()))
        });
        Ok(Overrides {
            width: value(&r.width),
            height: value(&r.height),
            spp: value(&r.spp),
            max_depth: r.max_depth,
            accel: self.word(&r.accel)?,
            quality: self.word(&r.quality)?,
            fresnel: self.word(&r.fresnel)?,
            acne: acne.transpose()?,
            spectral: spectral.transpose()?,
            dispersion: self.word(&r.dispersion)?,
            camera_relative: self.word(&r.camera_relative)?,
            throughput_cutoff: r.throughput_cutoff.as_ref().map(|t| *t.get_ref()),
            light_samples: value(&r.light_samples),
            transmissive_shadows: r.transmissive_shadows,
            threads: r.threads,
            memory_limit: size(&r.memory_limit, "memory_limit")?,
            texture_budget: size(&r.texture_budget, "texture_budget")?,
        })
    }

    /// A setting's word, read by its type's parser, an error at its place.
    fn word<T: FromStr<Err = crate::Error>>(&self, w: &Option<Spanned<String>>) -> Result<Option<T>> {
        w.as_ref().map(|w| w.get_ref().parse().map_err(|e: crate::Error| self.err(w.span(), e.to_string()))).transpose()
    }

    /// A transform as its linear part (T·R·S without T, or the matrix's upper 3×3) and
    /// its translation, kept in f64 so that a model placed far from the origin keeps
    /// the precision of its own coordinates ([`crate::scene::rebase`]).
    pub(super) fn transform(&self, t: Option<&Spanned<TransformDef>>) -> Result<(Mat4, DVec3)> {
        let Some(t) = t else { return Ok((Mat4::IDENTITY, DVec3::ZERO)) };
        let span = t.span();
        let t = t.get_ref();
        let (m, translation) = if let Some(rows) = t.matrix {
            if t.translate.is_some() || t.rotate.is_some() || t.scale.is_some() {
                return Err(self.err(span, "transform: `matrix` cannot be combined with translate, rotate or scale"));
            }
            if rows[3] != [0.0, 0.0, 0.0, 1.0] {
                return Err(self.err(span, "transform: the matrix's last row must be [0, 0, 0, 1]"));
            }
            let linear = rows.map(|r| [r[0] as f32, r[1] as f32, r[2] as f32, 0.0]);
            let translation = DVec3::new(rows[0][3], rows[1][3], rows[2][3]);
            (Mat4::from_cols_array_2d(&linear).transpose(), translation)
        } else {
            let rotation = match &t.rotate {
                None => Mat3::IDENTITY,
                Some(RotateDef::Euler([x, y, z])) => {
                    Mat3::from_rotation_z(z.to_radians())
                        * Mat3::from_rotation_y(y.to_radians())
                        * Mat3::from_rotation_x(x.to_radians())
                }
                Some(RotateDef::AxisAngle(a)) => {
                    let axis = Vec3::from(a.axis).normalize_or_zero();
                    if axis == Vec3::ZERO {
                        return Err(self.err(span, "transform: the rotation axis must not be zero"));
                    }
                    Mat3::from_quat(Quat::from_axis_angle(axis, a.angle.to_radians()))
                }
            };
            let scale = t.scale.map_or(Vec3::ONE, |s| s.0);
            (Mat4::from_mat3(rotation * Mat3::from_diagonal(scale)), DVec3::from(t.translate.unwrap_or_default()))
        };
        let det = Mat3::from_mat4(m).determinant();
        if !m.is_finite() || !translation.as_vec3().is_finite() || det == 0.0 || !det.is_finite() {
            return Err(self.err(span, "transform: must be finite and invertible (no zero scale)"));
        }
        Ok((m, translation))
    }

    pub(super) fn light(&mut self, item: Spanned<DeValue<'_>>) -> Result<()> {
        let tagged = Tagged::split(item, "light", LIGHT_TYPES).map_err(|e| self.def_error(e))?;
        let span = tagged.span.clone();
        let color = |c: Option<Triple>| self.color(c, Vec3::ONE, span.clone(), "light color");
        let illuminant = |t: Option<f32>| match t {
            None => Ok(Illuminant::D65),
            Some(k) if BLACKBODY_KELVIN.contains(&k) => Ok(Illuminant::Blackbody(k)),
            Some(k) => Err(self.err(
                span.clone(),
                format!(
                    "light temperature {k} K: give kelvin from {} to {}",
                    BLACKBODY_KELVIN.start(),
                    BLACKBODY_KELVIN.end()
                ),
            )),
        };
        let light = match tagged.kind.as_str() {
            "point" => {
                let d: PointDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                Light::Point {
                    position: self.at(d.position),
                    intensity: color(d.color)? * d.intensity,
                    range: d.range,
                    illuminant: illuminant(d.temperature)?,
                }
            }
            "spot" => {
                let d: SpotDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let position = self.at(d.position);
                let direction = match (d.direction, d.target) {
                    (Some(dir), None) => Vec3::from(dir),
                    (None, Some(t)) => (DVec3::from(t) - DVec3::from(d.position)).as_vec3(),
                    _ => return Err(self.err(span, "spot light: give either `direction` or `target`")),
                }
                .normalize_or_zero();
                let outer = d.outer_cone.unwrap_or(45.0).to_radians();
                let inner = d.inner_cone.unwrap_or(0.0).to_radians();
                if direction == Vec3::ZERO || !(0.0..=0.5 * PI).contains(&outer) || !(0.0..=outer).contains(&inner) {
                    return Err(self.err(span, "spot light: need a direction and 0 ≤ inner_cone ≤ outer_cone ≤ 90"));
                }
                let intensity = color(d.color)? * d.intensity;
                Light::Spot {
                    position,
                    direction,
                    intensity,
                    inner_cone: inner,
                    outer_cone: outer,
                    range: d.range,
                    illuminant: illuminant(d.temperature)?,
                }
            }
            "quad" | "disk" | "sphere" => Light::Area(self.area_light(tagged, illuminant)?),
            _ => {
                let d: DirectionalDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let direction = Vec3::from(d.direction).normalize_or_zero();
                if direction == Vec3::ZERO {
                    return Err(self.err(span, "directional light: the direction must not be zero"));
                }
                Light::Directional {
                    direction,
                    irradiance: color(d.color)? * d.irradiance,
                    illuminant: illuminant(d.temperature)?,
                }
            }
        };
        let ok = match &light {
            Light::Point { position, intensity, .. } | Light::Spot { position, intensity, .. } => {
                position.is_finite() && intensity.is_finite() && intensity.min_element() >= 0.0
            }
            Light::Directional { irradiance, .. } => irradiance.is_finite() && irradiance.min_element() >= 0.0,
            Light::Area(_) => true, // checked as it was made
        };
        if !ok {
            return Err(self.err(span, "light: position and power must be finite, power not negative"));
        }
        self.scene.lights.push(light);
        Ok(())
    }

    /// The scene's cameras: the file's own (`[camera]` or each `[[camera]]`, named by
    /// `name`, else a picked model camera's name, else `camera N`; two of one name are
    /// an error at the second), then the included models' that no entry picked. The
    /// first is the one rendered.
    pub(super) fn list_cameras(&mut self, defs: &[Spanned<CameraDef>]) -> Result<()> {
        let mut picked = vec![false; self.cameras.len()];
        let mut list: Vec<SceneCamera> = Vec::new();
        for (i, def) in defs.iter().enumerate() {
            let (camera, pick) = self.camera(def)?;
            let given = def.get_ref().name.as_ref();
            let own = pick.and_then(|k| self.cameras[k].name.clone());
            let name = given.map(|n| n.get_ref().clone()).or(own).unwrap_or_else(|| SceneCamera::default_name(i));
            if let Some(k) = list.iter().position(|c| c.name == name) {
                let span = given.map_or_else(|| def.span(), Spanned::span);
                let why = format!("camera '{name}': camera {k} has that name already (camera names must be unique)");
                return Err(self.err(span, why));
            }
            if let Some(k) = pick {
                picked[k] = true;
            }
            list.push(SceneCamera { name, camera });
        }
        for (c, picked) in std::mem::take(&mut self.cameras).into_iter().zip(picked) {
            if !picked {
                let at = list.len();
                list.push(c.listed(at));
            }
        }
        self.scene.camera = list.first().map(|c| c.camera.clone());
        self.scene.cameras = list;
        Ok(())
    }

    /// One `[camera]`: the camera, and which of the included models' cameras it
    /// picks (`gltf`), if it does.
    fn camera(&self, c: &Spanned<CameraDef>) -> Result<(Camera, Option<usize>)> {
        let span = c.span();
        let d = c.get_ref();
        if let Some(pick) = &d.gltf {
            if d.eye.is_some() || d.target.is_some() || d.fov.is_some() || d.fov_y.is_some() || d.half_width.is_some() {
                return Err(self.err(
                    span,
                    "camera: `gltf` picks a model's camera; it cannot be combined with eye, target or fov",
                ));
            }
            let found = self.cameras.iter().position(|n| match pick.get_ref() {
                CameraPick::Index(i) => n.index == *i,
                CameraPick::Name(s) => n.name.as_deref() == Some(s.as_str()),
            });
            return found.map(|k| (self.cameras[k].camera.clone(), Some(k))).ok_or_else(|| {
                let list: Vec<String> =
                    self.cameras.iter().map(|n| format!("{} '{}'", n.index, n.name.as_deref().unwrap_or(""))).collect();
                let list = if list.is_empty() { "none".to_string() } else { list.join(", ") };
                self.err(pick.span(), format!("camera: no such camera in the included models (they have: {list})"))
            });
        }
        let (Some(eye), Some(target)) = (d.eye, d.target) else {
            return Err(self.err(span, "camera: give `eye` and `target` (or `gltf` to use a model's camera)"));
        };
        let forward = (DVec3::from(target) - DVec3::from(eye)).normalize_or_zero().as_vec3();
        let (eye, target, up) = (self.at(eye), self.at(target), Vec3::from(d.up.unwrap_or([0.0, 1.0, 0.0])));
        if !(eye.is_finite() && target.is_finite()) || forward == Vec3::ZERO {
            return Err(self.err(span, "camera: eye and target must be finite and different"));
        }
        if forward.cross(up.normalize_or_zero()).length() < 1e-4 {
            return Err(self.err(span, "camera: `up` must not be parallel to the view direction"));
        }
        let given = [d.fov.is_some(), d.fov_y.is_some(), d.half_width.is_some()].iter().filter(|&&g| g).count();
        if given > 1 {
            return Err(self.err(span, "camera: give only one of fov, fov_y and half_width"));
        }
        let mut camera = Camera::look_at(eye, target, up, DEFAULT_FOV_X_DEGREES);
        let angle = |deg: f32| -> Result<f32> {
            if deg > 0.0 && deg < 180.0 {
                Ok(deg.to_radians())
            } else {
                Err(self.err(span.clone(), "camera: the field of view must be between 0 and 180 degrees"))
            }
        };
        camera.projection = if let Some(f) = d.fov {
            Projection::Perspective { fov: Fov::Horizontal(angle(f)?) }
        } else if let Some(f) = d.fov_y {
            Projection::Perspective { fov: Fov::Vertical(angle(f)?) }
        } else if let Some(w) = d.half_width {
            let h = d.half_height;
            if !(w > 0.0 && w.is_finite()) || h.is_some_and(|h| !(h > 0.0 && h.is_finite())) {
                return Err(self.err(span, "camera: half_width and half_height must be positive"));
            }
            Projection::Orthographic { half_width: w, half_height: h }
        } else {
            camera.projection
        };
        Ok((camera, None))
    }
}

/// One `[material.NAME]` table as its model reads it.
struct MaterialParams<'b, 'a, 'i> {
    builder: &'b Builder<'a>,
    name: &'b str,
    span: Range<usize>,
    table: Option<Tagged<'i>>,
}

impl<'i> Params<'i> for MaterialParams<'_, '_, 'i> {
    fn parse<T: serde::Deserialize<'i>>(&mut self) -> Result<T> {
        let table = self.table.take().ok_or_else(|| self.builder.err(self.span.clone(), "material read twice"))?;
        table.parse().map_err(|e| self.builder.toml_error(e))
    }

    fn name(&self) -> &str {
        self.name
    }

    fn error(&self, span: Option<Range<usize>>, message: String) -> crate::Error {
        self.builder.err(span.unwrap_or_else(|| self.span.clone()), message)
    }

    fn texture(&self, def: &Spanned<TexDef>, srgb: bool, what: &str) -> Result<TextureRef> {
        self.builder.texture(def, srgb, what)
    }
}
