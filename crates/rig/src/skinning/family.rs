//! Which family of CPU kernels runs: scalar, AVX2 + FMA or AVX-512, for the skinning
//! kernels here and the sampling and blending kernels of `puppetry-anim` (it lives in
//! this crate because every kernel crate depends on it).
//!
//! ```text
//!  KernelFamily::force_on_this_thread ──▶ (this thread, inside the closure)
//!          │ none
//!          ▼
//!  PUPPETRY_SIMD=avx512|avx2|scalar ──▶ read once per process, lowered to what the CPU has
//!          │ unset, empty or "auto"
//!          ▼
//!  KernelFamily::detected() ──▶ the best family the CPU has
//! ```
//!
//! [`KernelFamily::active`] is always a family the CPU supports: asking for one it lacks
//! (or an unknown name) in `PUPPETRY_SIMD` is not an error, because the variable is read
//! by library code that has no error to return. Instead the best supported family at or
//! below the one asked for runs, and one line on stderr says so. Forcing a lower family
//! always works; the scalar family runs anywhere.

use std::cell::Cell;
use std::sync::OnceLock;

/// The environment variable that forces a kernel family for the whole process.
pub const ENV_VAR: &str = "PUPPETRY_SIMD";

/// A family of CPU kernels, ordered from the lowest (runs anywhere) to the highest.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum KernelFamily {
    /// Plain Rust, no target features: every CPU.
    Scalar,
    /// x86_64 with AVX2 and FMA (8 lanes of `f32`).
    Avx2,
    /// x86_64 with AVX-512 F, BW and DQ (16 lanes; also needs AVX2 and FMA, which every
    /// such CPU has).
    Avx512,
}

/// A family this CPU lacks, asked for by [`KernelFamily::force_on_this_thread`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "the {requested} kernels need {}, which this CPU lacks (the best it has: {best})",
    requested.features()
)]
pub struct FamilyUnavailable {
    /// The family asked for.
    pub requested: KernelFamily,
    /// The best family this CPU has.
    pub best: KernelFamily,
}

/// A `PUPPETRY_SIMD` value that names no family.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{value}` names no kernel family (expected avx512, avx2 or scalar)")]
pub struct UnknownFamily {
    /// The value given.
    pub value: String,
}

impl KernelFamily {
    /// Every family, lowest first.
    pub const ALL: [KernelFamily; 3] = [Self::Scalar, Self::Avx2, Self::Avx512];

