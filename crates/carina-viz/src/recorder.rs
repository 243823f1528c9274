//! The recorder: one rerun recording stream, the current time, and what was logged.

use crate::capture::annotation_context;
use crate::error::{Result, VizError};
use crate::paths;
use re_sdk::{AsComponents, RecordingStream, RecordingStreamBuilder};
use re_sdk_types::archetypes::{Scalars, TextLog, ViewCoordinates};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

/// The simulation-time timeline (seconds on the backend's clock, set by the caller).
pub const SIM_TIME: &str = "sim_time";
/// The cycle timeline (0-based resection cycle).
pub const CYCLE: &str = "cycle";
/// The rerun application id of Carina recordings.
pub const APPLICATION_ID: &str = "carina";

/// How much a recording keeps (the defaults keep a six-cut trial well under 50 MB).
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    /// Most points logged per segmentation cloud (trachea, tumor); decimated by stride.
    pub max_cloud_points: usize,
    /// Most points logged per tissue material on each tissue update.
    pub max_tissue_points: usize,
    /// Highest rate of link transforms and tool-tip samples (Hz of sim time).
    pub link_rate_hz: f64,
    /// Rate at which the growing tool-tip trace is re-logged (Hz of sim time).
    pub trace_rate_hz: f64,
    /// JPEG quality of the colour images (1–100).
    pub jpeg_quality: u8,
    /// Grid nodes per side of the fitted-surface mesh.
    pub surface_grid: usize,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            max_cloud_points: 20_000,
            max_tissue_points: 30_000,
            link_rate_hz: 30.0,
            trace_rate_hz: 2.0,
            jpeg_quality: 85,
            surface_grid: 48,
        }
    }
}

/// A rerun recorder of a Carina run.
///
/// Cheap to clone: clones share one stream and one state, so the workflow can own one as its
/// [`carina_workflow::Observer`] while the simulator logs robots and tissue through another.
/// Every method takes `&self`; logging failures in the observer hooks (which cannot return
/// errors) are kept and returned by [`Recorder::finish`].
#[derive(Clone)]
pub struct Recorder {
    inner: Arc<Inner>,
}

struct Inner {
    stream: RecordingStream,
    target: String,
    state: Mutex<State>,
}

/// Mutable recorder state, behind the mutex.
pub(crate) struct State {
    pub(crate) options: RecorderOptions,
    pub(crate) sim_time_s: f64,
    pub(crate) cycle: u32,
    /// Rows logged per entity path.
    pub(crate) rows: BTreeMap<String, usize>,
    pub(crate) first_error: Option<VizError>,
    /// Sim time of the last link-pose row per robot.
    pub(crate) last_link_s: BTreeMap<String, f64>,
    /// Last logged pose per link entity.
    pub(crate) last_link_pose: BTreeMap<String, carina_core::Pose>,
    pub(crate) trace: crate::robot::TipTrace,
    pub(crate) world_from_trachea: Option<carina_core::Pose>,
    pub(crate) warned_no_trachea: bool,
    /// Set by [`Recorder::finish`]: the file is closed and nothing more is logged.
    pub(crate) finished: bool,
}

impl State {
    /// Logs `archetype` at `entity` (at the current time), counting the row and keeping the
    /// first error.
    pub(crate) fn log<A: AsComponents + ?Sized>(
        &mut self,
        rec: &RecordingStream,
        entity: &str,
        archetype: &A,
    ) {
        if !self.finished {
            let r = rec.log(entity, archetype);
            self.count(entity, r);
        }
    }

    /// As [`State::log`], static (timeless).
    pub(crate) fn log_static<A: AsComponents + ?Sized>(
        &mut self,
        rec: &RecordingStream,
        entity: &str,
        archetype: &A,
    ) {
        if !self.finished {
            let r = rec.log_static(entity, archetype);
            self.count(entity, r);
        }
    }

    fn count(&mut self, entity: &str, r: re_sdk::RecordingStreamResult<()>) {
        match r {
            Ok(()) => *self.rows.entry(entity.to_owned()).or_default() += 1,
            Err(e) => self.keep(VizError::Log {
                entity: entity.to_owned(),
                message: e.to_string(),
            }),
        }
    }

    /// Keeps the first error.
    pub(crate) fn keep(&mut self, e: VizError) {
        if self.first_error.is_none() {
            self.first_error = Some(e);
        }
    }
}

impl Recorder {
    /// Records to an `.rrd` file (created, with its folder; overwritten if it exists).
    pub fn to_file(path: impl AsRef<Path>) -> Result<Self> {
        Self::to_file_with(path, RecorderOptions::default())
    }

