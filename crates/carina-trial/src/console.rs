//! The browser console in a trial ([`carina_console`]): the cell's state shown on it while the
//! workflow runs.

use carina_console::{CellStatus, Console};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often the page's cautery and arm state is refreshed.
const STATUS_PERIOD: Duration = Duration::from_millis(200);

/// The state of the cell from its readings. Only reads: on the sim nothing it calls draws
/// from the seeded noise, so a console leaves the trial as the seed makes it.
pub(crate) fn status(
    cautery_power_w: f64,
    (ur10e_q, ur10e_qd): (&[f64], &[f64]),
    (ur5_q, ur5_qd): (&[f64], &[f64]),
) -> CellStatus {
    let fastest = |qd: &[f64]| qd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    CellStatus {
        cautery_power_w,
        ur10e_q_rad: ur10e_q.to_vec(),
        ur10e_speed_rad_per_s: fastest(ur10e_qd),
        ur5_q_rad: ur5_q.to_vec(),
        ur5_speed_rad_per_s: fastest(ur5_qd),
        error: None,
    }
}

/// Runs `work`; with a console, a thread shows `read()` on it every [`STATUS_PERIOD`] until
/// `work` returns, and once more after.
pub(crate) fn with_status<T>(
    console: Option<&Console>,
    read: impl Fn() -> CellStatus + Sync,
    work: impl FnOnce() -> T,
) -> T {
    let Some(console) = console else {
        return work();
    };
    let done = AtomicBool::new(false);
    std::thread::scope(|s| {
        s.spawn(|| {
            while !done.load(Ordering::SeqCst) {
                console.set_status(read());
                std::thread::sleep(STATUS_PERIOD);
            }
        });
        let out = work();
        done.store(true, Ordering::SeqCst);
        console.set_status(read());
        out
    })
}
