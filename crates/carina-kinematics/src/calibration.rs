//! A UR arm's own kinematics calibration, and the calibrated [`SerialChain`] it gives.
//!
//! Every UR arm leaves the factory with a calibration: small corrections of its DH table that
//! its controller uses for every pose it reports or commands. A host that plans with the
//! nominal table places the tip where the controller does not (millimetres, more than the
//! cut's clearance). Two sources carry it:
//!
//! * **the controller**: the primary/secondary client interface's robot-state message has a
//!   kinematics-info sub-package with the calibrated DH table (`θ`, `a`, `d`, `α` per joint,
//!   the nominal values plus the corrections) and a checksum per joint ([`DhTable`]);
//! * **a calibration YAML** in the format of UR's ROS description (`kinematics_parameters_file`,
//!   written by `ur_calibration`): the six joint origins (`x y z roll pitch yaw`) and a `hash`.
//!
//! Both become one [`ArmCalibration`]: the calibrated origin of each of the six joints in the
//! frame of the joint before it (after its motion; joint 1 in the controller's base) and a
//! fixed `tail` after joint 6. [`ArmCalibration::apply`] puts them into a chain.
//!
//! With the DH table, `base_from_flange(q) = Π Rz(θᵢ + qᵢ)·Tz(dᵢ)·Tx(aᵢ)·Rx(αᵢ)`; since
//! `Rz(θ + q)·Tz(d) = Rz(θ)·Tz(d)·Rz(q)`, joint `i`'s origin is
//! `Tx(aᵢ₋₁)·Rx(αᵢ₋₁)·Rz(θᵢ)·Tz(dᵢ)` (joint 1: `Rz(θ₁)·Tz(d₁)`) and the tail `Tx(a₆)·Rx(α₆)`.
//! The nominal table gives exactly the joint origins [`crate::UrIk::from_chain`] reads.

use crate::chain::{ChainElement, JointKind, SerialChain};
use crate::ur_ik::UrDh;
use crate::{KinematicsError, Result};
use carina_core::Pose;
use carina_core::pose::pose_from_xyz_rpy;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;
use std::fmt;
use std::path::{Path, PathBuf};

/// How far (m) a calibration may move the flange from the nominal arm's, over
/// [`CHECK_CONFIGURATIONS`]. Factory calibrations correct machining and assembly tolerances
/// (a few millimetres at the flange); a table that moves it by centimetres is for another arm
/// model, or not a calibration.
pub const MAX_CALIBRATION_SHIFT_M: f64 = 0.02;

/// Joint configurations (rad) at which a calibration's flange is compared with the nominal one.
pub const CHECK_CONFIGURATIONS: [[f64; 6]; 4] = [
    [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0],
    [0.3, -1.2, 1.1, -0.5, 1.4, 0.2],
    [-2.5, -0.7, -2.0, 3.0, -1.3, -0.6],
    [1.0, -2.4, 0.4, 1.2, 0.8, 2.9],
];

/// A full DH table (standard DH, the controller's): `θ` offsets, `a`, `d`, `α` per joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DhTable {
    /// Joint angle offsets θ (rad).
    pub theta_rad: [f64; 6],
    /// Link lengths a (m).
    pub a_m: [f64; 6],
    /// Link offsets d (m).
    pub d_m: [f64; 6],
    /// Link twists α (rad).
    pub alpha_rad: [f64; 6],
}

impl DhTable {
    /// All zeros: no corrections.
    pub const ZERO: DhTable = DhTable {
        theta_rad: [0.0; 6],
        a_m: [0.0; 6],
        d_m: [0.0; 6],
        alpha_rad: [0.0; 6],
    };

    /// The nominal table of a UR arm (θ = 0).
    pub fn nominal(dh: &UrDh) -> Self {
        Self {
            theta_rad: [0.0; 6],
            a_m: [0.0, dh.a2, dh.a3, 0.0, 0.0, 0.0],
            d_m: [dh.d1, 0.0, 0.0, dh.d4, dh.d5, dh.d6],
            alpha_rad: [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0],
        }
    }

    /// `dh0_from_dh6` by the DH product.
    pub fn fk(&self, q: &[f64; 6]) -> Pose {
        (0..6).fold(Pose::identity(), |t, i| {
            t * rz(self.theta_rad[i] + q[i])
                * tz(self.d_m[i])
                * tx_rx(self.a_m[i], self.alpha_rad[i])
        })
    }

