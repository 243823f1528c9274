//! `carina robot fk|ik`: quick kinematics queries on the project's URDFs.

use anyhow::{Context, Result, bail};
use carina_core::UrPose;
use carina_core::pose::pose_distance;
use carina_kinematics::ArmModel;
use clap::{Args, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Which arm.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ArmName {
    /// The UR10e with the electrocautery (tcp = electrode tip).
    Ur10e,
    /// The UR5 with the camera mount (tcp = camera optical frame).
    Ur5,
}

/// Options shared by `fk` and `ik`.
#[derive(Debug, Args)]
pub struct ArmArgs {
    /// The arm.
    #[arg(long, value_enum, default_value = "ur10e")]
    pub arm: ArmName,
    /// Folder with ur10e.urdf, ur5.urdf, cautery_tool.urdf and camera_mount.urdf.
    #[arg(long, default_value = "urdf")]
    pub urdf_dir: PathBuf,
    /// Report the flange (the controller's tool flange: `tool0`, or `wrist_3_link` in this
    /// project's URDFs) instead of the tool point.
    #[arg(long)]
    pub flange: bool,
}

/// Robot subcommands.
#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Forward kinematics: joint angles (rad) → base_from_tcp as [x y z rx ry rz] (m, rotation
    /// vector in rad, the UR controller's convention).
    Fk {
        #[command(flatten)]
        arm: ArmArgs,
        /// Six joint angles (rad).
        #[arg(num_args = 6, required = true, allow_negative_numbers = true)]
        q_rad: Vec<f64>,
    },
    /// Inverse kinematics: base_from_tcp [x y z rx ry rz] → every joint solution within limits,
    /// the one nearest `--near` marked.
    Ik {
        #[command(flatten)]
        arm: ArmArgs,
        /// Target pose: x y z (m) rx ry rz (rotation vector, rad).
        #[arg(num_args = 6, required = true, allow_negative_numbers = true)]
        pose: Vec<f64>,
        /// Current joints (rad) for branch selection; defaults to the zero configuration.
        #[arg(long, num_args = 6, allow_negative_numbers = true)]
        near: Option<Vec<f64>>,
    },
}

fn load(args: &ArmArgs) -> Result<ArmModel> {
    let d = &args.urdf_dir;
    let arm = match (args.arm, args.flange) {
        (ArmName::Ur10e, false) => {
            ArmModel::ur10e_from_urdf(d.join("ur10e.urdf"), Some(&d.join("cautery_tool.urdf")))
        }
        (ArmName::Ur10e, true) => ArmModel::ur10e_from_urdf(d.join("ur10e.urdf"), None),
        (ArmName::Ur5, false) => {
            ArmModel::ur5_from_urdf(d.join("ur5.urdf"), Some(&d.join("camera_mount.urdf")))
        }
        (ArmName::Ur5, true) => ArmModel::ur5_from_urdf(d.join("ur5.urdf"), None),
    };
    let arm = arm.with_context(|| format!("loading the {:?} from {}", args.arm, d.display()))?;
    if let Some(f) = arm.frames() {
        eprintln!("frames: {f}");
    }
    Ok(arm)
}

fn six(v: &[f64], what: &str) -> Result<[f64; 6]> {
    let a: [f64; 6] = v
        .try_into()
        .map_err(|_| anyhow::anyhow!("{what}: expected 6 numbers, got {}", v.len()))?;
    if a.iter().any(|x| !x.is_finite()) {
        bail!("{what}: values must be finite");
    }
    Ok(a)
}

fn fmt6(v: &[f64; 6]) -> String {
    v.iter()
        .map(|x| format!("{x:+.9}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs a robot subcommand.
pub fn run(cmd: &RobotCommand) -> Result<()> {
    match cmd {
        RobotCommand::Fk { arm, q_rad } => {
            let a = load(arm)?;
            let q = six(q_rad, "joint angles")?;
            if let Some((_, name)) = a.limits().position_violation(&q) {
                bail!("joint `{name}` is outside its limits");
            }
            let pose = if arm.flange {
                a.fk_flange(&q)
            } else {
                a.fk(&q)
            };
            println!("{}", fmt6(&UrPose::from_isometry(&pose).0));
            Ok(())
        }
        RobotCommand::Ik { arm, pose, near } => {
            let a = load(arm)?;
            let target = UrPose(six(pose, "pose")?).to_isometry();
            let current = match near {
                Some(v) => six(v, "--near")?,
                None => [0.0; 6],
            };
            let all = if arm.flange {
                a.ik_all_flange(&target)
            } else {
                a.ik_all(&target)
            };
            if all.is_empty() {
                bail!(
                    "pose is unreachable for the {:?} (no solution within the joint limits)",
                    arm.arm
                );
            }
            let best = if arm.flange {
                a.ik_nearest_flange(&target, &current)?
            } else {
                a.ik_nearest(&target, &current)?
            };
            println!("{} solution(s):", all.len());
            for q in &all {
                let back = if arm.flange { a.fk_flange(q) } else { a.fk(q) };
                let (dt, dr) = pose_distance(&back, &target);
                let mark = if q == &best { "*" } else { " " };
                println!("{mark} {}   (fk error {dt:.1e} m, {dr:.1e} rad)", fmt6(q));
            }
            println!("* nearest to {}", fmt6(&current));
            Ok(())
        }
    }
}
