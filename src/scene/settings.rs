//! Render settings: the defaults, changed by a scene file's `[render]` table, changed by
//! the command line's flags.
//!
//! Both are [`Overrides`], applied by [`RenderSettings::apply`]: the same names
//! (`max_depth` in the file, `--max-depth` on the command line), the same words for
//! each enum (one [`FromStr`] each: [`Backend`], [`BuildQuality`], [`FresnelModel`],
//! [`AcneMethod`], [`SpectralMode`], [`DispersionMode`]) and the same ranges ([`Overrides::check`]).

use std::fmt;
use std::str::FromStr;

pub use crate::accel::{Backend, BuildQuality};
pub use crate::geom::offset::AcneMethod;
use crate::memory::Limits;
pub use crate::shading::fresnel::FresnelModel;
use crate::shading::spectrum::MAX_WAVELENGTHS;
use crate::{Error, Result};

/// Largest image width and height, in pixels.
pub const MAX_EDGE: u32 = 1 << 16;
/// Largest image rendered, in pixels (2²⁸: 16384 × 16384).
pub const MAX_PIXELS: u64 = 1 << 28;
/// Most samples per pixel.
pub const MAX_SPP: u32 = 1 << 16;

/// How to render.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel: n×n stratified sub-pixel samples, so a square (1, 4, 9, 16…);
    /// other values are rounded up to the next square.
    pub spp: u32,
    /// Deepest recursion of reflected and refracted rays (0: camera rays only).
    pub max_depth: u32,
    /// Intersection backend (`None`: the build's default).
    pub accel: Option<Backend>,
    /// Build quality: Embree's, and `High` gives our BVH spatial splits too.
    pub quality: BuildQuality,
    /// Fresnel equations for dielectrics.
    pub fresnel: FresnelModel,
    /// How secondary rays avoid re-hitting their own surface.
    pub acne: AcneMethod,
    /// Spectral or RGB transport.
    pub spectral: SpectralMode,
    /// What a dispersive refraction does in spectral transport: keep the hero
    /// wavelength, or split into one ray per wavelength.
    pub dispersion: DispersionMode,
    /// Whether the scene is rebased on the camera before the build
    /// ([`crate::scene::Scene::camera_relative`]).
    pub camera_relative: CameraRelative,
    /// Branches whose throughput falls below this (max over channels) are not traced.
    pub throughput_cutoff: f32,
    /// Shadow rays per shading point of every area light and of an environment that
    /// lights the scene, over each one's own `samples` (`None`: their own).
    pub light_samples: Option<u32>,
    /// Shadow rays pass dielectrics, weighted by their Fresnel transmittance (no
    /// refraction of the shadow ray); off by default: dielectrics cast shadows (Whitted).
    pub transmissive_shadows: bool,
    /// Render threads (0: one per core).
    pub threads: usize,
    /// Most bytes the render may take (`None`: 80% of what the machine allows); see
    /// [`crate::scene::budget`].
    pub memory_limit: Option<u64>,
    /// Most bytes one decoded texture may take, and with it all of them together
    /// (`None`: 2 GiB per texture); see [`crate::scene::budget`].
    pub texture_budget: Option<u64>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            spp: 4,
            max_depth: 8,
            accel: None,
            quality: BuildQuality::Medium,
            fresnel: FresnelModel::Exact,
            acne: AcneMethod::Robust,
            spectral: SpectralMode::Auto,
            dispersion: DispersionMode::Auto,
            camera_relative: CameraRelative::Auto,
            throughput_cutoff: 1e-3,
            light_samples: None,
            transmissive_shadows: false,
            threads: 0,
            memory_limit: None,
            texture_budget: None,
        }
    }
}

/// RGB or spectral transport.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpectralMode {
    /// Spectral only when a material is dispersive.
    #[default]
    Auto,
    /// Always RGB.
    Rgb,
    /// Always spectral, with this many wavelengths per sample (1 to 64).
    Wavelengths(u32),
}

/// What the first dispersive refraction of a camera sample does in spectral transport,
/// where each of the sample's N wavelengths bends its own way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DispersionMode {
    /// Hero or split, chosen per scene by a pre-pass
    /// ([`crate::integrator::dispersion`]).
    #[default]
    Auto,
    /// The refracted ray goes on with the sample's hero wavelength alone, weighted ×N
    /// (hero-wavelength sampling): one ray, unbiased, noisy in colour.
    Hero,
    /// Each of the N wavelengths goes on along its own refracted ray (Whitted's tree,
    /// extended over wavelengths): N rays, every wavelength in every sample.
    Split,
}

