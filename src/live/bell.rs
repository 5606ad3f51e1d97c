//! The bell a front end's event loop waits on: whatever the loop owns that has news for it
//! — the session thread with a reply, a connection with a message — rings it after queuing
//! the news, so that the loop sleeps until then instead of looking every few milliseconds.
//!
//! A bell is handed out before anyone listens (the threads that ring it are started with
//! the host or the worker) and told what ringing does once ([`Bell::on_ring`]); until then,
//! and for a host or worker driven by a test that waits on its queues itself, it is silent.

use std::fmt;
use std::sync::{Arc, OnceLock};

type Ring = Box<dyn Fn() + Send + Sync>;

/// See the module docs. Clones ring the same bell.
#[derive(Clone, Default)]
pub struct Bell(Arc<OnceLock<Ring>>);

impl Bell {
    /// What ringing does from now on (the first call decides; later ones are ignored).
    pub fn on_ring(&self, ring: impl Fn() + Send + Sync + 'static) {
        let _ = self.0.set(Box::new(ring));
    }

    /// Tells whoever listens that there is news; nothing if nobody does yet.
    pub fn ring(&self) {
        if let Some(ring) = self.0.get() {
            ring();
        }
    }
}

impl fmt::Debug for Bell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0.get().is_some() {
            "Bell(heard)"
        } else {
            "Bell(silent)"
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn a_bell_rings_for_its_listener_from_every_clone_once_heard() {
        let bell = Bell::default();
        let clone = bell.clone();
        clone.ring();
        let rung = Arc::new(AtomicUsize::new(0));
        let count = Arc::clone(&rung);
        bell.on_ring(move || {
            count.fetch_add(1, Ordering::SeqCst);
        });
        clone.ring();
        bell.ring();
        // A second listener does not replace the first.
        bell.on_ring(|| panic!("not this one"));
        bell.ring();
        assert_eq!(rung.load(Ordering::SeqCst), 3);
    }
}
