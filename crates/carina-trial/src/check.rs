//! The preflight of a simulated trial (`carina scene check`): everything [`crate::sim::run`]
//! loads from a scene, loaded and checked the same way, so that a scene that passes cannot fail
//! a trial at load time — the scene itself (syntax, fields, ranges), every URDF the simulated
//! cell reads (parsed within the URDF bounds of `carina-kinematics`), the arm chains and tool
//! transforms built from them (UR DH structure, six limited joints), the home joints against
//! the URDF limits, the arms' collision meshes (found and loaded as the cell loads them; the
//! summary counts each link's primitives and meshes), the gripper's stage joint and the box
//! between its jaws, the electrode the
//! tool check fits, and the perception model file (its structure, interface and metadata, as
//! checked before ONNX Runtime sees it).

use crate::model_path;
use carina_core::scene::ToolCheckMode;
use carina_core::scene::{ArmConfig, Scene};
use carina_kinematics::mesh::{CollisionMeshes, collision_counts, collision_meshes};
use carina_kinematics::{ArmFrames, ArmModel, read_robot};
use carina_perception::onnx::check_model_file;
use carina_sim::cell::{CAUTERY_URDF, GRIPPER_JOINT, GRIPPER_URDF};
use carina_sim::robot::merge_tool;
use std::path::Path;

/// Checks one scene as a trial would load it, with the perception model `model` (else the
/// shipped one, found as [`crate::load_perception`] finds it). `Ok` is the scene's one-line
/// summary; `Err` lists every problem found, one line each, naming the file and the field.
pub fn check_scene(path: &Path, model: Option<&Path>) -> Result<String, Vec<String>> {
    let scene = Scene::load(path).map_err(|e| vec![format!("{e:#}")])?;
    let mut problems = Vec::new();
    let at = |field: &str, msg: String| format!("{}: field `{field}`: {msg}", path.display());

    // Every URDF the simulated cell reads, parsed within the URDF bounds.
    let ur10e = scene.resolve(&scene.robots.ur10e.urdf);
    let ur5 = scene.resolve(&scene.robots.ur5.urdf);
    let mount = scene.resolve(&scene.camera.mount_urdf);
    let tool = scene.resolve(Path::new(CAUTERY_URDF));
    let gripper = scene.resolve(Path::new(GRIPPER_URDF));
    let urdfs = [
        ("robots.ur10e.urdf", &ur10e),
        ("robots.ur5.urdf", &ur5),
        ("camera.mount_urdf", &mount),
        ("<the cautery tool, next to the scene's folder>", &tool),
        ("<the gripper, next to the scene's folder>", &gripper),
    ];
    let mut robots = Vec::new();
    let mut arm_frames: Vec<String> = Vec::new();
    let mut arm_collisions: Vec<String> = Vec::new();
    let search = match carina_sim::robot_mesh::scene_mesh_search(&scene) {
        Ok(s) => Some(s),
        Err(e) => {
            problems.push(e.to_string());
            None
        }
    };
    for (field, file) in urdfs {
        if !file.is_file() {
            problems.push(at(field, format!("file {} does not exist", file.display())));
            robots.push(None);
            continue;
        }
        match read_robot(file) {
            Ok(r) => robots.push(Some(r)),
            Err(e) => {
                problems.push(at(field, e.to_string()));
                robots.push(None);
            }
        }
    }

    // The arms as the cell builds them: chain + tool, the merged robot, home within limits.
    if let [
        Some(ur10e_r),
        Some(ur5_r),
        Some(mount_r),
        Some(tool_r),
        gripper_r,
    ] = &robots[..]
    {
        let arms = [
            (
                "robots.ur10e",
                &scene.robots.ur10e,
                &ur10e,
                ur10e_r,
                &tool,
                tool_r,
                true,
            ),
            (
                "robots.ur5",
                &scene.robots.ur5,
                &ur5,
                ur5_r,
                &mount,
                mount_r,
                false,
            ),
        ];
        for (field, cfg, arm_path, arm_r, tool_path, tool_r, is_ur10e) in arms {
            let frames = match ArmFrames::resolve(arm_r, arm_path) {
                Ok(f) => f,
                Err(e) => {
                    problems.push(at(&format!("{field}.urdf"), e.to_string()));
                    continue;
                }
            };
            if let Err(e) = merge_tool(
                arm_r,
                arm_path,
                &frames.flange_link,
                tool_r,
                tool_path,
                "flange",
            ) {
                problems.push(at(&format!("{field}.urdf"), e.to_string()));
                continue;
            }
            arm_frames.push(format!("{field}: {frames}"));
            for (i, name) in cfg.collision_free_links.iter().enumerate() {
                if !arm_r.links.iter().any(|l| &l.name == name) {
                    problems.push(at(
                        &format!("{field}.collision_free_links[{i}]"),
                        format!("{}: no link named `{name}`", arm_path.display()),
                    ));
                }
            }
            if let Some(search) = &search {
                match collision_meshes(arm_r, arm_path, search, &cfg.collision_free_links) {
                    Ok(m) => arm_collisions.push(format!(
                        "{field}: {}",
                        collision_summary(collision_counts(arm_r), &m, arm_path)
                    )),
                    Err(e) => problems.push(at(&format!("{field}.urdf"), e.to_string())),
                }
            }
            check_arm(
                field,
                cfg,
                arm_path,
                tool_path,
                is_ur10e,
                &at,
                &mut problems,
            );
        }
        // The box between the jaws, which the sim reads to know what the gripper holds.
        if let Some(g) = gripper_r
            && let Err(e) =
                carina_sim::cell::jaws::jaw_hold_in_gripper_base(g, &gripper, "gripper_base")
        {
            problems.push(at(
                "<the gripper, next to the scene's folder>",
                e.to_string(),
            ));
        }
        if let Some(g) = gripper_r
            && !g.joints.iter().any(|j| j.name == GRIPPER_JOINT)
        {
            problems.push(at(
                "<the gripper, next to the scene's folder>",
                format!(
                    "{}: <joint name=\"{GRIPPER_JOINT}\">: the gripper's prismatic stage joint is missing",
                    gripper.display()
                ),
            ));
        }
    }

    // The electrode the tool check looks for (its visuals and their colour).
    if scene.planner.tool_check != ToolCheckMode::Off
        && tool.is_file()
        && let Err(e) = crate::tool_model(&tool)
    {
        problems.push(at(
            "<the cautery tool, next to the scene's folder> (planner.tool_check)",
            e.to_string(),
        ));
    }

    // The perception model, as checked before ONNX Runtime sees it.
    let model = model_path(model);
    if let Err(e) = check_model_file(&model) {
        problems.push(at("<perception model, --model>", e.to_string()));
    }
    // The default segmenter a trial loads.
    let segmenter = crate::shipped(carina_perception::PROMPT_SEGMENTER_MODEL);
    if let Err(e) = carina_perception::onnx::check_segmenter_file(&segmenter) {
        problems.push(at("<box-prompted segmenter>", e.to_string()));
    }

    if problems.is_empty() {
        let mut out = format!("{}  ({})", scene.summary(), path.display());
        for f in &arm_frames {
            out.push_str("\n  frames of ");
            out.push_str(f);
        }
        for c in &arm_collisions {
            out.push_str("\n  collision of ");
            out.push_str(c);
        }
        // The sim's arms are their URDFs; a real arm's own calibration is the UR backend's
        // (`carina hw check`).
        out.push_str(
            "\n  kinematics calibration: nominal (the URDFs' tables; the sim has no other)",
        );
        Ok(out)
    } else {
        Err(problems)
    }
}