    /// This table with each parameter moved by `delta`'s (the corrections).
    pub fn plus(&self, delta: &DhTable) -> Self {
        let add = |a: [f64; 6], b: [f64; 6]| std::array::from_fn(|i| a[i] + b[i]);
        Self {
            theta_rad: add(self.theta_rad, delta.theta_rad),
            a_m: add(self.a_m, delta.a_m),
            d_m: add(self.d_m, delta.d_m),
            alpha_rad: add(self.alpha_rad, delta.alpha_rad),
        }
    }

    fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.theta_rad
            .iter()
            .chain(&self.a_m)
            .chain(&self.d_m)
            .chain(&self.alpha_rad)
            .copied()
    }
}

fn rz(a: f64) -> Pose {
    Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
    )
}

fn tz(d: f64) -> Pose {
    Pose::translation(0.0, 0.0, d)
}

fn tx_rx(a: f64, alpha: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(a, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
    )
}

/// Where a calibration came from.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibrationSource {
    /// Read from a controller's kinematics-info message.
    Controller {
        /// The per-joint checksums the controller sent.
        checksum: [u32; 6],
    },
    /// Read from a ROS-description calibration YAML.
    Yaml {
        /// The file.
        path: PathBuf,
        /// Its `hash` entry, when it has one.
        hash: Option<String>,
    },
}

impl fmt::Display for CalibrationSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CalibrationSource::Controller { checksum } => {
                let hex: Vec<String> = checksum.iter().map(|c| format!("{c:08x}")).collect();
                write!(f, "controller (checksum {})", hex.join(" "))
            }
            CalibrationSource::Yaml { path, hash } => write!(
                f,
                "{} (hash {})",
                path.display(),
                hash.as_deref().unwrap_or("none")
            ),
        }
    }
}

/// One arm's calibrated joint origins (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmCalibration {
    /// Joint `i`'s origin in the frame of joint `i − 1` after its motion (joint 1: in the
    /// controller's base frame).
    pub joint_origins: [Pose; 6],
    /// Fixed transform after joint 6's motion, before the description's own flange frames.
    pub tail: Pose,
    /// Where it came from.
    pub source: CalibrationSource,
}

