//! `carina-workflow`: the resection procedure of the paper, written once against the
//! `carina-hal` traits so that the same code drives the simulated cell and the real one.
//!
//! Each cycle (see [`Stage`]) takes a snapshot, detects the trachea and the tumor, lets the
//! supervisor accept the boxes or draw new ones, segments them into a trachea cloud (minus the
//! tumor) and a tumor cloud, fits z = P(x, y) to the trachea, plans cut *i* at the scene's offset
//! above it together with the prediction of cut *i + 1*, and reports the self-supervision RMSE
//! between cut *i* as predicted last cycle and as planned now. After the supervisor approves, the
//! arm reaches in, cuts left to right and back with the cautery on, retracts home, and the gripper
//! tensions the tumor. The cut positions are fixed in cycle 0: `cuts` paths over the tumor's
//! length L, shifted by L / cuts, as in the paper.
//!
//! This crate never depends on `carina-sim`, `carina-ur` or rapier; ground truth is the
//! caller's business, through an [`Observer`].

pub mod config;
pub mod error;
pub mod observer;
pub mod procedure;
pub mod record;
pub mod report;
pub mod state;

pub use config::ProcedureConfig;
pub use error::{Result, WorkflowError};
pub use observer::{
    CaptureWriter, NoObserver, Observer, Observers, Progress, RecordKeeper, panic_message,
};
pub use procedure::{Devices, Perception, run};
pub use record::{CycleRecord, Report, ToolCheckRecord};
pub use report::{
    CycleTruth, IouSummary, ToolCheckSummary, WorkflowSummary, write_cycles_csv, write_json,
};
pub use state::{Ended, Stage};
