//! Error types. Every configuration error names the field (`Section:key`) and the fix.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("unknown parameter `{key}` in {file}{hint}")]
    UnknownKey { key: String, file: String, hint: String },
    #[error("missing mandatory parameter `{key}`: add it to the parameter file (e.g. `{example}`)")]
    Missing { key: String, example: String },
    #[error("invalid value for `{key}`: {reason}")]
    Invalid { key: String, reason: String },
    #[error("`{key}: {name}` is not compiled into this binary: rebuild with `--features {feature}` (e.g. `cargo build --release --features {feature}`)")]
    NotCompiledIn { key: String, name: String, feature: String },
    #[error("`{key}: {name}` is not a known implementation{suggestion}; known: {known}")]
    UnknownName { key: String, name: String, suggestion: String, known: String },
    #[error("two {axis} implementations are registered as `{name}` (by {first} and by {second}); rename one")]
    DuplicateRegistration { axis: &'static str, name: String, first: String, second: String },
    #[error("cannot read parameter file {path}: {reason}")]
    File { path: String, reason: String },
    #[error("{0}")]
    Other(String),
}

/// Errors found in particle data (initial conditions or restart files).
#[derive(Debug, Error)]
pub enum DataError {
    #[error("{field} of {ptype} particle {index} (ID {id}) is {value}: {fix}")]
    BadValue { ptype: &'static str, field: &'static str, index: usize, id: u64, value: String, fix: &'static str },
    #[error("{ptype} particle {index} (ID {id}) at {pos:?} lies outside the box [0, {size:?}); fix the ICs or set `InitialConditions:periodic: 1` so positions are wrapped")]
    OutsideBox { ptype: &'static str, index: usize, id: u64, pos: [f64; 3], size: [f64; 3] },
}

/// ", did you mean `x`?" for the closest candidate (Jaro–Winkler ≥ 0.8), or "".
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let mut best: Option<(&str, f64)> = None;
    for c in candidates {
        let s = strsim::jaro_winkler(&word.to_lowercase(), &c.to_lowercase());
        if best.map(|(_, b)| s > b).unwrap_or(true) {
            best = Some((c, s));
        }
    }
    match best {
        Some((c, s)) if s >= 0.8 => format!(", did you mean `{c}`?"),
        _ => String::new(),
    }
}