/// `auto`, `hero` or `split`.
impl fmt::Display for DispersionMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DispersionMode::Auto => "auto",
            DispersionMode::Hero => "hero",
            DispersionMode::Split => "split",
        })
    }
}

/// `auto`, `hero` or `split`: `--dispersion` and `dispersion`.
impl FromStr for DispersionMode {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        word(s, &[DispersionMode::Auto, DispersionMode::Hero, DispersionMode::Split], "dispersion", "dispersion mode")
    }
}

/// Where the render's coordinates are centred: f32 keeps about 7 significant digits of
/// each coordinate, so they are spent best where the rays start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CameraRelative {
    /// Rebase on the camera when that gains precision: when it at least halves the
    /// largest coordinate of the scene and camera (a scene far from its origin).
    #[default]
    Auto,
    /// Always rebase on the camera.
    On,
    /// Render in the scene's own coordinates.
    Off,
}

/// `auto`, `on` or `off`.
impl fmt::Display for CameraRelative {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CameraRelative::Auto => "auto",
            CameraRelative::On => "on",
            CameraRelative::Off => "off",
        })
    }
}

/// `auto`, `on` or `off`: `--camera-relative` and `camera_relative`.
impl FromStr for CameraRelative {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        word(
            s,
            &[CameraRelative::Auto, CameraRelative::On, CameraRelative::Off],
            "camera_relative",
            "camera_relative mode",
        )
    }
}

/// `auto`, `rgb` or the number of wavelengths.
impl fmt::Display for SpectralMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpectralMode::Auto => f.write_str("auto"),
            SpectralMode::Rgb => f.write_str("rgb"),
            SpectralMode::Wavelengths(n) => write!(f, "{n}"),
        }
    }
}

/// One of `all`, by its name (its `Display`): `what` names the setting in the error.
fn word<T: Copy + fmt::Display>(s: &str, all: &[T], key: &'static str, what: &str) -> Result<T> {
    if let Some(v) = all.iter().find(|v| v.to_string() == s) {
        return Ok(*v);
    }
    let names: Vec<String> = all.iter().map(|v| format!("'{v}'")).collect();
    let (last, rest) = names.split_last().expect("at least one value");
    Err(Error::setting(key, format!("unknown {what} '{s}' (expected {} or {last})", rest.join(", "))))
}

/// `embree` or `bvh` (whether or not this build has it): `--accel` and `accel`.
impl FromStr for Backend {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        word(s, &[Backend::Embree, Backend::Bvh], "accel", "backend")
    }
}

/// `low`, `medium` or `high`: `--quality` and `quality`.
impl FromStr for BuildQuality {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        word(s, &[BuildQuality::Low, BuildQuality::Medium, BuildQuality::High], "quality", "build quality")
    }
}

/// `exact` or `schlick`: `--fresnel` and `fresnel`.
impl FromStr for FresnelModel {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        word(s, &[FresnelModel::Exact, FresnelModel::Schlick], "fresnel", "Fresnel model")
    }
}

/// `robust`, or an epsilon (a number, finite and ≥ 0; 0: hits at any t > 0 count):
/// `--acne` and `acne`.
impl FromStr for AcneMethod {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        if s == "robust" {
            return Ok(AcneMethod::Robust);
        }
        match s.parse::<f32>() {
            Ok(eps) => acne_epsilon(eps),
            Err(_) => Err(Error::setting("acne", format!("'{s}' is neither 'robust' nor an epsilon (a number ≥ 0)"))),
        }
    }
}

/// [`AcneMethod::Epsilon`] with `eps`, which must be finite and ≥ 0.
pub(crate) fn acne_epsilon(eps: f32) -> Result<AcneMethod> {
    if eps >= 0.0 && eps.is_finite() {
        Ok(AcneMethod::Epsilon(eps))
    } else {
        Err(Error::setting("acne", format!("acne epsilon {eps} must be finite and ≥ 0")))
    }
}

/// `auto`, `rgb`, or a number of wavelengths from 1 to 64: `--spectral` and `spectral`.
impl FromStr for SpectralMode {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(SpectralMode::Auto),
            "rgb" => Ok(SpectralMode::Rgb),
            _ => match s.parse::<i64>() {
                Ok(n) => spectral_wavelengths(n),
                Err(_) => Err(Error::setting(
                    "spectral",
                    format!("'{s}' is not 'auto', 'rgb' or a number of wavelengths from 1 to {MAX_WAVELENGTHS}"),
                )),
            },
        }
    }
}

