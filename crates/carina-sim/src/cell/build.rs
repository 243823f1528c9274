//! Building the cell from a scene: arms, tool, camera mount, gripper, plate, tissue.

use super::hooks::{PairFilter, adjacent_links};
use super::motion::ArmMotion;
use super::world::{
    G_ELECTRODE, G_GRIPPER, G_TOOL, G_UR5, G_UR10E, groups_of, insert_plate, plate_top_z,
    tissue_collider, tissue_field,
};
use super::{ArmId, Owner, SimArmState, SimCell, SimOptions};
use crate::robot::{PhysRobot, RobotSpec, TOOL_PREFIX, merge_tool, read_urdf};
use crate::robot_mesh::{load_meshes, scene_mesh_search};
use crate::{Result, SimError};
use carina_core::kerf::FootprintSpeed;
use carina_core::scene::Scene;
use carina_core::{Pose, pose::pose_from_xyz_rpy};
use carina_kinematics::ArmModel;
use carina_kinematics::mesh::{CollisionMeshes, MeshSearch};
use carina_tissue::TissueModel;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;
use std::collections::HashMap;
use std::path::Path;

/// The electrode link of the cautery tool URDF (it is meant to touch tissue).
pub const ELECTRODE_LINK: &str = "tip_bend";
/// The gripper's stage joint.
pub const GRIPPER_JOINT: &str = "gripper_stage_joint";
/// The gripper URDF, relative to the scene folder.
pub const GRIPPER_URDF: &str = "../urdf/gripper.urdf";
/// The cautery tool URDF, relative to the scene folder.
pub const CAUTERY_URDF: &str = "../urdf/cautery_tool.urdf";
/// `grip_point` in the gripper's base frame at stage position 0 (from `gripper.urdf`).
pub const GRIP_POINT_IN_GRIPPER_BASE: [f64; 3] = [-0.03, 0.0, -0.005];

/// A loaded arm before insertion: URDF robot (arm + tool merged), kinematics, base, and the
/// collision meshes of both (tool links prefixed).
struct ArmParts {
    robot: urdf_rs::Robot,
    kin: ArmModel,
    meshes: CollisionMeshes,
}

fn arm_parts(
    scene: &Scene,
    field: &str,
    arm_urdf: &Path,
    tool_urdf: &Path,
    ur10e: bool,
    search: &MeshSearch,
    collision_free_links: &[String],
) -> Result<ArmParts> {
    let arm = read_urdf(arm_urdf)?;
    let tool = read_urdf(tool_urdf)?;
    for (i, name) in collision_free_links.iter().enumerate() {
        if !arm.links.iter().any(|l| &l.name == name) {
            return Err(SimError::Scene {
                path: scene.source.clone(),
                field: format!("{field}.collision_free_links[{i}]"),
                message: format!("{}: no link named `{name}`", arm_urdf.display()),
            });
        }
    }
    let mut meshes = load_meshes(&arm, arm_urdf, search, collision_free_links, "")?;
    let tool_meshes = load_meshes(&tool, tool_urdf, search, &[], TOOL_PREFIX)?;
    meshes.meshes.extend(tool_meshes.meshes);
    let kin = if ur10e {
        ArmModel::ur10e_from_urdf(arm_urdf, Some(tool_urdf))?
    } else {
        ArmModel::ur5_from_urdf(arm_urdf, Some(tool_urdf))?
    };
    let robot = merge_tool(
        &arm,
        arm_urdf,
        kin.flange_link(),
        &tool,
        tool_urdf,
        "flange",
    )?;
    Ok(ArmParts { robot, kin, meshes })
}

/// Where the gripper stands: its grip point on the tumor's +x flank, half-way up the tumor,
/// the stage retracting along the trachea's +x.
pub fn default_gripper_base(scene: &Scene) -> Pose {
    let t = &scene.tissue;
    let root = carina_tissue::Geometry::of(t).tumor_root();
    let grip_in_trachea = [
        t.tumor.diameter_m / 2.0 + 0.001,
        root.y,
        root.z + t.tumor.height_m / 2.0,
    ];
    let base_in_trachea = [
        grip_in_trachea[0] - GRIP_POINT_IN_GRIPPER_BASE[0],
        grip_in_trachea[1] - GRIP_POINT_IN_GRIPPER_BASE[1],
        grip_in_trachea[2] - GRIP_POINT_IN_GRIPPER_BASE[2],
    ];
    t.pose.to_pose() * pose_from_xyz_rpy(base_in_trachea, [0.0; 3])
}

