//! `carina-hal`: the backend traits the Carina workflow is written against.
//!
//! A backend (the rapier simulation, the real UR cell) implements [`Arm`], [`RgbdCamera`],
//! [`Cautery`], [`Gripper`] and [`Clock`]; the person (or a simulated expert) implements
//! [`Supervisor`]. [`dummy`] holds simple in-memory implementations, [`guard`] the safety
//! decorators every motion passes through (one stack order for every backend), [`checks`] the
//! command checks every backend applies (trajectory start, cautery power, gripper travel),
//! [`motion`] the motion-id bookkeeping every arm shares, and `conformance` (feature
//! `testing`) the suite every backend must pass.

pub mod checks;
pub mod dummy;
pub mod error;
pub mod guard;
pub mod interrupt;
pub mod motion;
pub mod safety;
pub mod sequence;
pub mod supervisor;
pub mod terminal;
pub mod traits;

#[cfg(feature = "testing")]
pub mod conformance;

pub use error::{HalError, Result};
pub use interrupt::Interrupt;
pub use supervisor::{
    CutReview, Decision, DetectionClass, LabeledBox, SegmentationReview, Supervisor,
    ToolCheckReview,
};
pub use terminal::{LineSource, StdinLines, TerminalSupervisor};
pub use traits::{Arm, Cautery, Clock, Gripper, MotionId, MotionStatus, RgbdCamera};
