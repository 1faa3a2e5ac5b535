//! The library's one error type.

use std::path::PathBuf;

/// Everything that can go wrong in snell, with its context.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or parsed.
    #[error("{}: {message}", path.display())]
    Load {
        /// The file.
        path: PathBuf,
        /// What is wrong, and where in the file.
        message: String,
    },
    /// A file could not be written (the image, or its folder when checked before the
    /// render): `cannot write out.png: Permission denied (os error 13)`. The OS error
    /// is part of the message and not also a [`source`](std::error::Error::source), so
    /// that printing the error with its chain shows it once.
    #[error("cannot write {}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        error: std::io::Error,
    },
    /// Embree reported an error.
    #[error("Embree error {code}: {message}")]
    Embree {
        /// Embree's `RTCError` code.
        code: u32,
        /// Embree's message, or the name of the code.
        message: String,
    },
    /// A backend that this build does not have was asked for.
    #[error("backend '{0}' is not available in this build (built without the `embree` feature?)")]
    BackendUnavailable(String),
    /// A render setting out of its range, or a word that is none of its values.
    #[error("{message}")]
    Setting {
        /// The setting: its [`RenderSettings`](crate::scene::RenderSettings) field, which
        /// is its key in a scene file's `[render]` table (`width`, `throughput_cutoff`).
        key: &'static str,
        /// What is wrong, one line, naming the setting and the value.
        message: String,
    },
    /// An invalid argument or setting.
    #[error("{0}")]
    Invalid(String),
}

/// `Result` with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A [`Error::Load`] for `path` with `message`.
    pub fn load(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Load { path: path.into(), message: message.into() }
    }

    /// A [`Error::Setting`] for `key` with `message`.
    pub fn setting(key: &'static str, message: impl Into<String>) -> Self {
        Error::Setting { key, message: message.into() }
    }
}