/// Each link's collision elements, `shoulder_link 1 mesh, upper_arm_link 3 primitives, …`,
/// and the links left collision-free (with the warning the trial prints).
fn collision_summary(
    counts: Vec<(String, usize, usize)>,
    meshes: &CollisionMeshes,
    path: &Path,
) -> String {
    let plural =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let mut parts = Vec::new();
    for (link, primitives, mesh_count) in counts {
        let mut kinds = Vec::new();
        if primitives > 0 {
            kinds.push(plural(primitives, "primitive", "primitives"));
        }
        if mesh_count > 0 {
            kinds.push(plural(mesh_count, "mesh", "meshes"));
        }
        parts.push(format!("{link} {}", kinds.join(" + ")));
    }
    let mut out = if parts.is_empty() {
        "no collision geometry".to_string()
    } else {
        parts.join(", ")
    };
    for c in &meshes.collision_free {
        out.push_str("; ");
        out.push_str(&c.warning(path));
    }
    out
}

/// The arm's kinematics (UR chain + tool transform) and its home joints against the limits.
fn check_arm(
    field: &str,
    cfg: &ArmConfig,
    arm: &Path,
    tool: &Path,
    is_ur10e: bool,
    at: &dyn Fn(&str, String) -> String,
    problems: &mut Vec<String>,
) {
    let kin = if is_ur10e {
        ArmModel::ur10e_from_urdf(arm, Some(tool))
    } else {
        ArmModel::ur5_from_urdf(arm, Some(tool))
    };
    match kin {
        Err(e) => problems.push(at(&format!("{field}.urdf"), e.to_string())),
        Ok(k) => {
            let limits = k.limits();
            if cfg.home_q_rad.len() != limits.names.len() {
                problems.push(at(
                    &format!("{field}.home_q_rad"),
                    format!(
                        "{} values for the URDF's {} joints",
                        cfg.home_q_rad.len(),
                        limits.names.len()
                    ),
                ));
            } else if let Some((i, name)) = limits.position_violation(&cfg.home_q_rad) {
                problems.push(at(
                    &format!("{field}.home_q_rad[{i}]"),
                    format!("joint `{name}` is outside its URDF limits"),
                ));
            }
        }
    }
}
