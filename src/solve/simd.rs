//! Which family of dense kernels runs: scalar, AVX2 + FMA or AVX-512F, chosen once per
//! process from the CPU, or forced by `FACEBAKE_SIMD=scalar|avx2|avx512|native`.
//!
//! Every family computes the same bits (see [`crate::solve::dense`]): SIMD lanes run
//! across independent outputs, never across a sum. The variable exists so that one
//! machine can prove it, and to rule the SIMD code out when a result looks wrong.

use std::sync::OnceLock;

/// The environment variable that forces a family.
pub const ENV: &str = "FACEBAKE_SIMD";

/// A kernel family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    Scalar,
    Avx2,
    Avx512,
}

impl Family {
    /// The name `FACEBAKE_SIMD` and `bench --json`'s `kernel` field use.
    pub fn name(self) -> &'static str {
        match self {
            Family::Scalar => "scalar",
            Family::Avx2 => "avx2",
            Family::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run the family.
    pub fn available(self) -> bool {
        match self {
            Family::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Family::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Family::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest family this CPU has.
    pub fn native() -> Self {
        [Family::Avx512, Family::Avx2]
            .into_iter()
            .find(|f| f.available())
            .unwrap_or(Family::Scalar)
    }

    /// Every family this CPU can run, narrowest first.
    pub fn supported() -> Vec<Self> {
        [Family::Scalar, Family::Avx2, Family::Avx512]
            .into_iter()
            .filter(|f| f.available())
            .collect()
    }
}

/// The family a `FACEBAKE_SIMD` value asks for (`None` or empty: native). A family the
/// CPU lacks is an error, not a fallback: a forced family is a request to prove
/// something, and silently running another would prove nothing.
pub fn parse(value: Option<&str>) -> Result<Family, String> {
    let family = match value.map(str::trim) {
        None | Some("") | Some("native") => return Ok(Family::native()),
        Some("scalar") => Family::Scalar,
        Some("avx2") => Family::Avx2,
        Some("avx512") => Family::Avx512,
        Some(other) => {
            return Err(format!(
                "{ENV}={other}: expected scalar, avx2, avx512 or native"
            ));
        }
    };
    if family.available() {
        Ok(family)
    } else {
        Err(format!(
            "{ENV}={}: this CPU lacks it (it has: {})",
            family.name(),
            Family::supported()
                .iter()
                .map(|f| f.name())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    }
}

static FAMILY: OnceLock<Result<Family, String>> = OnceLock::new();

/// Reads `FACEBAKE_SIMD` once; the CLI calls it first so that a bad value is an error
/// before any work.
pub fn init() -> Result<Family, String> {
    FAMILY
        .get_or_init(|| parse(std::env::var(ENV).ok().as_deref()))
        .clone()
}

/// The family in force for this process.
///
/// # Panics
/// When `FACEBAKE_SIMD` is invalid and [`init`] was not checked first.
pub fn family() -> Family {
    init().unwrap_or_else(|e| panic!("{e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_and_missing_families_are_errors() {
        assert_eq!(parse(None).unwrap(), Family::native());
        assert_eq!(parse(Some("native")).unwrap(), Family::native());
        assert_eq!(parse(Some("scalar")).unwrap(), Family::Scalar);
        assert!(parse(Some("sse9")).unwrap_err().contains("expected scalar"));
        for f in [Family::Avx2, Family::Avx512] {
            assert_eq!(parse(Some(f.name())).is_ok(), f.available(), "{f:?}");
        }
    }
}
