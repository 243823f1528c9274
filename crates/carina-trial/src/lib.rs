//! `carina-trial`: one resection trial, end to end, as a library.
//!
//! * [`sim`] — the digital twin: a scene → the rapier cell ([`carina_sim`]) → the workflow
//!   ([`carina_workflow::run`]) → the ground-truth observer and the simulated expert → the
//!   report (`summary.json`, `cycles.csv`, captures). Perception is the shipped ONNX model or,
//!   with [`PerceptionChoice::Truth`], the sim's own labels (the open-loop variant that used to
//!   be `carina scripted`).
//! * [`ur`] — the same workflow on the real cell of a `cell.toml` (UR10e + UR5 over
//!   RTDE/URScript, captures from the camera's export folder), a person approving every
//!   segmentation and cut.
//!
//! Both runners compose their observers as a list ([`carina_workflow::Observers`]), so a
//! recorder or a web console joins a run by being added to it, and both write the workflow's
//! one report format ([`carina_workflow::report`]). The binary only parses arguments and
//! prints.

pub mod check;
mod console;
pub mod error;
pub mod rehearse;
pub mod robots;
pub mod sim;
pub mod study;
pub mod ur;

pub use error::{Result, TrialError};

use carina_core::scene::SupervisorPolicy;
use carina_perception::onnx::{OnnxPerception, OnnxPromptSegmenter, find_onnxruntime};
use carina_perception::{DEFAULT_MODEL, PROMPT_SEGMENTER_MODEL, Segmenter};
use std::path::{Path, PathBuf};

/// Which perception the workflow runs on.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum PerceptionChoice {
    /// The ONNX model: the given file, else the shipped `models/` one.
    #[default]
    Model,
    /// This ONNX model file.
    ModelFile(PathBuf),
    /// The simulated cell's ground-truth labels (sim only): boxes and masks from the label
    /// image of each capture, so the run tests everything but perception.
    Truth,
}

/// Which segmenter the detector's boxes prompt (with [`PerceptionChoice::Truth`] none: the
/// labels give the masks).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum SegmenterChoice {
    /// The box-prompted segmenter: the given file, else the shipped `models/` one.
    #[default]
    Prompt,
    /// This box-prompted segmenter file.
    PromptFile(PathBuf),
    /// The detector's own class map cut to the box (the first stand-in: a box can remove
    /// pixels from the mask but never add them).
    ClassMap,
}

/// Options shared by both backends.
#[derive(Debug, Clone, Default)]
pub struct TrialOptions {
    /// Output folder.
    pub out: Option<PathBuf>,
    /// Number of cuts overriding the scene's / cell's.
    pub cuts: Option<u32>,
    /// Supervisor policy overriding the scene's.
    pub supervisor: Option<SupervisorPolicy>,
    /// Write every capture (always on for the UR backend).
    pub captures: bool,
    /// Write the rerun recording `recording.rrd` ([`carina_viz`]) into the output folder.
    pub record: bool,
    /// Also stream the recording live to a running rerun viewer at this address
    /// (`host:port` or a `rerun+http://…/proxy` URL); without [`TrialOptions::record`], only
    /// stream.
    pub rerun_connect: Option<String>,
    /// The perception.
    pub perception: PerceptionChoice,
    /// The segmenter the perception's boxes prompt.
    pub segmenter: SegmenterChoice,
    /// Print nothing while running (studies run many trials at once).
    pub quiet: bool,
    /// Raised (by a signal handler) to stop the run safely: the cautery goes off, the arm
    /// stops, and the completed cycles are written, marked interrupted.
    pub interrupt: carina_hal::Interrupt,
    /// The supervisor's console in a browser: when set, it asks every review (on either
    /// backend), shows the run, and keeps its record in `console.jsonl` in the output folder.
    /// Its stop button raises [`TrialOptions::interrupt`], so start it with that flag.
    pub console: Option<carina_console::Console>,
}

/// The workspace root this crate was built from (for the shipped model and the project venv).
fn build_root() -> PathBuf {
    carina_core::fixtures::workspace_root()
}

/// A shipped file under the current folder, else under the build's workspace.
fn shipped(relative: &str) -> PathBuf {
    let here = PathBuf::from(relative);
    if here.is_file() {
        here
    } else {
        build_root().join(relative)
    }
}

/// The perception model a trial loads: `model`, else the shipped one under the current folder,
/// else under the build's workspace.
pub fn model_path(model: Option<&Path>) -> PathBuf {
    model.map_or_else(|| shipped(DEFAULT_MODEL), Path::to_path_buf)
}

/// The detector and the segmenter a trial runs, loaded.
#[derive(Debug)]
pub struct LoadedPerception {
    /// The class-map model: the detector (and the segmenter with [`SegmenterChoice::ClassMap`]).
    pub detector: OnnxPerception,
    /// Its file.
    pub model_path: PathBuf,
    /// The box-prompted segmenter, unless [`SegmenterChoice::ClassMap`].
    pub prompt: Option<(OnnxPromptSegmenter, PathBuf)>,
}

impl LoadedPerception {
    /// The segmenter the boxes prompt.
    pub fn segmenter(&self) -> &dyn Segmenter {
        match &self.prompt {
            Some((p, _)) => p,
            None => &self.detector,
        }
    }

    /// `detector file` or `detector file + segmenter file`, for reports.
    pub fn describe(&self) -> String {
        match &self.prompt {
            Some((_, p)) => format!("{} + {}", self.model_path.display(), p.display()),
            None => self.model_path.display().to_string(),
        }
    }
}

