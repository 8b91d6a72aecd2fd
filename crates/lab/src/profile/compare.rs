//! A/B comparison of two option sets or two builds.
//!
//! Paired ([`alternate`], [`paired`]): frames of A and B alternate on one machine, so the drift of
//! its speed over seconds and minutes (±25 % here: other processes, clocks, caches) reaches both
//! sides of a pair alike and cancels in the pair's ratio B/A. The order alternates too (AB, BA,
//! AB, …), so neither side always runs second. The result per pass and per frame is the median of
//! the per-pair ratios, a bootstrap 95 % interval of it, and how many pairs favoured each side.
//!
//! Unpaired ([`unpaired`]): two runs measured apart (two saved reports): the ratio of their
//! medians with a bootstrap interval over each run's own noise, which cannot include the drift
//! between the runs.

use super::FrameSample;
use crate::stats::{median, paired_ratio, unpaired_ratio, PairedRatio, UnpairedRatio};
use serde::{Deserialize, Serialize};

/// The quantities compared, in the order they are reported: the frame's GPU span, its host wall
/// time, then each pass both sides have.
pub const FRAME_GPU: &str = "frame (GPU span)";
pub const FRAME_HOST: &str = "frame (host wall)";

/// How the two sides were measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    /// Alternating frames, in one process or two in lock-step.
    Paired,
    /// Two runs measured apart.
    Unpaired,
}

/// The statistic of one quantity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ratio {
    Paired(PairedRatio),
    Unpaired(UnpairedRatio),
}

impl Ratio {
    /// The point estimate of B/A.
    pub fn value(&self) -> f64 {
        match self {
            Ratio::Paired(r) => r.median,
            Ratio::Unpaired(r) => r.ratio,
        }
    }

    pub fn ci95(&self) -> Option<[f64; 2]> {
        match self {
            Ratio::Paired(r) => r.ci95,
            Ratio::Unpaired(r) => r.ci95,
        }
    }

    /// Whether the 95 % interval excludes 1: B differs from A.
    pub fn detected(&self) -> bool {
        self.ci95().is_some_and(|[lo, hi]| lo > 1.0 || hi < 1.0)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RatioRow {
    /// [`FRAME_GPU`], [`FRAME_HOST`] or a pass.
    pub name: String,
    pub a_median_ms: f64,
    pub b_median_ms: f64,
    pub ratio: Ratio,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub design: Design,
    pub a: String,
    pub b: String,
    /// Pairs (paired), or A's frames (unpaired).
    pub a_frames: usize,
    pub b_frames: usize,
    pub rows: Vec<RatioRow>,
    /// Passes only one side has (a different method, a light loop with a tile pass).
    pub only_in_a: Vec<String>,
    pub only_in_b: Vec<String>,
}

/// Each quantity's samples, NaN in a frame that lacks a pass.
fn series(samples: &[FrameSample], name: &str) -> Vec<f64> {
    samples
        .iter()
        .map(|s| match name {
            FRAME_GPU => s.gpu_ms,
            FRAME_HOST => s.host_ms,
            pass => s.pass(pass).map_or(f64::NAN, |p| p.gpu_ms),
        })
        .collect()
}

fn pass_names(samples: &[FrameSample]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for p in samples.iter().flat_map(|s| &s.passes) {
        if !names.contains(&p.name) {
            names.push(p.name.clone());
        }
    }
    names
}

fn compare(
    design: Design,
    (a_label, a): (&str, &[FrameSample]),
    (b_label, b): (&str, &[FrameSample]),
    stat: fn(&[f64], &[f64]) -> Ratio,
) -> Comparison {
    let (a_passes, b_passes) = (pass_names(a), pass_names(b));
    let common = a_passes.iter().filter(|n| b_passes.contains(n)).cloned();
    let rows = [FRAME_GPU.to_string(), FRAME_HOST.to_string()]
        .into_iter()
        .chain(common)
        .map(|name| {
            let (sa, sb) = (series(a, &name), series(b, &name));
            RatioRow {
                a_median_ms: median(sa.iter().copied()),
                b_median_ms: median(sb.iter().copied()),
                ratio: stat(&sa, &sb),
                name,
            }
        })
        .collect();
    Comparison {
        design,
        a: a_label.to_string(),
        b: b_label.to_string(),
        a_frames: a.len(),
        b_frames: b.len(),
        rows,
        only_in_a: a_passes.iter().filter(|n| !b_passes.contains(n)).cloned().collect(),
        only_in_b: b_passes.iter().filter(|n| !a_passes.contains(n)).cloned().collect(),
    }
}

/// The paired comparison of `b` against `a`: element i of each is pair i.
pub fn paired(a: (&str, &[FrameSample]), b: (&str, &[FrameSample])) -> Comparison {
    assert_eq!(a.1.len(), b.1.len(), "paired samples come in pairs");
    compare(Design::Paired, a, b, |a, b| Ratio::Paired(paired_ratio(a, b)))
}

/// The unpaired comparison of two separately measured runs.
pub fn unpaired(a: (&str, &[FrameSample]), b: (&str, &[FrameSample])) -> Comparison {
    compare(Design::Unpaired, a, b, |a, b| Ratio::Unpaired(unpaired_ratio(a, b)))
}

/// Which side renders first in pair `i`: A in even pairs, B in odd ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Order {
    AB,
    BA,
}

impl Order {
    pub fn of_pair(i: usize) -> Self {
        if i.is_multiple_of(2) {
            Order::AB
        } else {
            Order::BA
        }
    }
}

/// Renders pairs while `more(pairs done)` says so: one frame of each side per pair, in
/// [`Order::of_pair`] order. Returns A's and B's samples, pair by pair.
pub fn alternate<E>(
    mut more: impl FnMut(usize) -> bool,
    mut a: impl FnMut() -> Result<FrameSample, E>,
    mut b: impl FnMut() -> Result<FrameSample, E>,
) -> Result<(Vec<FrameSample>, Vec<FrameSample>), E> {
    let (mut sa, mut sb) = (Vec::new(), Vec::new());
    while more(sa.len()) {
        match Order::of_pair(sa.len()) {
            Order::AB => {
                sa.push(a()?);
                sb.push(b()?);
            }
            Order::BA => {
                sb.push(b()?);
                sa.push(a()?);
            }
        }
    }
    Ok((sa, sb))
}

#[cfg(test)]
mod tests {
    use super::super::PassSample;
    use super::*;

