//! The one executor of sweeps, lobe diagrams and frontiers: a rayon pool of a given
//! number of threads that maps a task over a range of indices, in parallel, with
//! results in index order, each worker thread keeping its own scratch (workspaces,
//! simulators) across tasks, and every finished task reported to an [`Observer`].
//!
//! Determinism: a task is a function of its index alone (its scratch holds buffers,
//! never results), so the results do not depend on the number of threads.

use crate::error::Result;
use crate::observer::Observer;
use crate::settings::{self, InvalidSetting, Setting};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::Mutex;

/// Runs tasks in parallel on its own thread pool.
pub struct Executor<'o> {
    pool: rayon::ThreadPool,
    observer: &'o dyn Observer,
}

/// One scratch value per worker thread of an [`Executor`], kept across its tasks.
pub struct PerThread<S> {
    slots: Vec<Mutex<S>>,
}

impl<'o> Executor<'o> {
    /// A pool of `threads` workers (default: every core) reporting to `observer`.
    pub fn new(threads: Option<usize>, observer: &'o dyn Observer) -> Result<Self> {
        let threads = settings::threads(threads)?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| {
                InvalidSetting::new(
                    Setting::Threads,
                    threads,
                    format!("cannot start the thread pool: {e}"),
                )
            })?;
        Ok(Executor { pool, observer })
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The observer progress is reported to.
    pub fn observer(&self) -> &dyn Observer {
        self.observer
    }

    /// Fresh scratch for every worker thread.
    pub fn scratch<S: Default>(&self) -> PerThread<S> {
        PerThread {
            slots: (0..self.threads()).map(|_| Mutex::default()).collect(),
        }
    }

    /// `task(scratch, i)` for every `i` in `range`, in parallel, in the order of `i`;
    /// each finished task advances the observer by one.
    pub fn map<S, R, F>(&self, scratch: &PerThread<S>, range: Range<u64>, task: F) -> Vec<R>
    where
        S: Send,
        R: Send,
        F: Fn(&mut S, u64) -> R + Sync,
    {
        self.pool.install(|| {
            range
                .into_par_iter()
                .map(|i| {
                    let k = rayon::current_thread_index().unwrap_or(0) % scratch.slots.len();
                    let mut s = scratch.slots[k]
                        .lock()
                        .unwrap_or_else(|poisoned| poisoned.into_inner());
                    let r = task(&mut s, i);
                    self.observer.advance(1);
                    r
                })
                .collect()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observer::NoProgress;
    use std::sync::atomic::{AtomicU64, Ordering};

    struct Count(AtomicU64);
    impl Observer for Count {
        fn advance(&self, n: u64) {
            self.0.fetch_add(n, Ordering::Relaxed);
        }
    }

    #[test]
    fn results_come_in_order_for_any_number_of_threads() {
        for threads in [1, 2, 3] {
            let exec = Executor::new(Some(threads), &NoProgress).unwrap();
            assert_eq!(exec.threads(), threads);
            let scratch = exec.scratch::<Vec<u64>>();
            let out = exec.map(&scratch, 10..1000, |buf, i| {
                buf.push(i);
                i * i
            });
            assert_eq!(out, (10..1000u64).map(|i| i * i).collect::<Vec<_>>());
            let seen: usize = scratch.slots.iter().map(|s| s.lock().unwrap().len()).sum();
            assert_eq!(seen, 990, "each task used one thread's scratch");
        }
    }

    #[test]
    fn every_task_is_reported() {
        let count = Count(AtomicU64::new(0));
        let exec = Executor::new(Some(2), &count).unwrap();
        exec.map(&exec.scratch::<()>(), 0..77, |_, i| i);
        assert_eq!(count.0.load(Ordering::Relaxed), 77);
        assert!(Executor::new(Some(0), &NoProgress).is_err());
    }
}
