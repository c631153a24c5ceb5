//! Remembered set-up: the last few results of a pure, costly function of a small key, kept
//! process-wide so that a loop of calls (an optimisation, a sweep, the threads of one batch)
//! pays each one once. The values are those the function returns, so no result changes.

use std::sync::Mutex;

/// Remembers the last `keep` results of `f(key)` in `cache` (most recent first). The lock is
/// not held while `f` runs, so `f` may itself use another cache.
pub(crate) fn memo<K: PartialEq, V: Clone>(
    cache: &Mutex<Vec<(K, V)>>,
    keep: usize,
    key: K,
    f: impl FnOnce() -> V,
) -> V {
    if let Some(v) = {
        let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
        to_front(&mut c, |(k, _)| *k == key).map(|(_, v)| v.clone())
    } {
        return v;
    }
    let v = f();
    let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
    c.insert(0, (key, v.clone()));
    c.truncate(keep);
    v
}

/// Moves the first entry of a most-recent-first `list` that matches to the front, and returns
/// it there.
pub(crate) fn to_front<E>(list: &mut Vec<E>, matches: impl Fn(&E) -> bool) -> Option<&E> {
    let i = list.iter().position(matches)?;
    let hit = list.remove(i);
    list.insert(0, hit);
    list.first()
}
