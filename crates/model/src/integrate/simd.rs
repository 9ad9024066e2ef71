//! The run-time choice between the baseline and the AVX2 copies of the hot loops.

#[cfg(doc)]
use super::Integrator;

#[cfg(target_arch = "x86_64")]
static WIDE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Enables (the default) or disables the run-time dispatch of [`Integrator::solve`] to its
/// AVX2 copy, process-wide; returns the previous setting. Both paths give bit-identical
/// results; this exists so that tests and benchmarks can compare them.
pub fn set_wide_vectors(enabled: bool) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        WIDE.swap(enabled, std::sync::atomic::Ordering::Relaxed)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = enabled;
        false
    }
}

/// True when the AVX2 copies of the hot loops may run: enabled by [`set_wide_vectors`]
/// (the default) and supported by the CPU.
#[inline]
pub(crate) fn wide_vectors() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        WIDE.load(std::sync::atomic::Ordering::Relaxed) && std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The choice of [`wide_vectors`] made once (per run, say) so that hot calls need not
/// ask again; only [`Wide::now`] makes one, so a `Wide` that says yes proves the CPU
/// has AVX2.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wide(bool);

impl Wide {
    /// The current choice: [`wide_vectors`].
    pub(crate) fn now() -> Self {
        Wide(wide_vectors())
    }

    /// Whether the AVX2 copies may run.
    #[inline(always)]
    pub(crate) fn get(self) -> bool {
        self.0
    }
}
