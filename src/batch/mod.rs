//! Batch rendering: many images from a manifest of jobs on one device.
//!
//! - [`manifest`]: JSON Lines jobs, merged over the command line's defaults, checked before anything
//!   renders.
//! - [`expand`]: jobs into images (camera "all", orbits), output templates filled in.
//! - [`run`]: the images rendered on one Context, encoding and writing on worker threads.
//! - [`shard`]: which images this process renders when a scheduler (Slurm, Kubernetes) runs many.

pub mod expand;
pub mod manifest;
pub mod run;
pub mod shard;
