//! `--force`, one definition for every command that writes files: what the output policy
//! (src/output.rs, docs/robustness.md) may replace at an output path.

use illume::output::Replace;

#[derive(clap::Args, Clone, Copy, Debug)]
pub struct ForceArg {
    /// Replace outputs this user may not write (read-only, another user's) and symbolic links (the
    /// link itself; nothing is written through it). Never an input, a directory, a FIFO or a device
    #[arg(long)]
    pub force: bool,
}

impl ForceArg {
    /// The engine's [`Replace`] this flag stands for.
    pub fn replace(self) -> Replace {
        if self.force {
            Replace::Force
        } else {
            Replace::Writable
        }
    }
}
