//! The supervisor's console in a browser.
//!
//! [`Console::start`] serves one page from a local HTTP server (axum on its own tokio runtime,
//! in threads of this process) with live updates over server-sent events: the stage and cycle,
//! the cautery and both arms, the latest capture with the detector's boxes and scores and the
//! masks as overlays, the review flags, and the cuts made so far. The workflow asks its
//! questions through [`Console::supervisor`], the same [`carina_hal::Supervisor`] interface
//! as the terminal: on a segmentation review the person accepts, rejects (re-image) or draws
//! the trachea and tumor boxes; on a cut review they see the planned path on the image and as
//! a side profile against the fitted surface, and approve or reject. A stop button is always
//! there: it raises the run's [`carina_hal::Interrupt`], so the procedure ends with the
//! cautery off and the arm stopped, and a pending review is answered "reject".
//!
//! Who may act: the URL printed at start carries a random token; a request without it is
//! refused (403) and logged, as is an action from another origin or for another host. The
//! server binds 127.0.0.1 unless told otherwise ([`ConsoleOptions::bind`]). A lost connection
//! never approves anything: the workflow waits, and Ctrl-C (the same interrupt) still ends
//! the run safely. Every decision, the boxes drawn, and every refused request go to the run's
//! record ([`Console::record_to`], JSON lines).
//!
//! The page is one HTML file compiled into the binary: it loads nothing from any other host.

mod decision;
mod image;
mod observer;
mod record;
mod server;
mod snapshot;
mod state;
mod supervisor;
#[cfg(feature = "testing")]
pub mod testing;

pub use record::RecordEntry;
pub use state::{CellStatus, ReviewKind};

use carina_hal::Interrupt;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::Path;
use std::sync::Arc;

/// Errors of the console.
#[derive(Debug, thiserror::Error)]
pub enum ConsoleError {
    /// The server could not start.
    #[error("console: cannot listen on {addr}: {source}")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// A non-loopback address without the explicit permission.
    #[error(
        "console: {0} is not a loopback address; binding to it lets other machines reach the console (pass the explicit flag to allow it)"
    )]
    NotLoopback(IpAddr),
    /// The record file could not be opened.
    #[error("console: cannot open the record {path}: {source}")]
    Record {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The runtime could not start.
    #[error("console: {0}")]
    Runtime(String),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, ConsoleError>;

/// Where and how the console listens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConsoleOptions {
    /// Address to bind (port 0: any free port).
    pub bind: SocketAddr,
    /// Allow a non-loopback address (anyone who can reach it and has the token can act).
    pub allow_remote: bool,
}

impl Default for ConsoleOptions {
    /// 127.0.0.1, a free port, loopback only.
    fn default() -> Self {
        Self {
            bind: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0),
            allow_remote: false,
        }
    }
}

/// A running console. Clones share it; the server stops when the last clone is dropped.
#[derive(Clone)]
pub struct Console {
    shared: Arc<state::Shared>,
    _server: Arc<server::Server>,
}

impl std::fmt::Debug for Console {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Console")
            .field("addr", &self._server.addr)
            .finish_non_exhaustive()
    }
}

impl Console {
    /// Starts the server; `interrupt` is the run's stop flag (the stop button raises it).
    pub fn start(options: ConsoleOptions, interrupt: Interrupt) -> Result<Console> {
        let ip = options.bind.ip();
        if !ip.is_loopback() && !options.allow_remote {
            return Err(ConsoleError::NotLoopback(ip));
        }
        let shared = Arc::new(state::Shared::new(new_token(), interrupt));
        let server = server::Server::start(options.bind, shared.clone())?;
        Ok(Console {
            shared,
            _server: Arc::new(server),
        })
    }

    /// The address the server listens on.
    pub fn addr(&self) -> SocketAddr {
        self._server.addr
    }

    /// The page's URL, token included (print it for the person who started the run).
    pub fn url(&self) -> String {
        format!("http://{}/?token={}", self.addr(), self.shared.token)
    }

    /// The run's token.
    pub fn token(&self) -> &str {
        &self.shared.token
    }

    /// Appends every decision and refused request, as JSON lines, to `path` (created).
    pub fn record_to(&self, path: &Path) -> Result<()> {
        self.shared.record.open(path)
    }

    /// The record so far (decisions, refusals, stops), oldest first.
    pub fn record(&self) -> Vec<RecordEntry> {
        self.shared.record.entries()
    }

    /// The supervisor the workflow asks: each review waits for the person's answer.
    pub fn supervisor(&self) -> supervisor::ConsoleSupervisor {
        supervisor::ConsoleSupervisor::new(self.shared.clone())
    }

    /// The observer that keeps the page current (stage, captures, boxes, masks, path, cuts).
    pub fn observer(&self) -> observer::ConsoleObserver {
        observer::ConsoleObserver::new(self.shared.clone())
    }

    /// Shows the cell's state (cautery, arms) as the backend reports it now.
    pub fn set_status(&self, status: CellStatus) {
        self.shared.update(|s| s.status = Some(status));
    }

    /// Shows the run's end (what ended it), so the page can say so.
    pub fn set_finished(&self, how: &str) {
        let how = how.to_string();
        self.shared.update(|s| s.finished = Some(how));
    }

    /// The review waiting for an answer, if any (kind and id).
    pub fn pending(&self) -> Option<(ReviewKind, u64)> {
        self.shared.pending()
    }
}

pub use observer::ConsoleObserver;
pub use supervisor::ConsoleSupervisor;

/// 128 random bits from the operating system's generator, as hex.
fn new_token() -> String {
    use rand::RngCore;
    let mut b = [0u8; 16];
    rand::rng().fill_bytes(&mut b);
    b.iter().map(|x| format!("{x:02x}")).collect()
}
