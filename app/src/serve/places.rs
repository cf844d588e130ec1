//! Places at once: sessions, followers, connections still sending their request. A
//! [`Counter`] hands out [`Slot`]s up to a cap, and a slot gives its place back when dropped.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts what is open at once; [`Slot`] gives a place back when dropped.
#[derive(Debug, Default)]
pub struct Counter(AtomicUsize);

pub struct Slot(Arc<Counter>);

impl Counter {
    pub fn take(self: &Arc<Self>, cap: usize) -> Option<Slot> {
        let mut n = self.0.load(Ordering::SeqCst);
        loop {
            if n >= cap {
                return None;
            }
            match self
                .0
                .compare_exchange(n, n + 1, Ordering::SeqCst, Ordering::SeqCst)
            {
                Ok(_) => return Some(Slot(self.clone())),
                Err(now) => n = now,
            }
        }
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.0.fetch_sub(1, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Threads really at once take and give back places: never more than the cap are held,
    /// and every place comes back.
    #[test]
    fn threads_at_once_never_hold_more_than_the_cap() {
        let counter = Arc::new(Counter::default());
        let held = Arc::new(AtomicUsize::new(0));
        let most = Arc::new(AtomicUsize::new(0));
        let threads: Vec<_> = (0..8)
            .map(|_| {
                let (counter, held, most) = (counter.clone(), held.clone(), most.clone());
                std::thread::spawn(move || {
                    let mut taken = 0;
                    for _ in 0..20_000 {
                        if let Some(slot) = counter.take(3) {
                            let now = held.fetch_add(1, Ordering::SeqCst) + 1;
                            most.fetch_max(now, Ordering::SeqCst);
                            taken += 1;
                            held.fetch_sub(1, Ordering::SeqCst);
                            drop(slot);
                        }
                    }
                    taken
                })
            })
            .collect();
        let taken: usize = threads.into_iter().map(|t| t.join().unwrap()).sum();
        assert!(taken > 0);
        assert!(
            most.load(Ordering::SeqCst) <= 3,
            "{}",
            most.load(Ordering::SeqCst)
        );
        assert_eq!(counter.0.load(Ordering::SeqCst), 0);
    }
}
