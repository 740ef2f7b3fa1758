//! Stage 1's use of a second core: work split in two, the spare half on a
//! named scoped thread. Every item is computed by exactly one thread into its
//! own place, so results never depend on the split.

/// Runs `spare` on a second thread and `here` on this one, and returns when
/// both are done (both here unless `two`). If no thread can be started,
/// `spare` runs here as well: never skipped.
pub(super) fn in_parallel(two: bool, spare: impl FnOnce() + Send, here: impl FnOnce()) {
    if !two {
        here();
        spare();
        return;
    }
    let job = std::sync::Mutex::new(Some(spare));
    let run_job = || {
        let f = job.lock().ok().and_then(|mut g| g.take());
        if let Some(f) = f {
            f();
        }
    };
    std::thread::scope(|s| {
        let worker = std::thread::Builder::new()
            .name("telligram-stage1".into())
            .spawn_scoped(s, run_job);
        here();
        match worker {
            Ok(h) => {
                let _ = h.join();
            }
            Err(_) => run_job(),
        }
    });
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
}