impl SimCell {
    /// Builds the cell of `scene` with default options.
    pub fn from_scene(scene: &Scene) -> Result<SimCell> {
        Self::with_options(scene, SimOptions::default())
    }

    /// Builds the cell of `scene`.
    pub fn with_options(scene: &Scene, options: SimOptions) -> Result<SimCell> {
        let mut world = PhysicsWorld {
            gravity: Vector::new(0.0, 0.0, -9.81),
            ..PhysicsWorld::default()
        };
        world.integration_parameters.dt = scene.sim.dt_s as Real;
        world.integration_parameters.num_solver_iterations = scene.sim.substeps as usize;
        // Speculative contacts within 5 mm (rapier's default is 20 mm for metre-sized scenes).
        world.integration_parameters.normalized_prediction_distance = 0.005;

        let mut owners: HashMap<ColliderHandle, Owner> = HashMap::new();
        let mut filter = PairFilter::default();
        let mut tissue = TissueModel::from_scene(scene)?;
        let plate_top_z_m = plate_top_z(&tissue);
        let plate = insert_plate(&mut world, plate_top_z_m);
        owners.insert(plate, Owner::Plate);

        let ur10e_urdf = scene.resolve(&scene.robots.ur10e.urdf);
        let ur5_urdf = scene.resolve(&scene.robots.ur5.urdf);
        let tool_urdf = scene.resolve(Path::new(CAUTERY_URDF));
        let mount_urdf = scene.resolve(&scene.camera.mount_urdf);
        let tool_shapes = carina_kinematics::tool_visual_shapes(&tool_urdf)?;
        let search = scene_mesh_search(scene)?;
        let mut load_warnings = Vec::new();
        let mut arms = Vec::new();
        for (id, cfg, urdf, tool) in [
            (ArmId::Ur10e, &scene.robots.ur10e, &ur10e_urdf, &tool_urdf),
            (ArmId::Ur5, &scene.robots.ur5, &ur5_urdf, &mount_urdf),
        ] {
            let parts = arm_parts(
                scene,
                &format!("robots.{}", id.name()),
                urdf,
                tool,
                id == ArmId::Ur10e,
                &search,
                &cfg.collision_free_links,
            )?;
            for c in &parts.meshes.collision_free {
                let w = c.warning(urdf);
                eprintln!("{w}");
                load_warnings.push(w);
            }
            let limits = parts.kin.limits().clone();
            if let Some((i, name)) = limits.position_violation(&cfg.home_q_rad) {
                return Err(SimError::Scene {
                    path: scene.source.clone(),
                    field: format!("robots.{}.home_q_rad[{i}]", id.name()),
                    message: format!("joint `{name}` is outside its URDF limits"),
                });
            }
            let world_from_base = cfg.base.to_pose();
            let phys = PhysRobot::insert(
                &mut world,
                &RobotSpec {
                    robot: &parts.robot,
                    path: urdf,
                    world_from_root: world_from_base * parts.kin.base_from_root(),
                    joint_names: &limits.names,
                    q0: &cfg.home_q_rad,
                    max_effort: &limits.max_effort_nm,
                    gains: options.gains,
                    meshes: &parts.meshes,
                },
            )?;
            register_robot(
                &mut world,
                &mut owners,
                &mut filter,
                &phys,
                &parts.robot,
                |link| {
                    let owner = match id {
                        ArmId::Ur10e => Owner::Ur10e(link.to_string()),
                        ArmId::Ur5 => Owner::Ur5(link.to_string()),
                    };
                    let group = match id {
                        ArmId::Ur5 => G_UR5,
                        ArmId::Ur10e if link == format!("{TOOL_PREFIX}{ELECTRODE_LINK}") => {
                            G_ELECTRODE
                        }
                        ArmId::Ur10e if link.starts_with(TOOL_PREFIX) => G_TOOL,
                        ArmId::Ur10e => G_UR10E,
                    };
                    (owner, group)
                },
            );
            let q = cfg.home_q_rad.to_vec();
            arms.push(SimArmState {
                id,
                kin: parts.kin,
                limits,
                world_from_base,
                phys,
                motion: ArmMotion::new(q.clone()),
                q: q.clone(),
                qd: vec![0.0; 6],
            });
        }

        // The gripper on its stage.
        let gripper_urdf = scene.resolve(Path::new(GRIPPER_URDF));
        let gripper_robot = read_urdf(&gripper_urdf)?;
        let Some(stage) = gripper_robot
            .joints
            .iter()
            .find(|j| j.name == GRIPPER_JOINT)
        else {
            return Err(SimError::Urdf {
                path: gripper_urdf,
                element: format!("<joint name=\"{GRIPPER_JOINT}\">"),
                message: "the gripper's prismatic stage joint is missing".into(),
            });
        };
        let gripper_travel_m = stage.limit.upper;
        let jaw_hold_in_gripper_base =
            super::jaws::jaw_hold_in_gripper_base(&gripper_robot, &gripper_urdf, "gripper_base")?;
        let gripper_effort = stage.limit.effort.max(1.0);
        let world_from_gripper_base = default_gripper_base(scene);
        let gripper_meshes = load_meshes(&gripper_robot, &gripper_urdf, &search, &[], "")?;
        let gripper = PhysRobot::insert(
            &mut world,
            &RobotSpec {
                robot: &gripper_robot,
                path: &gripper_urdf,
                world_from_root: world_from_gripper_base,
                joint_names: &[GRIPPER_JOINT.to_string()],
                q0: &[0.0],
                max_effort: &[gripper_effort],
                gains: options.gains,
                meshes: &gripper_meshes,
            },
        )?;
        register_robot(
            &mut world,
            &mut owners,
            &mut filter,
            &gripper,
            &gripper_robot,
            |link| (Owner::Gripper(link.to_string()), G_GRIPPER),
        );

        // The tissue.
        let world_from_trachea = tissue.world_from_trachea();
        let tissue_handle = world.insert_collider(
            tissue_collider(&world_from_trachea, tissue_field(&mut tissue)),
            None,
        );
        owners.insert(tissue_handle, Owner::Tissue);

        // The URDF loader inserts joints without waking the bodies up.
        world.wake_up_all(true);
        let seed = scene.seed;
        let mut cell = SimCell {
            world,
            filter,
            owners,
            dt_s: scene.sim.dt_s,
            joint_model: scene.sim.joints,
            step: 0,
            arms,
            gripper,
            gripper_travel_m,
            gripper_q_m: 0.0,
            world_from_gripper_base,
            jaw_hold_in_gripper_base,
            tool_shapes,
            tissue,
            plate_top_z_m,
            scene: scene.clone(),
            captures: 0,
            tissue_handle,
            tissue_dirty_since: None,
            cautery_cfg: scene.cautery,
            power_w: 0.0,
            errors: scene.errors,
            options,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_CA21_A000_0001),
            events: Vec::new(),
            last_tip_world: None,
            last_energized_tip_in_trachea: None,
            slow_energized_s: 0.0,
            footprint: FootprintSpeed::for_cautery(&scene.cautery),
            tip_track: None,
            samples: None,
            lateral_load_n: 0.0,
            load_warnings,
        };
        cell.read_initial_state()?;
        cell.last_tip_world = Some(cell.tip_world().translation.vector.into());
        // Contacts present at the start pose fault the arms on the first step (running the
        // collision pipeline alone here would consume the body-change list the island
        // manager needs, and the arms would never be simulated).
        Ok(cell)
    }
}

/// Sets collision groups and active hooks on a robot's colliders, records their owners and
/// excludes adjacent-link pairs.
fn register_robot(
    world: &mut PhysicsWorld,
    owners: &mut HashMap<ColliderHandle, Owner>,
    filter: &mut PairFilter,
    phys: &PhysRobot,
    robot: &urdf_rs::Robot,
    classify: impl Fn(&str) -> (Owner, Group),
) {
    for c in phys.colliders() {
        let (owner, group) = classify(&c.link);
        if let Some(col) = world.colliders.get_mut(c.handle) {
            col.set_collision_groups(groups_of(group));
            col.set_active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS);
        }
        owners.insert(c.handle, owner);
    }
    let adjacent = adjacent_links(robot);
    let cs = phys.colliders();
    for (i, a) in cs.iter().enumerate() {
        for b in &cs[i + 1..] {
            let pair = if a.link < b.link {
                (a.link.clone(), b.link.clone())
            } else {
                (b.link.clone(), a.link.clone())
            };
            if a.link == b.link || adjacent.contains(&pair) {
                filter.exclude(a.handle, b.handle);
            }
        }
    }
}