    fn frame(gpu: f64, passes: &[(&str, f64)]) -> FrameSample {
        FrameSample {
            at_ms: 0.0,
            host_ms: gpu + 1.0,
            gpu_ms: gpu,
            prepare_ms: 0.1,
            record_ms: 0.1,
            submit_wait_ms: gpu + 0.5,
            readback_ms: 0.3,
            passes: passes
                .iter()
                .map(|&(name, ms)| PassSample {
                    name: name.into(),
                    gpu_ms: ms,
                    start_ms: 0.0,
                    vertex_invocations: None,
                    fragment_invocations: None,
                    compute_invocations: None,
                })
                .collect(),
        }
    }

    #[test]
    fn alternation_swaps_the_order_every_pair() {
        let log = std::cell::RefCell::new(String::new());
        let (a, b) = alternate::<()>(
            |n| n < 4,
            || {
                log.borrow_mut().push('A');
                Ok(frame(1.0, &[]))
            },
            || {
                log.borrow_mut().push('B');
                Ok(frame(2.0, &[]))
            },
        )
        .unwrap();
        assert_eq!(log.into_inner(), "ABBAABBA");
        assert_eq!((a.len(), b.len()), (4, 4));
    }

    #[test]
    fn rows_for_the_frame_and_the_common_passes() {
        let a: Vec<_> = (0..10).map(|i| frame(10.0 + i as f64, &[("gbuffer", 4.0), ("lighting", 6.0 + i as f64)])).collect();
        let b: Vec<_> = (0..10)
            .map(|i| {
                frame(
                    1.2 * (10.0 + i as f64),
                    &[("vertex lighting", 1.0), ("gbuffer", 4.0), ("lighting", 1.2 * (6.0 + i as f64))],
                )
            })
            .collect();
        let c = paired(("A", &a), ("B", &b));
        let names: Vec<&str> = c.rows.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, [FRAME_GPU, FRAME_HOST, "gbuffer", "lighting"]);
        assert_eq!(c.only_in_b, ["vertex lighting"]);
        assert!(c.only_in_a.is_empty());
        let lighting = &c.rows[3];
        assert!((lighting.ratio.value() - 1.2).abs() < 1e-9 && lighting.ratio.detected(), "{lighting:?}");
        let Ratio::Paired(r) = lighting.ratio else { panic!("paired") };
        assert_eq!((r.a_faster, r.b_faster), (10, 0));
        assert!(!c.rows[2].ratio.detected(), "equal G-buffer times: {:?}", c.rows[2]);
        let u = unpaired(("A", &a), ("B", &b[..7]));
        assert_eq!(u.design, Design::Unpaired);
        assert!(matches!(u.rows[0].ratio, Ratio::Unpaired(_)));
    }
}