    /// The name `PUPPETRY_SIMD` and benchmark rows use: `scalar`, `avx2`, `avx512`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Scalar => "scalar",
            Self::Avx2 => "avx2",
            Self::Avx512 => "avx512",
        }
    }

    /// The CPU features the family's kernels are compiled for.
    #[must_use]
    pub const fn features(self) -> &'static str {
        match self {
            Self::Scalar => "no extensions",
            Self::Avx2 => "x86_64 AVX2 and FMA",
            Self::Avx512 => "x86_64 AVX-512 F, BW and DQ (with AVX2 and FMA)",
        }
    }

    /// Whether this CPU has what the family's kernels are compiled for.
    #[must_use]
    pub fn is_supported(self) -> bool {
        match self {
            Self::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => {
                std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => {
                Self::Avx2.is_supported()
                    && std::is_x86_feature_detected!("avx512f")
                    && std::is_x86_feature_detected!("avx512bw")
                    && std::is_x86_feature_detected!("avx512dq")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The families this CPU supports, lowest first (always starts with `Scalar`).
    pub fn supported() -> impl DoubleEndedIterator<Item = KernelFamily> {
        Self::ALL.into_iter().filter(|f| f.is_supported())
    }

    /// The best family this CPU supports.
    #[must_use]
    pub fn detected() -> KernelFamily {
        Self::supported().last().unwrap_or(Self::Scalar)
    }

    /// The family the kernels run now, on this thread: the one forced by
    /// [`force_on_this_thread`](Self::force_on_this_thread) if any, else the one
    /// [`ENV_VAR`] names (read on the first call; a family the CPU lacks, or an unknown
    /// name, gives the best one below it and a line on stderr), else
    /// [`detected`](Self::detected). Always a family the CPU supports.
    #[must_use]
    pub fn active() -> KernelFamily {
        FORCED.get().unwrap_or_else(|| {
            static FROM_ENV: OnceLock<KernelFamily> = OnceLock::new();
            *FROM_ENV.get_or_init(|| {
                let value = std::env::var(ENV_VAR).ok();
                let (family, note) = choose(value.as_deref(), Self::detected());
                if let Some(note) = note {
                    eprintln!("puppetry: {note}");
                }
                family
            })
        })
    }

    /// Runs `f` with every kernel this thread dispatches in it using `self`, whatever
    /// `PUPPETRY_SIMD` says: how tests and benchmarks run each family in one process.
    /// Other threads are not affected; the previous choice comes back when `f` returns
    /// or unwinds.
    ///
    /// # Errors
    /// [`FamilyUnavailable`] when the CPU lacks the family (`f` is not run).
    pub fn force_on_this_thread<R>(self, f: impl FnOnce() -> R) -> Result<R, FamilyUnavailable> {
        if !self.is_supported() {
            return Err(FamilyUnavailable {
                requested: self,
                best: Self::detected(),
            });
        }
        struct Restore(Option<KernelFamily>);
        impl Drop for Restore {
            fn drop(&mut self) {
                FORCED.set(self.0);
            }
        }
        let _restore = Restore(FORCED.replace(Some(self)));
        Ok(f())
    }
}

impl std::fmt::Display for KernelFamily {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for KernelFamily {
    type Err = UnknownFamily;

    /// `scalar`, `avx2` or `avx512` (also `avx-512`), any case, surrounding spaces ignored.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "scalar" => Ok(Self::Scalar),
            "avx2" => Ok(Self::Avx2),
            "avx512" | "avx-512" => Ok(Self::Avx512),
            _ => Err(UnknownFamily {
                value: s.to_owned(),
            }),
        }
    }
}

thread_local! {
    /// The family forced on this thread by `force_on_this_thread`.
    static FORCED: Cell<Option<KernelFamily>> = const { Cell::new(None) };
}

/// The family for a `PUPPETRY_SIMD` value on a CPU whose best family is `best`, and the
/// note to print when it is not the one asked for.
fn choose(value: Option<&str>, best: KernelFamily) -> (KernelFamily, Option<String>) {
    let Some(value) =
        value.filter(|v| !v.trim().is_empty() && !v.trim().eq_ignore_ascii_case("auto"))
    else {
        return (best, None);
    };
    match value.parse::<KernelFamily>() {
        Ok(requested) if requested <= best => (requested, None),
        Ok(requested) => (
            best,
            Some(format!(
                "{ENV_VAR}={value}: {}; using {best}",
                FamilyUnavailable { requested, best }
            )),
        ),
        Err(e) => (best, Some(format!("{ENV_VAR}: {e}; using {best}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back() {
        for f in KernelFamily::ALL {
            assert_eq!(f.name().parse::<KernelFamily>(), Ok(f));
        }
        assert_eq!(
            " AVX-512 ".parse::<KernelFamily>(),
            Ok(KernelFamily::Avx512)
        );
        assert!("sse2".parse::<KernelFamily>().is_err());
    }

    #[test]
    fn the_variable_picks_a_family_at_or_below_the_best() {
        use KernelFamily::{Avx2, Avx512, Scalar};
        for best in KernelFamily::ALL {
            assert_eq!(choose(None, best), (best, None));
            assert_eq!(choose(Some(" "), best), (best, None));
            assert_eq!(choose(Some("auto"), best), (best, None));
            assert_eq!(choose(Some("scalar"), best), (Scalar, None));
        }
        assert_eq!(choose(Some("avx2"), Avx512), (Avx2, None));
        assert_eq!(choose(Some("avx512"), Avx512), (Avx512, None));
        // A family the CPU lacks, or no family: the best there is, with a note.
        let (family, note) = choose(Some("avx512"), Avx2);
        assert_eq!(family, Avx2);
        let note = note.expect("a note for a missing family");
        assert!(
            note.contains("PUPPETRY_SIMD=avx512") && note.contains("using avx2"),
            "{note}"
        );
        let (family, note) = choose(Some("avx3"), Scalar);
        assert_eq!(family, Scalar);
        assert!(note.is_some_and(|n| n.contains("`avx3`")));
    }

    #[test]
    fn forcing_is_per_thread_and_undone_on_return() {
        let before = KernelFamily::active();
        let inside = KernelFamily::Scalar.force_on_this_thread(|| {
            let other = std::thread::spawn(KernelFamily::active)
                .join()
                .expect("the thread returns");
            (KernelFamily::active(), other)
        });
        assert_eq!(inside, Ok((KernelFamily::Scalar, before)));
        assert_eq!(KernelFamily::active(), before);
        for f in KernelFamily::ALL {
            let r = f.force_on_this_thread(KernelFamily::active);
            assert_eq!(r.is_ok(), f.is_supported(), "{f}");
        }
    }
}
