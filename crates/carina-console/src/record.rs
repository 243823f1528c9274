//! The console's record: every decision, the boxes drawn, stops and refused requests, kept in
//! memory and appended (one JSON object per line) to the run's file as they happen.

use crate::{ConsoleError, Result};
use serde::Serialize;
use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;

/// One entry of the record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordEntry {
    /// Seconds since the console started.
    pub t_s: f64,
    /// `decision`, `stop` or `refused`.
    pub what: String,
    /// The review answered (decisions).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub review: Option<u64>,
    /// The review's kind and cycle (decisions).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<crate::ReviewKind>,
    /// Cycle (decisions).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycle: Option<u32>,
    /// The answer: `approve`, `reject` or `boxes`; for refusals the request (`POST /api/…`).
    pub detail: String,
    /// The reason given (reject) or why a request was refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The boxes drawn (`boxes`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boxes: Option<Vec<carina_hal::LabeledBox>>,
}

/// The record and its file.
pub(crate) struct Record {
    start: std::time::Instant,
    entries: Mutex<Vec<RecordEntry>>,
    file: Mutex<Option<File>>,
}

impl Default for Record {
    fn default() -> Self {
        Self {
            start: std::time::Instant::now(),
            entries: Mutex::new(Vec::new()),
            file: Mutex::new(None),
        }
    }
}

impl Record {
    /// Opens `path` and writes what was recorded before to it.
    pub fn open(&self, path: &Path) -> Result<()> {
        let err = |source| ConsoleError::Record {
            path: path.to_path_buf(),
            source,
        };
        let mut f = File::create(path).map_err(err)?;
        for e in self.entries() {
            writeln!(f, "{}", line(&e)).map_err(err)?;
        }
        *self.file.lock().unwrap_or_else(|e| e.into_inner()) = Some(f);
        Ok(())
    }

    /// Seconds since the console started.
    pub fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Adds `e`; a failed write is reported on stderr (the entry stays in memory).
    pub fn add(&self, e: RecordEntry) {
        if let Some(f) = self.file.lock().unwrap_or_else(|e| e.into_inner()).as_mut()
            && let Err(err) = writeln!(f, "{}", line(&e)).and_then(|_| f.flush())
        {
            eprintln!("console: writing the record failed: {err}");
        }
        self.entries
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(e);
    }

    /// A refused request, also on stderr for the person at the terminal.
    pub fn refused(&self, request: &str, reason: &str) {
        eprintln!("console: refused {request}: {reason}");
        self.add(RecordEntry {
            t_s: self.now_s(),
            what: "refused".into(),
            review: None,
            kind: None,
            cycle: None,
            detail: request.to_string(),
            reason: Some(reason.to_string()),
            boxes: None,
        });
    }

    pub fn entries(&self) -> Vec<RecordEntry> {
        self.entries
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

fn line(e: &RecordEntry) -> String {
    serde_json::to_string(e).unwrap_or_else(|err| format!("{{\"error\":\"{err}\"}}"))
}
