//! The thread pool of the batch calls, made per process: a child started by `fork`
//! inherits the parent's memory but none of its threads, so a pool inherited from the
//! parent would wait forever for workers that do not exist. The pool remembers the
//! process it was made in and is made anew in any other.

use std::sync::{Arc, Mutex};

use rayon::{ThreadPool, ThreadPoolBuilder};

static POOL: Mutex<Option<(u32, Arc<ThreadPool>)>> = Mutex::new(None);

/// Runs `f` in this process's pool (made on first use, one worker per core).
pub fn install<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let pid = std::process::id();
    let pool = {
        // A lock held by a parent thread at the moment of `fork` would never be released
        // in the child: a poisoned or contended lock falls back to a pool of its own.
        let mut guard = match POOL.try_lock() {
            Ok(g) => Some(g),
            Err(std::sync::TryLockError::Poisoned(p)) => Some(p.into_inner()),
            Err(std::sync::TryLockError::WouldBlock) => None,
        };
        match guard.as_deref_mut() {
            Some(Some((p, pool))) if *p == pid => Arc::clone(pool),
            Some(slot) => {
                let pool = Arc::new(new_pool());
                *slot = Some((pid, Arc::clone(&pool)));
                pool
            }
            None => Arc::new(new_pool()),
        }
    };
    pool.install(f)
}

fn new_pool() -> ThreadPool {
    ThreadPoolBuilder::new()
        .thread_name(|i| format!("opspace-batch-{i}"))
        .build()
        .expect("a thread pool (the system refused threads)")
}
