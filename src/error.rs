//! The library's error type. Every message is one line that names the problem, because the command
//! line prints it as-is (`illume: <message>`) and exits non-zero.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scene file could not be read, parsed or validated.
    #[error("{path}: {message}")]
    Scene { path: PathBuf, message: String },
    /// A scene built in code (or a loaded one) breaks an invariant the renderer needs.
    #[error("invalid scene: {0}")]
    InvalidScene(String),
    /// A render option is out of range (resolution, camera, ...).
    #[error("{0}")]
    Options(String),
    /// Vulkan is missing, or a Vulkan call failed.
    #[error("vulkan: {0}")]
    Vulkan(String),
    /// Writing the output image failed.
    #[error("{path}: {message}")]
    Output { path: PathBuf, message: String },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn scene(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Scene { path: path.into(), message: message.into() }
    }
}

impl From<ash::vk::Result> for Error {
    fn from(r: ash::vk::Result) -> Self {
        Error::Vulkan(format!("{r:?}"))
    }
}
