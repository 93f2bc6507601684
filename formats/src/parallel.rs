//! Two pieces of a large load at once. A 1M-vertex asset is read, decoded and uploaded in
//! tens of milliseconds, where a thread costs tens of microseconds; below a size given at each
//! call site the work stays on one thread.

/// Runs `a` on a second thread and `b` on this one when `parallel`, else both here, `a` first.
/// A thread that cannot start is no error: `a` then runs here too. A panic in `a` continues on
/// this thread, as if `a` had run here.
pub fn join<RA: Send, RB>(
    parallel: bool,
    mut a: impl FnMut() -> RA + Send,
    b: impl FnOnce() -> RB,
) -> (RA, RB) {
    if !parallel {
        return (a(), b());
    }
    // `a` is lent to the thread, so that it is still here when the thread does not start;
    // `b` then comes back out of the scope, unrun.
    let outcome =
        std::thread::scope(
            |scope| match std::thread::Builder::new().spawn_scoped(scope, &mut a) {
                Ok(thread) => {
                    let rb = b();
                    match thread.join() {
                        Ok(ra) => Ok((ra, rb)),
                        Err(panic) => std::panic::resume_unwind(panic),
                    }
                }
                Err(_) => Err(b),
            },
        );
    match outcome {
        Ok(both) => both,
        Err(b) => (a(), b()),
    }
}

#[cfg(test)]
mod tests {
    use super::join;

    #[test]
    fn both_run_and_keep_their_results_apart() {
        for parallel in [false, true] {
            let (a, b) = join(parallel, || (0..1000u64).sum::<u64>(), || "here");
            assert_eq!((a, b), (499_500, "here"));
        }
    }

    #[test]
    fn work_in_a_runs_on_another_thread_when_parallel() {
        let here = std::thread::current().id();
        let (there, _) = join(true, || std::thread::current().id(), || ());
        assert_ne!(there, here);
        let (there, _) = join(false, || std::thread::current().id(), || ());
        assert_eq!(there, here);
    }
}
