//! Wavefront OBJ (+ MTL) → scene description.

use std::path::Path;

use crate::scene::SceneDescription;
use crate::ImportError;

/// Reads an OBJ file (and the MTL files it names) into a scene description.
pub fn read(path: &Path) -> Result<SceneDescription, ImportError> {
    Err(ImportError::Invalid {
        path: path.to_path_buf(),
        location: "file format".to_string(),
        message: "OBJ files are not supported yet".to_string(),
    })
}
