//! glTF 2.0 (.gltf, .glb) → scene description.

use std::path::Path;

use crate::scene::SceneDescription;
use crate::ImportError;

/// Reads a glTF file into a scene description.
pub fn read(path: &Path) -> Result<SceneDescription, ImportError> {
    Err(ImportError::Invalid {
        path: path.to_path_buf(),
        location: "file format".to_string(),
        message: "glTF files are not supported yet".to_string(),
    })
}