/// Loads the perception model ([`model_path`]), the segmenter `segmenter` asks for, and ONNX
/// Runtime, found by `find_onnxruntime` from the current folder, then from the build's
/// workspace.
pub fn load_perception(
    model: Option<&Path>,
    segmenter: &SegmenterChoice,
) -> Result<LoadedPerception> {
    let model_path = model_path(model);
    let cwd = std::env::current_dir().map_err(|source| TrialError::Io {
        path: ".".into(),
        source,
    })?;
    let dylib = match find_onnxruntime(&cwd) {
        Ok(p) => p,
        Err(first) => find_onnxruntime(&build_root()).map_err(|_| first)?,
    };
    let detector = OnnxPerception::load(&model_path, &dylib)?;
    let prompt_path = match segmenter {
        SegmenterChoice::Prompt => Some(shipped(PROMPT_SEGMENTER_MODEL)),
        SegmenterChoice::PromptFile(p) => Some(p.clone()),
        SegmenterChoice::ClassMap => None,
    };
    let prompt = match prompt_path {
        Some(p) => Some((OnnxPromptSegmenter::load(&p, &dylib)?, p)),
        None => None,
    };
    Ok(LoadedPerception {
        detector,
        model_path,
        prompt,
    })
}

/// Creates the output folder.
fn create_out(out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|source| TrialError::Io {
        path: out.to_path_buf(),
        source,
    })
}

/// How a run went, for the caller to print: the one-line result and whether it completed.
#[derive(Debug, Clone)]
pub struct TrialOutcome {
    /// One line: how it ended and the headline metrics.
    pub headline: String,
    /// The output folder.
    pub out: PathBuf,
    /// Every cut made or the tumor came off.
    pub completed: bool,
    /// How it ended, when it did not complete.
    pub ended: carina_workflow::Ended,
    /// A write error of an observer (captures, recording), reported after the results were
    /// written.
    pub observer_error: Option<String>,
}

/// The recording's file name in a trial's output folder.
pub const RECORDING_FILE: &str = "recording.rrd";

/// The recorder `opts` ask for: `out/recording.rrd` when `opts.record`, streamed live too
/// with `opts.rerun_connect` (or only streamed, without `record`); `None` for neither.
fn open_recorder(
    opts: &TrialOptions,
    out: &Path,
) -> Option<carina_viz::Result<carina_viz::Recorder>> {
    use carina_viz::{Recorder, RecorderOptions};
    let file = out.join(RECORDING_FILE);
    match (opts.record, opts.rerun_connect.as_deref()) {
        (false, None) => None,
        (true, None) => Some(Recorder::to_file(file)),
        (true, Some(addr)) => Some(Recorder::to_file_and_viewer(
            file,
            addr,
            RecorderOptions::default(),
        )),
        (false, Some(addr)) => Some(Recorder::connect(addr)),
    }
}

/// Starts the recording `opts` ask for: the recorder, or why it could not start (as the trial
/// reports it).
fn start_recording(
    opts: &TrialOptions,
    out: &Path,
) -> (Option<carina_viz::Recorder>, Option<String>) {
    match open_recorder(opts, out) {
        None => (None, None),
        Some(Ok(r)) => (Some(r), None),
        Some(Err(e)) => (None, Some(format!("starting the recording: {e}"))),
    }
}

/// Ends a recording; the first error it met, as the trial reports it.
fn finish_recording(recorder: &carina_viz::Recorder) -> Option<String> {
    recorder
        .finish()
        .err()
        .map(|e| format!("writing the recording: {e}"))
}

/// The observers' write errors as one line (`None` when there is none).
fn observer_errors(errors: impl IntoIterator<Item = Option<String>>) -> Option<String> {
    let all: Vec<String> = errors.into_iter().flatten().collect();
    (!all.is_empty()).then(|| all.join("; "))
}

/// Runs `f`, catching a panic as its message. The runners wrap the workflow in it: a panic in a
/// stage then ends the run `Faulted` with the completed cycles kept (the cautery switched off
/// and the arm stopped by the runner), instead of tearing down the process with nothing
/// written.
fn catch_panic<T>(f: impl FnOnce() -> T) -> std::result::Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .map_err(|p| carina_workflow::panic_message(&*p))
}

/// The report of a workflow run that returned `result`: its own, or — after a panic — the
/// keeper's record of the completed cycles, once the cautery is off and the arm stopped.
fn report_of(
    result: std::result::Result<carina_workflow::Result<carina_workflow::Report>, String>,
    keeper: &carina_workflow::RecordKeeper,
    dev: &carina_workflow::Devices<'_>,
) -> Result<carina_workflow::Report> {
    match result {
        Ok(r) => Ok(r?),
        Err(message) => {
            let stop = carina_hal::safety::stop_all(dev.cautery, &[dev.arm]);
            let mut report = keeper.report_after_panic(&message);
            if let (Err(e), carina_workflow::Ended::Faulted { error, .. }) =
                (stop, &mut report.ended)
            {
                error.push_str(&format!("; stopping also failed: {e}"));
            }
            Ok(report)
        }
    }
}

/// The electrode the tool check looks for: the tool URDF's visual primitives and the colour of
/// the one at the tip. An error names the file when it has no coloured visual at the tip.
pub fn tool_model(tool_urdf: &Path) -> Result<carina_planner::ToolModel> {
    let shapes = carina_kinematics::tool_visual_shapes(tool_urdf)?;
    carina_planner::ToolModel::from_shapes(&shapes).ok_or_else(|| {
        carina_planner::PlannerError::invalid(
            "tool check",
            tool_urdf.display().to_string(),
            "the tool needs a <visual> with a coloured <material> at its tip (the electrode the camera finds)",
        )
        .into()
    })
}