/// [`SpectralMode::Wavelengths`] with `n` wavelengths, which must be 1 to 64.
pub(crate) fn spectral_wavelengths(n: i64) -> Result<SpectralMode> {
    match u32::try_from(n) {
        Ok(n) if (1..=MAX_WAVELENGTHS as u32).contains(&n) => Ok(SpectralMode::Wavelengths(n)),
        _ => Err(Error::setting(
            "spectral",
            format!("spectral: {n} wavelengths; spectral transport takes 1 to {MAX_WAVELENGTHS}"),
        )),
    }
}

/// Changes to [`RenderSettings`], each `None` to keep the value: a scene file's
/// `[render]` table (over the defaults) and the command line's flags (over the scene's)
/// are both one, applied by [`RenderSettings::apply`]. The fields are the settings'.
#[derive(Clone, Debug, Default, PartialEq)]
#[allow(missing_docs)]
pub struct Overrides {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub spp: Option<u32>,
    pub max_depth: Option<u32>,
    pub accel: Option<Backend>,
    pub quality: Option<BuildQuality>,
    pub fresnel: Option<FresnelModel>,
    pub acne: Option<AcneMethod>,
    pub spectral: Option<SpectralMode>,
    pub dispersion: Option<DispersionMode>,
    pub camera_relative: Option<CameraRelative>,
    pub throughput_cutoff: Option<f32>,
    pub light_samples: Option<u32>,
    pub transmissive_shadows: Option<bool>,
    pub threads: Option<usize>,
    pub memory_limit: Option<u64>,
    pub texture_budget: Option<u64>,
}

impl Overrides {
    /// Checks each value given on its own: the image's width and height (1 to
    /// [`MAX_EDGE`]), spp (1 to [`MAX_SPP`]), the throughput cutoff (finite, ≥ 0), the
    /// acne epsilon and the number of wavelengths (as their parsers do).
    ///
    /// # Errors
    /// [`Error::Setting`] for the first setting out of range.
    pub fn check(&self) -> Result<()> {
        for (key, value, max) in [
            ("width", self.width, MAX_EDGE),
            ("height", self.height, MAX_EDGE),
            ("spp", self.spp, MAX_SPP),
            ("light_samples", self.light_samples, crate::shading::area_light::MAX_LIGHT_SAMPLES),
        ] {
            if let Some(v) = value
                && !(1..=max).contains(&v)
            {
                return Err(Error::setting(key, format!("{key} {v} must be between 1 and {max}")));
            }
        }
        if let Some(c) = self.throughput_cutoff
            && !(c >= 0.0 && c.is_finite())
        {
            return Err(Error::setting("throughput_cutoff", format!("throughput cutoff {c} must be finite and ≥ 0")));
        }
        if let Some(AcneMethod::Epsilon(eps)) = self.acne {
            acne_epsilon(eps)?;
        }
        if let Some(SpectralMode::Wavelengths(n)) = self.spectral {
            spectral_wavelengths(i64::from(n))?;
        }
        Ok(())
    }
}

/// Overrides that set every field to `settings`' value.
impl From<&RenderSettings> for Overrides {
    fn from(s: &RenderSettings) -> Self {
        Overrides {
            width: Some(s.width),
            height: Some(s.height),
            spp: Some(s.spp),
            max_depth: Some(s.max_depth),
            accel: s.accel,
            quality: Some(s.quality),
            fresnel: Some(s.fresnel),
            acne: Some(s.acne),
            spectral: Some(s.spectral),
            dispersion: Some(s.dispersion),
            camera_relative: Some(s.camera_relative),
            throughput_cutoff: Some(s.throughput_cutoff),
            light_samples: s.light_samples,
            transmissive_shadows: Some(s.transmissive_shadows),
            threads: Some(s.threads),
            memory_limit: s.memory_limit,
            texture_budget: s.texture_budget,
        }
    }
}

