//! Work spread over all cores, with results that do not depend on the core count: the learned
//! strategies decode independent batches side by side (burn's CPU backend runs one batch on one
//! core), the fleet's search improves its starts side by side.

/// `f` of every item, computed on up to all cores; results in the order of `items`, whatever
/// the core count (each item's work must not depend on which thread runs it).
pub fn map_in_parallel<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(1, usize::from)
        .min(items.len());
    if threads <= 1 {
        return items.iter().map(f).collect();
    }
    let mut results: Vec<Option<R>> = (0..items.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let f = &f;
        let workers: Vec<_> = (0..threads)
            .map(|thread| {
                scope.spawn(move || {
                    (thread..items.len())
                        .step_by(threads)
                        .map(|index| (index, f(&items[index])))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for worker in workers {
            for (index, result) in worker.join().expect("parallel work does not panic") {
                results[index] = Some(result);
            }
        }
    });
    results
        .into_iter()
        .map(|r| r.expect("every item was computed"))
        .collect()
}