/// The six joints of a calibration YAML, in chain order.
pub const YAML_JOINTS: [&str; 6] = [
    "shoulder",
    "upper_arm",
    "forearm",
    "wrist_1",
    "wrist_2",
    "wrist_3",
];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct YamlOrigin {
    x: f64,
    y: f64,
    z: f64,
    roll: f64,
    pitch: f64,
    yaw: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct YamlKinematics {
    shoulder: YamlOrigin,
    upper_arm: YamlOrigin,
    forearm: YamlOrigin,
    wrist_1: YamlOrigin,
    wrist_2: YamlOrigin,
    wrist_3: YamlOrigin,
    hash: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct YamlFile {
    kinematics: YamlKinematics,
}

impl ArmCalibration {
    /// From a controller's calibrated DH table. `base_from_dh0` is where DH frame 0 sits in
    /// the chain's base ([`crate::UrIk::base_from_dh0`]; identity when the base is the
    /// controller's).
    pub fn from_dh(table: &DhTable, base_from_dh0: Pose, checksum: [u32; 6]) -> Result<Self> {
        if let Some(v) = table.values().find(|v| !v.is_finite()) {
            return Err(calibration_error(
                "controller",
                format!("the DH table has a non-finite value ({v})"),
            ));
        }
        let t = table;
        let joint_origins = std::array::from_fn(|i| {
            let before = if i == 0 {
                base_from_dh0
            } else {
                tx_rx(t.a_m[i - 1], t.alpha_rad[i - 1])
            };
            before * rz(t.theta_rad[i]) * tz(t.d_m[i])
        });
        Ok(Self {
            joint_origins,
            tail: tx_rx(t.a_m[5], t.alpha_rad[5]),
            source: CalibrationSource::Controller { checksum },
        })
    }

    /// From a calibration YAML in the format of UR's ROS description (`kinematics:` with
    /// `shoulder`, `upper_arm`, `forearm`, `wrist_1`, `wrist_2`, `wrist_3`, each
    /// `x y z roll pitch yaw`, and an optional `hash`). Unknown or missing fields are errors
    /// naming the file and the field.
    pub fn from_yaml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            calibration_error(&path.display().to_string(), format!("cannot read: {e}"))
        })?;
        Self::from_yaml_str(&text, path)
    }

    /// [`ArmCalibration::from_yaml_file`] on text already read (`path` names it in errors).
    pub fn from_yaml_str(text: &str, path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let file: YamlFile = serde_yaml_ng::from_str(text)
            .map_err(|e| calibration_error(&name, format!("not a UR calibration YAML: {e}")))?;
        let k = file.kinematics;
        let origins = [
            &k.shoulder,
            &k.upper_arm,
            &k.forearm,
            &k.wrist_1,
            &k.wrist_2,
            &k.wrist_3,
        ];
        let mut joint_origins = [Pose::identity(); 6];
        for ((dst, o), joint) in joint_origins.iter_mut().zip(origins).zip(YAML_JOINTS) {
            let v = [o.x, o.y, o.z, o.roll, o.pitch, o.yaw];
            if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                return Err(calibration_error(
                    &name,
                    format!("kinematics.{joint}: non-finite value {bad}"),
                ));
            }
            *dst = pose_from_xyz_rpy([o.x, o.y, o.z], [o.roll, o.pitch, o.yaw]);
        }
        Ok(Self {
            joint_origins,
            tail: Pose::identity(),
            source: CalibrationSource::Yaml {
                path: path.to_path_buf(),
                hash: k.hash,
            },
        })
    }

    /// `nominal` with this calibration's joint origins: each moving joint's origin is set so
    /// that the fixed elements before it and its own origin compose to the calibrated one, and
    /// the tail goes before the first fixed element after joint 6 (or is appended, as a fixed
    /// element ending at the same tip link). Refused when the chain does not have 6 moving
    /// joints or the calibration moves the flange by more than [`MAX_CALIBRATION_SHIFT_M`].
    pub fn apply(&self, nominal: &SerialChain) -> Result<SerialChain> {
        let src = self.source.to_string();
        let mut chain = nominal.clone();
        let mut prefix = Pose::identity();
        let mut k = 0;
        let mut tail_done = self.tail == Pose::identity();
        for e in &mut chain.elements {
            if e.kind == JointKind::Fixed {
                if k == 6 && !tail_done {
                    e.parent_from_joint = self.tail * e.parent_from_joint;
                    tail_done = true;
                }
                prefix *= e.parent_from_joint;
                continue;
            }
            if k == 6 {
                return Err(calibration_error(
                    &src,
                    format!("{} has more than 6 moving joints", nominal.source),
                ));
            }
            e.parent_from_joint = prefix.inverse() * self.joint_origins[k];
            prefix = Pose::identity();
            k += 1;
        }
        if k != 6 {
            return Err(calibration_error(
                &src,
                format!("{} has {k} moving joints, a UR arm 6", nominal.source),
            ));
        }
        if !tail_done {
            chain.elements.push(ChainElement {
                joint_name: "calibration_tail".into(),
                child_link: chain.tip_link.clone(),
                parent_from_joint: self.tail,
                kind: JointKind::Fixed,
                axis: Vector3::z_axis(),
                limit: None,
            });
        }
        let shift = flange_shift_m(nominal, &chain);
        if shift > MAX_CALIBRATION_SHIFT_M {
            return Err(calibration_error(
                &src,
                format!(
                    "it moves the flange of {} by {:.1} mm from the nominal arm (at most {:.0} mm \
                     for a calibration): is it for this arm model?",
                    nominal.source,
                    shift * 1e3,
                    MAX_CALIBRATION_SHIFT_M * 1e3
                ),
            ));
        }
        chain.source = format!("{} calibrated by {src}", nominal.source);
        Ok(chain)
    }
}

/// The largest flange displacement (m) between two chains over [`CHECK_CONFIGURATIONS`].
pub fn flange_shift_m(a: &SerialChain, b: &SerialChain) -> f64 {
    CHECK_CONFIGURATIONS
        .iter()
        .map(|q| (a.fk(q).translation.vector - b.fk(q).translation.vector).norm())
        .fold(0.0, f64::max)
}

fn calibration_error(source: &str, message: String) -> KinematicsError {
    KinematicsError::Calibration {
        source_name: source.to_owned(),
        message,
    }
}