impl RenderSettings {
    /// Sets every field `o` gives (checked or not: see [`Overrides::check`] and
    /// [`Self::check`]).
    pub fn apply(&mut self, o: &Overrides) {
        // Taken apart, so that a new field cannot be forgotten here.
        let Overrides {
            width,
            height,
            spp,
            max_depth,
            accel,
            quality,
            fresnel,
            acne,
            spectral,
            dispersion,
            camera_relative,
            throughput_cutoff,
            light_samples,
            transmissive_shadows,
            threads,
            memory_limit,
            texture_budget,
        } = *o;
        fn set<T>(field: &mut T, value: Option<T>) {
            if let Some(v) = value {
                *field = v;
            }
        }
        set(&mut self.width, width);
        set(&mut self.height, height);
        set(&mut self.spp, spp);
        set(&mut self.max_depth, max_depth);
        self.accel = accel.or(self.accel);
        set(&mut self.quality, quality);
        set(&mut self.fresnel, fresnel);
        set(&mut self.acne, acne);
        set(&mut self.spectral, spectral);
        set(&mut self.dispersion, dispersion);
        set(&mut self.camera_relative, camera_relative);
        set(&mut self.throughput_cutoff, throughput_cutoff);
        self.light_samples = light_samples.or(self.light_samples);
        set(&mut self.transmissive_shadows, transmissive_shadows);
        set(&mut self.threads, threads);
        self.memory_limit = memory_limit.or(self.memory_limit);
        self.texture_budget = texture_budget.or(self.texture_budget);
    }

    /// Checks every setting ([`Overrides::check`]) and the image's size (at most
    /// [`MAX_PIXELS`]): what a render needs before anything expensive is done.
    ///
    /// # Errors
    /// [`Error::Setting`] for the first setting out of range.
    pub fn check(&self) -> Result<()> {
        Overrides::from(self).check()?;
        let pixels = u64::from(self.width) * u64::from(self.height);
        if pixels > MAX_PIXELS {
            let message = format!(
                "image size {}×{} is {pixels} pixels, over the most rendered, {MAX_PIXELS}",
                self.width, self.height
            );
            return Err(Error::setting("width", message));
        }
        Ok(())
    }

