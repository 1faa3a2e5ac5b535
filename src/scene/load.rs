//! Loading a scene from a file: TOML scene files, glTF and OBJ models.

use std::path::Path;

use super::Scene;
use crate::{Error, Result};

/// Loads `path` as a scene: a `.toml` scene file, or a `.gltf`/`.glb`/`.obj` model.
///
/// # Errors
/// [`Error::Load`] naming the file and the place in it.
pub fn load(path: &Path) -> Result<Scene> {
    Err(Error::load(path, "scene loading is not implemented yet"))
}
