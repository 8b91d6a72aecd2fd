//! illume's measuring programs, on top of the engine: the speed-vs-accuracy chart ([`chart`]), the
//! benchmarks ([`bench`](mod@bench)), the stability suite ([`stability`]) and the profiler's
//! measurements and A/B statistics ([`profile`], with [`stats`] and the [`trace`] writer). The `illume` command line
//! (crates/cli) drives them; the tests in crates/lab/tests run them at small sizes.
//!
//! Errors are the engine's [`illume::Error`]: what fails here is the engine, or writing a report
//! ([`illume::Error::Output`]).

pub mod bench;
pub mod chart;
pub mod csv_file;
pub mod out_file;
pub mod plot;
pub mod profile;
pub mod stability;
pub mod stats;
pub mod trace;
