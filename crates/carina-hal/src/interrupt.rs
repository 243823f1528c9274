//! A request to stop, raised from outside the procedure (a signal handler on SIGINT/SIGTERM, a
//! stop button) and checked by the code that moves the arm: [`crate::sequence::run_motion`]
//! polls it while it waits for a motion and stops the arm when it is raised, and the workflow
//! checks it between stages.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A shared stop flag; clones see the same flag. The default is never raised.
#[derive(Debug, Clone, Default)]
pub struct Interrupt(Arc<AtomicBool>);

impl Interrupt {
    /// A fresh, lowered flag.
    pub fn new() -> Self {
        Self::default()
    }

    /// Raises the flag; returns whether it was already raised (a second request).
    pub fn raise(&self) -> bool {
        self.0.swap(true, Ordering::SeqCst)
    }

    /// Whether the flag is raised.
    pub fn is_raised(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_the_flag_and_a_second_raise_is_reported() {
        let a = Interrupt::new();
        let b = a.clone();
        assert!(!b.is_raised());
        assert!(!a.raise());
        assert!(b.is_raised());
        assert!(b.raise(), "the second request is told apart");
    }
}
