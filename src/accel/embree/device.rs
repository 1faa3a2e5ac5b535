//! An Embree device: its error sink, memory counter and properties.

use std::ffi::{CStr, c_char, c_void};
use std::ptr;
use std::sync::Mutex;
use std::sync::atomic::{AtomicIsize, Ordering};

use super::config::Config;
use super::{API_MAJOR, sys};
use crate::{Error, Result};

/// The first error Embree reported through its callback, kept until taken.
#[derive(Default)]
struct ErrorSink {
    first: Mutex<Option<(u32, String)>>,
}

impl ErrorSink {
    fn take(&self) -> Option<Error> {
        let mut first = self.first.lock().unwrap_or_else(|e| e.into_inner());
        first.take().map(|(code, message)| Error::Embree { code, message })
    }
}

/// Embree's error callback: records the error, never unwinds into C.
extern "C" fn record_error(user: *mut c_void, code: sys::RTCError, message: *const c_char) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: `user` is the `ErrorSink` registered with this device, which the
        // `Device` keeps alive (boxed, so it does not move) for the device's lifetime.
        let sink = unsafe { &*(user as *const ErrorSink) };
        let message = if message.is_null() {
            error_name(code).to_string()
        } else {
            // SAFETY: Embree passes a NUL-terminated string valid for this call.
            unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned()
        };
        let mut first = sink.first.lock().unwrap_or_else(|e| e.into_inner());
        first.get_or_insert((code, message));
    });
}

/// Embree's memory-monitor callback: keeps a running total of the device's bytes.
extern "C" fn monitor_memory(user: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: `user` is the device's `AtomicIsize`, boxed and alive as long as the device.
    let total = unsafe { &*(user as *const AtomicIsize) };
    total.fetch_add(bytes, Ordering::Relaxed);
    true
}

fn error_name(code: sys::RTCError) -> &'static str {
    match code {
        sys::RTC_ERROR_NONE => "no error",
        sys::RTC_ERROR_UNKNOWN => "unknown error",
        sys::RTC_ERROR_INVALID_ARGUMENT => "invalid argument",
        sys::RTC_ERROR_INVALID_OPERATION => "invalid operation",
        sys::RTC_ERROR_OUT_OF_MEMORY => "out of memory",
        sys::RTC_ERROR_UNSUPPORTED_CPU => "unsupported CPU",
        sys::RTC_ERROR_CANCELLED => "cancelled",
        _ => "unknown error",
    }
}

/// An Embree device, with its error sink and memory counter.
pub struct Device {
    pub(super) raw: sys::RTCDevice,
    errors: Box<ErrorSink>,
    memory: Box<AtomicIsize>,
}

// SAFETY: Embree devices are thread-safe: all API calls on a device may be made from
// any thread (Embree API docs, "Thread safety"). The sink and counter are Sync.
unsafe impl Send for Device {}
// SAFETY: as above.
unsafe impl Sync for Device {}

impl Device {
    /// A device with Embree's configuration string `config` (e.g. `"threads=2"`).
    ///
    /// # Errors
    /// [`Error::Embree`] when Embree cannot create the device (unsupported CPU, bad config).
    pub fn new(config: &str) -> Result<Device> {
        let config = std::ffi::CString::new(config)
            .map_err(|_| Error::Invalid("Embree configuration contains a NUL byte".into()))?;
        // SAFETY: `config` is a valid NUL-terminated string for the call's duration.
        let raw = unsafe { sys::rtcNewDevice(config.as_ptr()) };
        if raw.is_null() {
            // SAFETY: a null device asks for the error of the failed device creation.
            let code = unsafe { sys::rtcGetDeviceError(ptr::null_mut()) };
            let why = match code {
                sys::RTC_ERROR_UNSUPPORTED_CPU => "unsupported CPU (this CPU lacks the ISA asked for)",
                _ => error_name(code),
            };
            return Err(Error::Embree { code, message: format!("rtcNewDevice failed: {why}") });
        }
        let errors = Box::<ErrorSink>::default();
        let memory = Box::new(AtomicIsize::new(0));
        // SAFETY: `raw` is a live device; the callbacks never unwind, and their user
        // pointers point into boxes that live as long as the returned `Device`.
        unsafe {
            sys::rtcSetDeviceErrorFunction(raw, Some(record_error), &*errors as *const ErrorSink as *mut c_void);
            sys::rtcSetDeviceMemoryMonitorFunction(
                raw,
                Some(monitor_memory),
                &*memory as *const AtomicIsize as *mut c_void,
            );
        }
        Ok(Device { raw, errors, memory })
    }

    /// A device with the configuration [`Config::from_env`] gives: `verbose=0`, then
    /// `SNELL_EMBREE_CONFIG`. Every device snell makes is made here.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a bad `SNELL_EMBREE_CONFIG`; [`Error::Embree`] when
    /// Embree refuses it (an ISA this CPU lacks).
    pub fn configured() -> Result<Device> {
        let config = Config::from_env()?;
        Device::new(&config.device_string()).map_err(|e| match e {
            Error::Embree { code, message } if !config.user().is_empty() => {
                Error::Embree { code, message: format!("{message} (with {})", config.describe()) }
            }
            e => e,
        })
    }

