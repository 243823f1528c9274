//! Controller digital outputs ([`DigitalOutput`]) and the devices on them: the cautery
//! generator keyed by an output, a two-position gripper actuator on an output, and (no output
//! at all) the manual-prompt gripper.

use crate::robot::UrRobot;
use carina_hal::checks::check_retraction;
use carina_hal::{Cautery, Gripper, HalError, LineSource, Result, StdinLines};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::sync::{Arc, Mutex};

/// Which digital output bank.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputKind {
    /// Standard digital outputs 0–7 (`set_standard_digital_out`).
    Standard,
    /// Configurable digital outputs 0–7 (`set_configurable_digital_out`).
    Configurable,
}

/// One controller digital output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DigitalOutput {
    /// The bank.
    pub kind: OutputKind,
    /// Output number 0–7.
    pub index: u8,
}

impl DigitalOutput {
    /// `standard` or `configurable`.
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            OutputKind::Standard => "standard",
            OutputKind::Configurable => "configurable",
        }
    }

    /// Parses `standard:3`.
    pub fn parse(s: &str) -> Option<Self> {
        let (k, i) = s.split_once(':')?;
        let kind = match k {
            "standard" => OutputKind::Standard,
            "configurable" => OutputKind::Configurable,
            _ => return None,
        };
        let index: u8 = i.parse().ok().filter(|i| *i < 8)?;
        Some(Self { kind, index })
    }

    /// The URScript statement that sets it.
    pub fn urscript_set(&self, on: bool) -> String {
        let v = if on { "True" } else { "False" };
        format!("set_{}_digital_out({}, {v})", self.kind_name(), self.index)
    }

    /// The RTDE input fields (mask, value) that set it.
    pub fn rtde_fields(&self) -> (&'static str, &'static str) {
        match self.kind {
            OutputKind::Standard => ("standard_digital_output_mask", "standard_digital_output"),
            OutputKind::Configurable => (
                "configurable_digital_output_mask",
                "configurable_digital_output",
            ),
        }
    }

    /// Its bit in `actual_digital_output_bits` (standard 0–7, configurable 8–15).
    pub fn bit(&self) -> u32 {
        match self.kind {
            OutputKind::Standard => u32::from(self.index),
            OutputKind::Configurable => 8 + u32::from(self.index),
        }
    }
}

/// The electrocautery generator keyed by a digital output. Its power is set on the
/// generator's panel; only 0 (off) and that power are accepted. The reported power follows
/// the output bit the controller reports, not the last command.
pub struct UrCautery {
    robot: Arc<UrRobot>,
    output: DigitalOutput,
    power_w: f64,
}

impl UrCautery {
    /// A cautery on `output` of `robot`, the generator set to `power_w`.
    pub fn new(robot: Arc<UrRobot>, output: DigitalOutput, power_w: f64) -> Self {
        Self {
            robot,
            output,
            power_w,
        }
    }
}

impl Cautery for UrCautery {
    fn set_power_w(&self, power_w: f64) -> Result<()> {
        if power_w == 0.0 {
            return self
                .robot
                .set_output(self.output, false)
                .map_err(Into::into);
        }
        if !(power_w.is_finite() && (power_w - self.power_w).abs() <= 1e-9 * self.power_w.max(1.0))
        {
            return Err(HalError::OutOfRange(format!(
                "cautery power {power_w} W: the generator is set to {} W on its panel; only 0 or {} W can be commanded",
                self.power_w, self.power_w
            )));
        }
        self.robot.set_output(self.output, true).map_err(Into::into)
    }

    fn power_w(&self) -> Result<f64> {
        Ok(if self.robot.output_is_on(self.output) {
            self.power_w
        } else {
            0.0
        })
    }
}

/// A two-position gripper actuator on a digital output: on = retracted by `stroke_m`.
pub struct DigitalOutputGripper {
    robot: Arc<UrRobot>,
    output: DigitalOutput,
    stroke_m: f64,
    retraction_m: Mutex<f64>,
}

impl DigitalOutputGripper {
    /// A gripper on `output` of `robot`.
    pub fn new(robot: Arc<UrRobot>, output: DigitalOutput, stroke_m: f64) -> Self {
        Self {
            robot,
            output,
            stroke_m,
            retraction_m: Mutex::new(0.0),
        }
    }
}

impl Gripper for DigitalOutputGripper {
    fn retract_m(&self, distance_m: f64) -> Result<()> {
        let mut r = self.retraction_m.lock().unwrap_or_else(|e| e.into_inner());
        let next = check_retraction(*r, distance_m, self.stroke_m)?;
        let tol = 1e-9;
        let on = if next.abs() <= tol {
            false
        } else if (next - self.stroke_m).abs() <= tol {
            true
        } else {
            return Err(HalError::OutOfRange(format!(
                "a two-position gripper retracts 0 or {} m, not {next} m",
                self.stroke_m
            )));
        };
        self.robot
            .set_output(self.output, on)
            .map_err(HalError::from)?;
        *r = if on { self.stroke_m } else { 0.0 };
        Ok(())
    }

    fn retraction_m(&self) -> Result<f64> {
        Ok(*self.retraction_m.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

/// A gripper a person moves: each retraction is asked for on `prompt` and confirmed by a
/// line on `answers` (empty line or `y` = done; anything else or end of input = refused).
pub struct ManualGripper {
    io: Mutex<(Box<dyn LineSource>, Box<dyn Write + Send>)>,
    max_retraction_m: f64,
    retraction_m: Mutex<f64>,
}

impl ManualGripper {
    /// A manual gripper with travel `[0, max_retraction_m]`.
    pub fn new(
        answers: Box<dyn LineSource>,
        prompt: Box<dyn Write + Send>,
        max_retraction_m: f64,
    ) -> Self {
        Self {
            io: Mutex::new((answers, prompt)),
            max_retraction_m,
            retraction_m: Mutex::new(0.0),
        }
    }

    /// On the terminal (stdin/stderr).
    pub fn terminal(max_retraction_m: f64) -> Self {
        Self::new(
            Box::new(StdinLines),
            Box::new(std::io::stderr()),
            max_retraction_m,
        )
    }
}

impl Gripper for ManualGripper {
    fn retract_m(&self, distance_m: f64) -> Result<()> {
        let mut r = self.retraction_m.lock().unwrap_or_else(|e| e.into_inner());
        let next = check_retraction(*r, distance_m, self.max_retraction_m)?;
        let mut io = self.io.lock().unwrap_or_else(|e| e.into_inner());
        let (answers, prompt) = &mut *io;
        let verb = if distance_m >= 0.0 {
            "Pull the tissue back"
        } else {
            "Release the tissue"
        };
        writeln!(
            prompt,
            "[gripper] {verb} by {:.1} mm (to {:.1} mm from the initial grip), then press Enter (or type `no`):",
            distance_m.abs() * 1e3,
            next * 1e3
        )
        .and_then(|()| prompt.flush())
        .map_err(|e| HalError::Backend(format!("gripper prompt: {e}")))?;
        let mut line = String::new();
        let n = answers
            .read_line(&mut line)
            .map_err(|e| HalError::Backend(format!("gripper prompt: {e}")))?;
        let a = line.trim().to_ascii_lowercase();
        if n == 0 || !(a.is_empty() || a == "y" || a == "yes") {
            return Err(HalError::Fault(format!(
                "gripper retraction not confirmed by the operator (answer `{}`)",
                line.trim()
            )));
        }
        *r = next;
        Ok(())
    }

    fn retraction_m(&self) -> Result<f64> {
        Ok(*self.retraction_m.lock().unwrap_or_else(|e| e.into_inner()))
    }
}
