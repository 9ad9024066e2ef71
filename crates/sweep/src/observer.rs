//! Progress of a run, as the executor reports it: an [`Observer`] hears when a phase of
//! tasks begins, every finished task, and the end. The default does nothing
//! ([`NoProgress`]); the `drillsweep` binary shows a progress bar.

/// Hears the progress of a run. Called from the worker threads: implementations must
/// be cheap and thread-safe.
pub trait Observer: Sync {
    /// A phase of `total` tasks (`what`: "points", "brackets") begins.
    fn begin(&self, what: &'static str, total: u64) {
        let _ = (what, total);
    }

    /// `n` more tasks are done.
    fn advance(&self, n: u64) {
        let _ = n;
    }

    /// The phase is over.
    fn end(&self) {}

    /// Something the user should know that does not stop the run (a damaged
    /// checkpoint recomputed), in words.
    fn notice(&self, message: &str) {
        let _ = message;
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Observer for NoProgress {}