    /// [`Recorder::to_file`] with options.
    pub fn to_file_with(path: impl AsRef<Path>, options: RecorderOptions) -> Result<Self> {
        let path = path.as_ref();
        make_parent(path)?;
        let target = path.display().to_string();
        let stream = builder().save(path).map_err(|e| VizError::Start {
            target: target.clone(),
            message: e.to_string(),
        })?;
        Ok(Self::start(stream, target, options))
    }

    /// Records to an `.rrd` file (as [`Recorder::to_file_with`]) and streams the same rows live
    /// to a running viewer at `addr` (as [`Recorder::connect_with`]).
    pub fn to_file_and_viewer(
        path: impl AsRef<Path>,
        addr: &str,
        options: RecorderOptions,
    ) -> Result<Self> {
        use re_sdk::external::re_uri::ProxyUri;
        let path = path.as_ref();
        make_parent(path)?;
        let url = grpc_url(addr);
        let target = format!("{} and {url}", path.display());
        let start = |message: String| VizError::Start {
            target: target.clone(),
            message,
        };
        let uri: ProxyUri = url.parse().map_err(|e| start(format!("{e}")))?;
        let file = re_sdk::sink::FileSink::new(path).map_err(|e| start(e.to_string()))?;
        let stream = builder()
            .set_sinks((file, re_sdk::sink::GrpcSink::new(uri)))
            .map_err(|e| start(e.to_string()))?;
        Ok(Self::start(stream, target, options))
    }

    /// Streams live to a running viewer (`rerun`, which listens on `127.0.0.1:9876` by default)
    /// over gRPC. `addr` is `host:port` (e.g. `127.0.0.1:9876`) or a full
    /// `rerun+http://host:port/proxy` URL. The connection is made in the background: an
    /// unreachable viewer shows up as an error from [`Recorder::finish`].
    pub fn connect(addr: &str) -> Result<Self> {
        Self::connect_with(addr, RecorderOptions::default())
    }

    /// [`Recorder::connect`] with options.
    pub fn connect_with(addr: &str, options: RecorderOptions) -> Result<Self> {
        let url = grpc_url(addr);
        let stream = builder()
            .connect_grpc_opts(url.clone())
            .map_err(|e| VizError::Start {
                target: url.clone(),
                message: e.to_string(),
            })?;
        Ok(Self::start(stream, url, options))
    }

    fn start(stream: RecordingStream, target: String, options: RecorderOptions) -> Self {
        // Only the caller's clock: no wall-clock `log_time` (nor `log_tick`) timeline, so a
        // recording of a deterministic run has deterministic timelines.
        stream.set_log_time_enabled(false);
        stream.set_log_tick_enabled(false);
        let state = State {
            options,
            sim_time_s: 0.0,
            cycle: 0,
            rows: BTreeMap::new(),
            first_error: None,
            last_link_s: BTreeMap::new(),
            last_link_pose: BTreeMap::new(),
            trace: Default::default(),
            world_from_trachea: None,
            warned_no_trachea: false,
            finished: false,
        };
        let r = Self {
            inner: Arc::new(Inner {
                stream,
                target,
                state: Mutex::new(state),
            }),
        };
        r.with(|st, rec| {
            st.log_static(rec, paths::WORLD, &ViewCoordinates::RIGHT_HAND_Z_UP());
            st.log_static(rec, paths::WORLD, &annotation_context());
        });
        r
    }

    /// Runs `f` with the state locked and the stream's time set to the current time.
    pub(crate) fn with<R>(&self, f: impl FnOnce(&mut State, &RecordingStream) -> R) -> R {
        let mut st = self
            .inner
            .state
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        let rec = &self.inner.stream;
        rec.set_duration_secs(SIM_TIME, st.sim_time_s);
        rec.set_time_sequence(CYCLE, i64::from(st.cycle));
        f(&mut st, rec)
    }

    /// Where the recording goes (file path or gRPC URL).
    pub fn target(&self) -> &str {
        &self.inner.target
    }

    /// Sets the `sim_time` of what is logged next (s on the backend's clock; ignored if not
    /// finite).
    pub fn set_sim_time_s(&self, sim_time_s: f64) {
        if sim_time_s.is_finite() {
            self.with(|st, _| st.sim_time_s = sim_time_s);
        }
    }

    /// The rate (Hz of sim time) at which link poses are logged
    /// ([`RecorderOptions::link_rate_hz`]).
    pub fn link_rate_hz(&self) -> f64 {
        self.with(|st, _| st.options.link_rate_hz)
    }

    /// The current `sim_time` (s).
    pub fn sim_time_s(&self) -> f64 {
        self.with(|st, _| st.sim_time_s)
    }

