//! The stability suite: thirteen cases where a shading method, or the lighting equation itself, is
//! wrong, undefined or numerically fragile. Each case renders small images with every method it
//! applies to, measures what each method does (against the f64 truth or an analytic expectation) and
//! states the bound that `crates/lab/tests/stability.rs` asserts and `illume stability` reports. Where a method
//! is expected to be wrong (Gouraud's lost highlight, flat shading's edges, coarse tessellation) the
//! case measures how wrong, and asserts only that the methods that must be right are right and that
//! the wrong one is measurably wrong. Every render of every case also counts NaN/Inf pixels; the
//! bound is zero. The rules illume follows in each case are written up in docs/stability.md.

mod common;
mod geometry;
mod lights;
mod method_errors;
mod non_finite;
mod numeric_range;
pub mod report;
mod tessellation;
mod undefined_terms;

use illume::renderer::Context;
use illume::Result;

/// What a measurement is required to satisfy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// value ≤ limit.
    AtMost(f64),
    /// value ≥ limit.
    AtLeast(f64),
    /// Reported only (how wrong a method that is expected to be wrong is); must still be finite.
    Report,
}

impl Bound {
    pub fn holds(&self, value: f64) -> bool {
        match *self {
            Bound::AtMost(l) => value <= l,
            Bound::AtLeast(l) => value >= l,
            Bound::Report => value.is_finite(),
        }
    }
}

impl std::fmt::Display for Bound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Bound::AtMost(l) => write!(f, "<= {}", report::number(l)),
            Bound::AtLeast(l) => write!(f, ">= {}", report::number(l)),
            Bound::Report => write!(f, "report"),
        }
    }
}

impl serde::Serialize for Bound {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

/// One number a case measured for one method.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Measurement {
    /// "Flat", "Gouraud", "Phong", "Forward", or "reference" for a CPU-side (f64) measurement.
    pub method: String,
    pub quantity: String,
    pub value: f64,
    pub bound: Bound,
    pub ok: bool,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct CaseReport {
    pub id: u32,
    pub name: String,
    pub measurements: Vec<Measurement>,
    /// What the case sets up and the rule illume follows, in a sentence or two each.
    pub notes: Vec<String>,
}

impl CaseReport {
    pub fn ok(&self) -> bool {
        self.measurements.iter().all(|m| m.ok)
    }

    pub fn failures(&self) -> Vec<&Measurement> {
        self.measurements.iter().filter(|m| !m.ok).collect()
    }
}

/// A case of the suite: its number, title and the function that runs it.
pub struct Case {
    pub id: u32,
    pub name: &'static str,
    pub run: fn(&Context) -> Result<CaseReport>,
}

/// Every case, numbered as in docs/stability.md.
pub const CASES: [Case; 13] = [
    Case { id: 1, name: method_errors::HIGHLIGHT, run: method_errors::gouraud_highlight },
    Case { id: 2, name: method_errors::EDGES, run: method_errors::flat_edges },
    Case { id: 3, name: method_errors::RENORMALISE, run: method_errors::renormalisation },
    Case { id: 4, name: undefined_terms::SHININESS, run: undefined_terms::shininess },
    Case { id: 5, name: undefined_terms::LIGHT_AT_SURFACE, run: undefined_terms::light_at_surface },
    Case { id: 6, name: undefined_terms::HALF_VECTOR, run: undefined_terms::half_vector_and_facing },
    Case { id: 7, name: geometry::DEGENERATE, run: geometry::normals_and_degenerate },
    Case { id: 8, name: lights::SPOT, run: lights::spotlights },
    Case { id: 9, name: geometry::PRECISION, run: geometry::position_precision },
    Case { id: 10, name: lights::MANY, run: lights::many_and_bright },
    Case { id: 11, name: non_finite::NAME, run: non_finite::non_finite_parameters },
    Case { id: 12, name: tessellation::NAME, run: tessellation::tessellation_matrix },
    Case { id: 13, name: numeric_range::NAME, run: numeric_range::numeric_range },
];

/// Case `id` (1–13).
pub fn case(id: u32) -> Option<&'static Case> {
    CASES.iter().find(|c| c.id == id)
}

/// Runs every case on `ctx`, in order.
pub fn run_all(ctx: &Context) -> Result<Vec<CaseReport>> {
    CASES.iter().map(|c| (c.run)(ctx)).collect()
}
