//! Work spread over the planning threads, with results that do not depend on their count: the
//! learned strategies decode independent batches side by side (burn's CPU backend runs one batch
//! on one core), `reconstruct` re-plans its stretches side by side, a fleet plans its UAVs'
//! shares side by side.
//!
//! How many threads: `with_threads` caps them (parameter `planning_threads`; 0: every core the
//! process is given, `available_parallelism`, which honours CPU affinity and cgroup quotas).
//! The cap holds for nested work too: each of a `map_in_parallel`'s workers gets its share of
//! the cap for the work it nests, so a plan never runs more threads than the cap at once.

use std::cell::Cell;

thread_local! {
    /// This thread's cap on planning threads; 0: none set (every core).
    static THREAD_CAP: Cell<usize> = const { Cell::new(0) };
}

/// How many threads work started on this thread may use at once.
pub fn planning_threads() -> usize {
    match THREAD_CAP.get() {
        0 => std::thread::available_parallelism().map_or(1, usize::from),
        cap => cap,
    }
}

/// `f` run with at most `threads` planning threads (0: every core; more than the cores is
/// allowed), and never more than a cap this thread already has.
pub(crate) fn with_threads<R>(threads: usize, f: impl FnOnce() -> R) -> R {
    let cap = match (threads, THREAD_CAP.get()) {
        (0, _) => planning_threads(),
        (threads, 0) => threads,
        (threads, outer) => threads.min(outer),
    };
    capped(cap, f)
}

/// `f` run with this thread's cap set to `cap`, restored afterwards (a panic included).
fn capped<R>(cap: usize, f: impl FnOnce() -> R) -> R {
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            THREAD_CAP.set(self.0);
        }
    }
    let _restore = Restore(THREAD_CAP.replace(cap));
    f()
}

/// `f` of every item, computed on up to `planning_threads()` threads (this one among them);
/// results in the order of `items`, whatever the thread count (each item's work must not
/// depend on which thread runs it). A panic in `f` goes on in the caller.
pub(crate) fn map_in_parallel<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let cap = planning_threads();
    let threads = cap.min(items.len());
    if threads <= 1 {
        return items.iter().map(f).collect();
    }
    // Work nested in a worker shares the cap with the other workers.
    let nested_cap = (cap / threads).max(1);
    let work = |thread: usize| {
        capped(nested_cap, || {
            (thread..items.len())
                .step_by(threads)
                .map(|index| (index, f(&items[index])))
                .collect::<Vec<_>>()
        })
    };
    let mut results: Vec<Option<R>> = (0..items.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let work = &work;
        let workers: Vec<_> = (1..threads)
            .map(|thread| scope.spawn(move || work(thread)))
            .collect();
        let mut done = vec![work(0)];
        for worker in workers {
            done.push(
                worker
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            );
        }
        for (index, result) in done.into_iter().flatten() {
            results[index] = Some(result);
        }
    });
    results
        .into_iter()
        .map(|r| r.expect("every item was computed"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;
    use std::sync::Mutex;
    use std::thread::ThreadId;

    /// The threads that ran `items` items (each a little work, so that workers overlap), and
    /// the largest number of them running at once, under a cap of `cap`.
    fn threads_used(cap: usize, items: usize, nested: usize) -> (usize, usize) {
        let ids: Mutex<HashSet<ThreadId>> = Mutex::default();
        let running = Mutex::new((0usize, 0usize));
        let leaf = || {
            ids.lock().unwrap().insert(std::thread::current().id());
            {
                let mut r = running.lock().unwrap();
                r.0 += 1;
                r.1 = r.1.max(r.0);
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
            running.lock().unwrap().0 -= 1;
        };
        let outer: Vec<usize> = (0..items).collect();
        with_threads(cap, || {
            map_in_parallel(&outer, |_| {
                let inner: Vec<usize> = (0..nested).collect();
                map_in_parallel(&inner, |_| leaf());
            })
        });
        let most_at_once = running.lock().unwrap().1;
        let distinct = ids.lock().unwrap().len();
        (distinct, most_at_once)
    }

    #[test]
    fn the_cap_bounds_the_threads_nested_work_included() {
        assert_eq!(threads_used(1, 8, 4), (1, 1), "one thread: the caller's");
        let (_, at_once) = threads_used(2, 8, 4);
        assert!(at_once <= 2, "{at_once} at once under a cap of 2");
        let (_, at_once) = threads_used(4, 2, 4);
        assert!(at_once <= 4, "{at_once} at once under a cap of 4");
        assert!(
            at_once > 2,
            "the workers' nested work shares the cap: {at_once}"
        );
    }

    #[test]
    fn a_cap_never_rises_and_is_restored() {
        let outside = planning_threads();
        with_threads(3, || {
            assert_eq!(planning_threads(), 3);
            with_threads(8, || assert_eq!(planning_threads(), 3));
            with_threads(0, || assert_eq!(planning_threads(), 3));
            with_threads(1, || assert_eq!(planning_threads(), 1));
        });
        assert_eq!(planning_threads(), outside);
    }

    #[test]
    fn results_keep_the_order_of_the_items_and_panics_reach_the_caller() {
        let items: Vec<u64> = (0..37).collect();
        for cap in [1, 2, 3, 8] {
            let squares = with_threads(cap, || map_in_parallel(&items, |i| i * i));
            assert_eq!(squares, items.iter().map(|i| i * i).collect::<Vec<_>>());
        }
        let panicked = std::panic::catch_unwind(|| {
            with_threads(2, || {
                map_in_parallel(&items, |&i| assert_ne!(i, 30, "item thirty"))
            })
        });
        let payload = panicked.expect_err("the worker's panic goes on");
        let message = payload
            .downcast_ref::<String>()
            .cloned()
            .unwrap_or_default();
        assert!(message.contains("item thirty"), "{message}");
        assert_eq!(planning_threads(), with_threads(0, planning_threads));
    }
}
