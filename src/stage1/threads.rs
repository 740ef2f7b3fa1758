//! Stage 1's use of a second core: work split in two, the spare half on one
//! persistent named thread (`telligram-stage1`, a one-thread rayon pool
//! started on first use). Every item is computed by exactly one thread into
//! its own place, so results never depend on the split.
//!
//! The thread is kept, not started per call: a fresh thread per split (several
//! per iteration) cost its start-up and, on every start, the page faults of a
//! new stack, measurable at Stage 1's sub-millisecond iterations.

use std::sync::OnceLock;

/// The spare core's thread; `None` if it could not be started.
fn pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
    POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .thread_name(|_| "telligram-stage1".into())
            .build()
            .ok()
    })
    .as_ref()
}

/// Runs `spare` on the second thread and `here` on this one, and returns
/// `here`'s result when both are done (both here unless `two`). If the thread
/// cannot be started, `spare` runs here as well: never skipped.
pub(super) fn in_parallel<R>(two: bool, spare: impl FnOnce() + Send, here: impl FnOnce() -> R) -> R {
    match pool() {
        Some(p) if two => p.in_place_scope(|s| {
            s.spawn(|_| spare());
            here()
        }),
        _ => {
            let r = here();
            spare();
            r
        }
    }
}

/// One piece of independent work for [`share_tasks`].
pub(super) type Task<'a> = Box<dyn FnOnce() + Send + 'a>;

/// Runs `here` on this thread and every task once, the two threads each
/// taking the next task not yet taken (this one after `here`), and returns
/// `here`'s result when all are done. Which thread runs a task varies; what
/// it computes must not depend on that (each task writes its own outputs).
pub(super) fn share_tasks<R>(two: bool, tasks: Vec<Task<'_>>, here: impl FnOnce() -> R) -> R {
    let queue = std::sync::Mutex::new(tasks.into_iter());
    let drain = || loop {
        // The lock is held only to take a task, never while one runs.
        let next = queue.lock().unwrap_or_else(|e| e.into_inner()).next();
        match next {
            Some(task) => task(),
            None => break,
        }
    };
    in_parallel(two, drain, || {
        let r = here();
        drain();
        r
    })
}

/// Calls `f(index, item)` for every item, the second half of the items on a
/// second thread when `two` and there are at least two.
pub(super) fn for_each_split<T: Send>(items: &mut [T], two: bool, f: impl Fn(usize, &mut T) + Sync) {
    let m = items.len().div_ceil(2);
    let (first, second) = items.split_at_mut(m);
    let f = &f;
    in_parallel(
        two && !second.is_empty(),
        move || {
            for (i, item) in second.iter_mut().enumerate() {
                f(m + i, item);
            }
        },
        || {
            for (i, item) in first.iter_mut().enumerate() {
                f(i, item);
            }
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_is_visited_once_with_its_index() {
        for n in 0..6 {
            for two in [false, true] {
                let mut items = vec![0usize; n];
                for_each_split(&mut items, two, |i, v| *v += i + 1);
                assert_eq!(items, (1..=n).collect::<Vec<_>>(), "n {n}, two {two}");
            }
        }
    }

    #[test]
    fn every_task_runs_once_and_here_returns() {
        for n in 0..6 {
            for two in [false, true] {
                let mut done = vec![0usize; n];
                let tasks: Vec<Task> = done
                    .iter_mut()
                    .enumerate()
                    .map(|(i, d)| Box::new(move || *d += i + 1) as Task)
                    .collect();
                let r = share_tasks(two, tasks, || 7);
                assert_eq!(r, 7);
                assert_eq!(done, (1..=n).collect::<Vec<_>>(), "n {n}, two {two}");
            }
        }
    }
}