    /// The memory limits these settings give on this machine ([`Limits::new`]).
    #[must_use]
    pub fn limits(&self) -> Limits {
        Limits::new(self.memory_limit, self.texture_budget)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `parse`'s error: the setting and the message.
    fn error<T: FromStr<Err = Error> + fmt::Debug>(s: &str) -> (&'static str, String) {
        match s.parse::<T>() {
            Err(Error::Setting { key, message }) => (key, message),
            other => panic!("{s}: {other:?}"),
        }
    }

    #[test]
    fn every_value_parses_from_what_it_prints() {
        for b in [Backend::Embree, Backend::Bvh] {
            assert_eq!(b.to_string().parse::<Backend>().unwrap(), b);
        }
        for q in [BuildQuality::Low, BuildQuality::Medium, BuildQuality::High] {
            assert_eq!(q.to_string().parse::<BuildQuality>().unwrap(), q);
        }
        for f in [FresnelModel::Exact, FresnelModel::Schlick] {
            assert_eq!(f.to_string().parse::<FresnelModel>().unwrap(), f);
        }
        for a in [AcneMethod::Robust, AcneMethod::Epsilon(1e-4), AcneMethod::Epsilon(0.0), AcneMethod::Epsilon(3.0)] {
            assert_eq!(a.to_string().parse::<AcneMethod>().unwrap(), a, "{a}");
        }
        for c in [CameraRelative::Auto, CameraRelative::On, CameraRelative::Off] {
            assert_eq!(c.to_string().parse::<CameraRelative>().unwrap(), c);
        }
        for m in [SpectralMode::Auto, SpectralMode::Rgb, SpectralMode::Wavelengths(1), SpectralMode::Wavelengths(64)] {
            assert_eq!(m.to_string().parse::<SpectralMode>().unwrap(), m, "{m}");
        }
        assert_eq!("1e-5".parse::<AcneMethod>().unwrap(), AcneMethod::Epsilon(1e-5));
        assert_eq!(AcneMethod::Epsilon(1e-4).to_string(), "0.0001");
    }

    #[test]
    fn bad_words_name_the_setting_and_the_values() {
        let msg = |key: &'static str, m: &str| (key, m.to_string());
        assert_eq!(error::<Backend>("optix"), msg("accel", "unknown backend 'optix' (expected 'embree' or 'bvh')"));
        assert_eq!(
            error::<BuildQuality>("best"),
            msg("quality", "unknown build quality 'best' (expected 'low', 'medium' or 'high')")
        );
        assert_eq!(
            error::<FresnelModel>("fast"),
            msg("fresnel", "unknown Fresnel model 'fast' (expected 'exact' or 'schlick')")
        );
        assert_eq!(
            error::<CameraRelative>("yes"),
            msg("camera_relative", "unknown camera_relative mode 'yes' (expected 'auto', 'on' or 'off')")
        );
        assert_eq!(
            error::<AcneMethod>("Robust"),
            msg("acne", "'Robust' is neither 'robust' nor an epsilon (a number ≥ 0)")
        );
        for (eps, shown) in [("-1", "-1"), ("inf", "inf"), ("NaN", "NaN")] {
            assert_eq!(error::<AcneMethod>(eps), msg("acne", &format!("acne epsilon {shown} must be finite and ≥ 0")));
        }
        let range = |n: &str| msg("spectral", &format!("spectral: {n} wavelengths; spectral transport takes 1 to 64"));
        assert_eq!(error::<SpectralMode>("0"), range("0"));
        assert_eq!(error::<SpectralMode>("65"), range("65"));
        assert_eq!(error::<SpectralMode>("-3"), range("-3"));
        assert_eq!(
            error::<SpectralMode>("RGB"),
            msg("spectral", "'RGB' is not 'auto', 'rgb' or a number of wavelengths from 1 to 64")
        );
    }

    #[test]
    fn overrides_set_what_they_give_and_keep_the_rest() {
        let mut s = RenderSettings { memory_limit: Some(7), ..RenderSettings::default() };
        s.apply(&Overrides::default());
        assert_eq!(s, RenderSettings { memory_limit: Some(7), ..RenderSettings::default() });
        let o = Overrides {
            width: Some(32),
            accel: Some(Backend::Bvh),
            acne: Some(AcneMethod::Epsilon(1e-3)),
            transmissive_shadows: Some(true),
            dispersion: Some(DispersionMode::Split),
            texture_budget: Some(9),
            ..Overrides::default()
        };
        s.apply(&o);
        let want = RenderSettings {
            width: 32,
            accel: Some(Backend::Bvh),
            acne: AcneMethod::Epsilon(1e-3),
            transmissive_shadows: true,
            dispersion: DispersionMode::Split,
            memory_limit: Some(7),
            texture_budget: Some(9),
            ..RenderSettings::default()
        };
        assert_eq!(s, want);
        // Settings as overrides give the settings back, whatever they are applied to.
        let mut other = RenderSettings { spp: 1, threads: 3, transmissive_shadows: false, ..RenderSettings::default() };
        other.apply(&Overrides::from(&want));
        assert_eq!(other, want);
        // A flag turns a setting off as well as on.
        other.apply(&Overrides { transmissive_shadows: Some(false), ..Overrides::default() });
        assert!(!other.transmissive_shadows);
        assert_eq!(
            ["auto", "hero", "split"].map(|w| w.parse::<DispersionMode>().unwrap().to_string()),
            ["auto", "hero", "split"]
        );
        let e = "heros".parse::<DispersionMode>().unwrap_err().to_string();
        assert!(e.contains("unknown dispersion mode 'heros' (expected 'auto', 'hero' or 'split')"), "{e}");
    }

    #[test]
    fn checks_name_the_setting_and_its_value() {
        let err = |o: Overrides| match o.check() {
            Err(Error::Setting { key, message }) => (key, message),
            other => panic!("{other:?}"),
        };
        let msg = |key: &'static str, m: &str| (key, m.to_string());
        let none = Overrides::default();
        assert_eq!(
            err(Overrides { height: Some(0), ..none.clone() }),
            msg("height", "height 0 must be between 1 and 65536")
        );
        assert_eq!(
            err(Overrides { spp: Some(MAX_SPP + 1), ..none.clone() }),
            msg("spp", "spp 65537 must be between 1 and 65536")
        );
        assert_eq!(
            err(Overrides { throughput_cutoff: Some(f32::NAN), ..none.clone() }),
            msg("throughput_cutoff", "throughput cutoff NaN must be finite and ≥ 0")
        );
        assert_eq!(
            err(Overrides { acne: Some(AcneMethod::Epsilon(-1.0)), ..none.clone() }),
            msg("acne", "acne epsilon -1 must be finite and ≥ 0")
        );
        assert_eq!(
            err(Overrides { spectral: Some(SpectralMode::Wavelengths(100)), ..none.clone() }),
            msg("spectral", "spectral: 100 wavelengths; spectral transport takes 1 to 64")
        );
        let edges = Overrides { width: Some(MAX_EDGE), height: Some(MAX_EDGE), ..none };
        assert!(edges.check().is_ok());
        let mut s = RenderSettings::default();
        s.apply(&edges);
        assert_eq!(
            s.check().unwrap_err().to_string(),
            "image size 65536×65536 is 4294967296 pixels, over the most rendered, 268435456"
        );
        assert!(RenderSettings::default().check().is_ok());
    }
}
