//! The robot description, loaded from the URDF in `assets/monte02/`.

use std::path::{Path, PathBuf};

/// Why a robot description could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The URDF could not be read or parsed; the path says which file.
    #[error("cannot load URDF {path}: {source}")]
    Urdf {
        path: PathBuf,
        #[source]
        source: urdf_rs::UrdfError,
    },
}

/// Reads a URDF so that callers get the file name in the error, not just a parse position.
pub fn load_urdf(path: &Path) -> Result<urdf_rs::Robot, ModelError> {
    urdf_rs::read_file(path).map_err(|source| ModelError::Urdf { path: path.to_owned(), source })
}

/// The repository's `assets/` folder, found from this crate's location so tests and tools
/// work from any working directory.
pub fn assets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}