    /// Sets the `cycle` of what is logged next (the observer hooks set it themselves).
    pub fn set_cycle(&self, cycle: u32) {
        self.with(|st, _| {
            if st.cycle != cycle {
                st.trace.clear();
            }
            st.cycle = cycle;
        });
    }

    /// A free-form line in the event log (supervisor decisions, faults), at info level.
    pub fn log_event(&self, text: &str) {
        self.log_text(paths::LOG_EVENTS, "INFO", text);
    }

    /// A warning line in the event log.
    pub fn log_warning(&self, text: &str) {
        self.log_text(paths::LOG_EVENTS, "WARN", text);
    }

    pub(crate) fn log_text(&self, entity: &str, level: &str, text: &str) {
        let line = TextLog::new(text).with_level(level);
        self.with(|st, rec| st.log(rec, entity, &line));
    }

    /// One scalar at `metrics/<name>` (put the unit in the name: `tip_error_mm`).
    pub fn log_metric(&self, name: &str, value: f64) {
        let entity = paths::metric(name);
        self.with(|st, rec| st.log(rec, &entity, &Scalars::single(value)));
    }

    /// The tumor volume removed so far (% of the pre-procedure volume), `metrics/tumor_removed_pct`.
    pub fn log_removal_pct(&self, removed_pct: f64) {
        self.log_metric("tumor_removed_pct", removed_pct);
    }

    /// Rows logged so far per entity path (static rows included).
    pub fn rows(&self) -> BTreeMap<String, usize> {
        self.with(|st, _| st.rows.clone())
    }

    /// Flushes what was logged to the sink (blocking; at most 30 s for a viewer).
    pub fn flush(&self) -> Result<()> {
        self.inner
            .stream
            .flush_with_timeout(Duration::from_secs(30))
            .map_err(|e| VizError::Flush(e.to_string()))
    }

    /// Ends the recording: flushes it, closes an `.rrd` file (writing its footer, without which
    /// readers refuse it) and returns the first error any logging call met (observer hooks
    /// included). Every clone sees the end: what is logged afterwards is dropped. Dropping the
    /// last clone also closes the file, but reports nothing.
    pub fn finish(&self) -> Result<()> {
        let flushed = self.flush();
        let first = self.with(|st, rec| {
            if !st.finished {
                st.finished = true;
                // Replaces a file sink by an in-memory one; dropping the file sink joins its
                // writer thread, which writes the footer. Streaming sinks are left as they are.
                rec.finalize_deferred_sinks();
            }
            st.first_error.take()
        });
        flushed?;
        first.map_or(Ok(()), Err)
    }
}

fn builder() -> RecordingStreamBuilder {
    // `enabled(true)`: a `RERUN=off` in the environment must not silently drop the recording.
    RecordingStreamBuilder::new(APPLICATION_ID).enabled(true)
}

/// `host:port` → `rerun+http://host:port/proxy`; full URLs pass through.
/// Creates the folder a recording file goes into.
fn make_parent(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| VizError::Folder {
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

pub(crate) fn grpc_url(addr: &str) -> String {
    if addr.contains("://") {
        addr.to_owned()
    } else {
        format!("rerun+http://{addr}/proxy")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grpc_url_forms() {
        assert_eq!(
            grpc_url("127.0.0.1:9876"),
            "rerun+http://127.0.0.1:9876/proxy"
        );
        assert_eq!(grpc_url("rerun+http://h:1/proxy"), "rerun+http://h:1/proxy");
    }

    #[test]
    fn bad_url_is_an_error_naming_it() {
        let err = Recorder::connect("http://[::1")
            .err()
            .map(|e| e.to_string());
        let err = err.unwrap_or_default();
        assert!(err.contains("http://[::1"), "{err}");
    }

    #[test]
    fn file_recorder_counts_rows_and_writes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/r.rrd");
        let r = Recorder::to_file(&path).unwrap();
        r.set_sim_time_s(1.5);
        r.log_metric("x_mm", 2.0);
        r.log_metric("x_mm", 3.0);
        r.log_event("hello");
        r.finish().unwrap();
        let rows = r.rows();
        assert_eq!(rows.get("metrics/x_mm"), Some(&2));
        assert_eq!(rows.get(paths::LOG_EVENTS), Some(&1));
        assert_eq!(rows.get(paths::WORLD), Some(&2));
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size > 100);
        assert_eq!(r.sim_time_s(), 1.5);
        // Finished means closed: later rows go nowhere, a second finish is harmless.
        r.clone().log_metric("x_mm", 4.0);
        r.finish().unwrap();
        assert_eq!(r.rows().get("metrics/x_mm"), Some(&2));
        drop(r);
        assert_eq!(std::fs::metadata(&path).unwrap().len(), size);
    }
}