    /// An Embree device property (`rtcGetDeviceProperty`).
    fn property(&self, prop: sys::RTCDeviceProperty) -> isize {
        // SAFETY: `self.raw` is a live device; an unknown property only sets an error.
        unsafe { sys::rtcGetDeviceProperty(self.raw, prop) }
    }

    /// The device's first recorded error, or its `rtcGetDeviceError` code.
    /// Both are cleared, so an error is reported once.
    pub(super) fn check(&self, what: &str) -> Result<()> {
        // SAFETY: `self.raw` is a live device; this also clears its stored error.
        let code = unsafe { sys::rtcGetDeviceError(self.raw) };
        match self.errors.take() {
            Some(Error::Embree { code, message }) => Err(Error::Embree { code, message: format!("{what}: {message}") }),
            _ if code != sys::RTC_ERROR_NONE => {
                Err(Error::Embree { code, message: format!("{what}: {}", error_name(code)) })
            }
            _ => Ok(()),
        }
    }

    /// Bytes Embree holds on this device right now.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.memory.load(Ordering::Relaxed).max(0) as usize
    }

    /// What the linked library reports about itself.
    #[must_use]
    pub fn info(&self) -> DeviceInfo {
        let flag = |p| self.property(p) != 0;
        DeviceInfo {
            version: format!(
                "{}.{}.{}",
                self.property(sys::RTC_DEVICE_PROPERTY_VERSION_MAJOR),
                self.property(sys::RTC_DEVICE_PROPERTY_VERSION_MINOR),
                self.property(sys::RTC_DEVICE_PROPERTY_VERSION_PATCH)
            ),
            api_major: API_MAJOR,
            native_ray4: flag(sys::RTC_DEVICE_PROPERTY_NATIVE_RAY4_SUPPORTED),
            native_ray8: flag(sys::RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED),
            native_ray16: flag(sys::RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED),
            ray_mask: flag(sys::RTC_DEVICE_PROPERTY_RAY_MASK_SUPPORTED),
            backface_culling: flag(sys::RTC_DEVICE_PROPERTY_BACKFACE_CULLING_ENABLED),
            ignore_invalid_rays: flag(sys::RTC_DEVICE_PROPERTY_IGNORE_INVALID_RAYS_ENABLED),
            point_geometry: flag(sys::RTC_DEVICE_PROPERTY_POINT_GEOMETRY_SUPPORTED),
            tasking_system: match self.property(sys::RTC_DEVICE_PROPERTY_TASKING_SYSTEM) {
                0 => "internal",
                1 => "TBB",
                2 => "PPL",
                _ => "unknown",
            },
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: `self.raw` is a live device and every scene using it is dropped first
        // (an `EmbreeAccel` drops its scene before its device).
        unsafe { sys::rtcReleaseDevice(self.raw) };
    }
}

/// Properties of the linked Embree, from `rtcGetDeviceProperty`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviceInfo {
    /// Library version, e.g. "3.13.5".
    pub version: String,
    /// API major version the bindings were generated for.
    pub api_major: u32,
    /// `rtcIntersect4` runs natively (SSE).
    pub native_ray4: bool,
    /// `rtcIntersect8` runs natively (AVX).
    pub native_ray8: bool,
    /// `rtcIntersect16` runs natively (AVX-512).
    pub native_ray16: bool,
    /// Ray masks are honoured.
    pub ray_mask: bool,
    /// The library culls back faces (snell needs this off).
    pub backface_culling: bool,
    /// The library skips NaN/Inf rays itself.
    pub ignore_invalid_rays: bool,
    /// Sphere point geometry is available.
    pub point_geometry: bool,
    /// Embree's tasking system.
    pub tasking_system: &'static str,
}

impl DeviceInfo {
    /// The widest packet Embree runs natively (16, 8, 4, or 1 for none).
    #[must_use]
    pub fn native_width(&self) -> usize {
        if self.native_ray16 {
            16
        } else if self.native_ray8 {
            8
        } else if self.native_ray4 {
            4
        } else {
            1
        }
    }

    /// The ISA family the native packet widths show. Embree sets them from the ISA the
    /// device enabled (its `hasISA`: 4 from SSE2, 8 from AVX, 16 from AVX-512, so they
    /// follow `isa=` and `max_isa=`), which cannot tell SSE2 from SSE4.2 or AVX from AVX2.
    #[must_use]
    pub fn packet_isa(&self) -> &'static str {
        match self.native_width() {
            16 => "AVX-512",
            8 => "AVX or AVX2",
            4 => "SSE2 or SSE4.2",
            _ => "no packets",
        }
    }
}

/// Information about the Embree library this build links, from a fresh device made
/// as every device is ([`Device::configured`]).
///
/// # Errors
/// As [`Device::configured`].
pub fn library_info() -> Result<DeviceInfo> {
    Ok(Device::configured()?.info())
}

/// Sets flush-to-zero and denormals-are-zero in this thread's MXCSR, as Embree
/// recommends for every thread that traces rays (denormals slow its SIMD kernels).
/// Call it from a rayon pool's start handler; see [`crate::accel::thread_pool`].
pub fn set_flush_denormals() {
    #[cfg(target_arch = "x86_64")]
    {
        const FTZ: u32 = 1 << 15;
        const DAZ: u32 = 1 << 6;
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr/ldmxcsr read and write this thread's SSE control register only;
        // setting FTZ/DAZ changes denormal handling and nothing else.
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack));
            csr |= FTZ | DAZ;
            std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly));
        }
    }
}
