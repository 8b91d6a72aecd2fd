//! Which part of a batch this process renders: shard K of N takes the images whose index ≡ K (mod N),
//! counted after expansion, so that an orbit of 1,000 views splits too. Scale-out is the scheduler's
//! job (Slurm job arrays, Kubernetes Indexed Jobs); illume only needs to know which shard it is.

use crate::error::{Error, Result};
use crate::scene::printable;

/// Shard `index` of `count` (0 ≤ index < count).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
    /// Where the shard came from, for the run's first output line.
    pub source: ShardSource,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardSource {
    /// No sharding: this process renders everything.
    Whole,
    /// `--shard K/N`.
    Flag,
    /// A Slurm job array: SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT.
    Slurm,
    /// A Kubernetes Indexed Job: JOB_COMPLETION_INDEX of the count given by `--shard-count` or
    /// [`COUNT_VAR`] (the completion count is not in a pod's environment unless the manifest puts it there).
    Kubernetes,
}

/// The environment variable that gives a Kubernetes Indexed Job's completion count.
pub const COUNT_VAR: &str = "ILLUME_SHARD_COUNT";

impl Shard {
    pub const WHOLE: Shard = Shard { index: 0, count: 1, source: ShardSource::Whole };

    /// Parses `--shard K/N`.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || Error::Options(format!("--shard {}: expected K/N with 0 ≤ K < N, e.g. 0/4", printable(text)));
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (u32, u32) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count, source: ShardSource::Flag })
    }

    /// The shard a scheduler gave this process, from `env` (a lookup such as `std::env::var`), or
    /// [`Shard::WHOLE`] when no scheduler's variables are set. `count` is `--shard-count`.
    pub fn from_env(env: impl Fn(&str) -> Option<String>, count: Option<u32>) -> Result<Self> {
        let number = |name: &str| -> Result<Option<u32>> {
            env(name)
                .map(|v| {
                    v.trim()
                        .parse::<u32>()
                        .map_err(|_| Error::Options(format!("{name}={} is not a non-negative integer", printable(&v))))
                })
                .transpose()
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let count = number("SLURM_ARRAY_TASK_COUNT")?
                .ok_or_else(|| Error::Options("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not".into()))?;
            let index = id
                .checked_sub(min)
                .filter(|&i| i < count)
                .ok_or_else(|| Error::Options(format!("Slurm array task {id} is outside {min}..{min}+{count}")))?;
            return Ok(Shard { index, count, source: ShardSource::Slurm });
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = match count {
                Some(c) => c,
                None => number(COUNT_VAR)?.ok_or_else(|| {
                    Error::Options(format!(
                        "JOB_COMPLETION_INDEX is set: give the completion count with --shard-count or {COUNT_VAR}"
                    ))
                })?,
            };
            if count == 0 || index >= count {
                return Err(Error::Options(format!("JOB_COMPLETION_INDEX {index} is outside 0..{count}")));
            }
            return Ok(Shard { index, count, source: ShardSource::Kubernetes });
        }
        Ok(Shard::WHOLE)
    }

    /// Whether this shard renders image `index`.
    pub fn takes(&self, index: usize) -> bool {
        index % self.count as usize == self.index as usize
    }

    /// One line for the run's output: which shard this is and where that came from.
    pub fn describe(&self) -> String {
        let from = match self.source {
            ShardSource::Whole => return "shard 0/1 (every image)".into(),
            ShardSource::Flag => "--shard",
            ShardSource::Slurm => "Slurm array task",
            ShardSource::Kubernetes => "Kubernetes job completion index",
        };
        format!("shard {}/{} (from {from})", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = vars.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn flags_and_schedulers_give_the_same_partition() {
        assert_eq!(Shard::parse("1/3").unwrap(), Shard { index: 1, count: 3, source: ShardSource::Flag });
        for bad in ["3/3", "1/0", "x/2", "1", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        // Slurm ids need not start at 0: --array=5-8 gives ids 5..8 with MIN 5.
        let s = Shard::from_env(
            env(&[("SLURM_ARRAY_TASK_ID", "6"), ("SLURM_ARRAY_TASK_MIN", "5"), ("SLURM_ARRAY_TASK_COUNT", "4")]),
            None,
        )
        .unwrap();
        assert_eq!((s.index, s.count, s.source), (1, 4, ShardSource::Slurm));
        assert!(Shard::from_env(env(&[("SLURM_ARRAY_TASK_ID", "2")]), None).is_err());
        let k = Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "2"), (COUNT_VAR, "3")]), None).unwrap();
        assert_eq!((k.index, k.count, k.source), (2, 3, ShardSource::Kubernetes));
        assert_eq!(Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "2")]), Some(5)).unwrap().count, 5);
        assert!(Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "2")]), None).is_err());
        assert_eq!(Shard::from_env(env(&[]), None).unwrap(), Shard::WHOLE);
    }

    #[test]
    fn shards_cover_every_index_exactly_once() {
        let shards: Vec<Shard> = (0..4).map(|i| Shard::parse(&format!("{i}/4")).unwrap()).collect();
        for index in 0..1000 {
            assert_eq!(shards.iter().filter(|s| s.takes(index)).count(), 1, "image {index}");
        }
    }
}
