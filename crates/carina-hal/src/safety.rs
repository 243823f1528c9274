//! Fault handling: on any fault, switch the cautery off and stop every arm.

use crate::traits::{Arm, Cautery};
use crate::{HalError, Result};

/// Switches the cautery off first, then stops every arm. Every device is tried even if an
/// earlier one fails; the first failure is returned.
pub fn stop_all(cautery: &dyn Cautery, arms: &[&dyn Arm]) -> Result<()> {
    let mut first_err: Option<HalError> = cautery.set_power_w(0.0).err();
    for arm in arms {
        if let Err(e) = arm.stop() {
            first_err.get_or_insert(e);
        }
    }
    first_err.map_or(Ok(()), Err)
}

/// Runs `op`; if it fails, calls [`stop_all`] before returning the original error.
pub fn guarded<T>(
    cautery: &dyn Cautery,
    arms: &[&dyn Arm],
    op: impl FnOnce() -> Result<T>,
) -> Result<T> {
    op().inspect_err(|_| {
        let _ = stop_all(cautery, arms);
    })
}
