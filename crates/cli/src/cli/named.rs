//! clap value parsers for the engine's named choices ([`illume::options::Named`]): the engine
//! defines each value's name and help once; the command line lists them, suggests the nearest on a
//! typo, and parses them into the engine's own types.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use illume::options::{Named, Shading, ShadingMethod};

/// Parses `T` by its [`Named::name`].
pub fn named<T: Named + Send + Sync>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(T::ALL.iter().map(|v| PossibleValue::new(v.name()).help(v.help())))
        .map(|s| T::from_name(&s).expect("clap accepted one of the possible values"))
}

/// `--shading`: one of the methods for every mesh, or `auto` (per mesh).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShadingArg {
    All(ShadingMethod),
    Auto,
}

impl ShadingArg {
    /// The flag's value: a method's name, or `auto`.
    pub fn name(self) -> &'static str {
        match self {
            ShadingArg::All(m) => m.name(),
            ShadingArg::Auto => "auto",
        }
    }

    pub fn shading(self, tolerance: f64) -> Shading {
        match self {
            ShadingArg::All(m) => Shading::All(m),
            ShadingArg::Auto => Shading::Auto { tolerance },
        }
    }
}

/// As the method prints (`Phong`, `Auto`).
impl std::fmt::Display for ShadingArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShadingArg::All(m) => write!(f, "{m:?}"),
            ShadingArg::Auto => f.write_str("Auto"),
        }
    }
}

pub fn shading() -> impl TypedValueParser<Value = ShadingArg> {
    let methods = ShadingMethod::ALL.iter().map(|m| PossibleValue::new(m.name()).help(m.help()));
    let auto = PossibleValue::new("auto").help("per mesh, the cheapest method whose estimated error is under --tolerance");
    PossibleValuesParser::new(methods.chain([auto]))
        .map(|s| ShadingMethod::from_name(&s).map_or(ShadingArg::Auto, ShadingArg::All))
}
