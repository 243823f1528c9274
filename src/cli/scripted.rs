//! `carina scripted <scene>`: the open-loop scripted resection on the simulated cell.

use crate::scripted::plan::{CellModel, plan_cycle, plan_paths};
use crate::scripted::report::{
    CycleRow, RunSummary, distance_to_polyline, write_cycles_csv, write_json,
};
use anyhow::{Context, Result, bail};
use carina_core::io::capture::{CapturePaths, write_capture};
use carina_core::scene::Scene;
use carina_hal::sequence::{Devices, run_scripted_cuts};
use carina_hal::{Gripper, HalError};
use carina_sim::SimBackend;
use carina_sim::cell::ArmId;
use carina_tissue::CutGoal;
use clap::Args;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Gripper retraction after each cut (m).
const RETRACT_PER_CUT_M: f64 = 0.003;

/// Arguments of `carina scripted`.
#[derive(Debug, Args)]
pub struct ScriptedArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Output folder (default `sim_results/<scene name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Number of cuts (default: the scene's `planner.cuts`).
    #[arg(long)]
    pub cuts: Option<u32>,
    /// Write the camera capture taken before every cut (PCD/PLY/PNG/JSON).
    #[arg(long)]
    pub captures: bool,
}

/// Runs the scripted resection and writes `summary.json` and `cycles.csv`.
pub fn run(args: &ScriptedArgs) -> Result<()> {
    let wall = Instant::now();
    let mut scene = Scene::load(&args.scene)?;
    if let Some(c) = args.cuts {
        scene.planner.cuts = c;
        scene.validate()?;
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sim_results").join(&scene.name));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    eprintln!("[1/4] building the simulated cell for {} ...", scene.name);
    let backend = SimBackend::from_scene(&scene)?;

    eprintln!(
        "[2/4] planning {} cuts on the ground-truth trachea surface (+{:.1} mm) ...",
        scene.planner.cuts,
        scene.planner.offset_m * 1e3
    );
    let calib = backend.calibration();
    let (arm, world_from_trachea) = backend.with_cell(|c| {
        (
            c.kinematics(ArmId::Ur10e).clone(),
            c.tissue().world_from_trachea(),
        )
    });
    let surface = |x: f64, y: f64| backend.with_cell(|c| c.tissue().trachea_surface_z(x, y));
    let paths = plan_paths(&scene, &surface)?;
    let cell = CellModel {
        arm: &arm,
        world_from_base: calib.world_from_ur10e_base,
        world_from_trachea,
        home_q_rad: scene.robots.ur10e.home_q_rad,
    };
    let plans = paths
        .iter()
        .map(|p| {
            plan_cycle(
                &cell,
                p,
                scene.planner.pitch_rad,
                scene.cautery.speed_m_per_s,
                scene.cautery.power_w,
            )
        })
        .collect::<Result<Vec<_>>>()?;

    eprintln!("[3/4] executing on the simulated cell ...");
    backend.with_cell(|c| c.record_tip_track(true));
    let dev = Devices {
        arm: &backend.ur10e,
        cautery: &backend.cautery,
        camera: &backend.camera,
        clock: &backend.clock,
    };
    let goal = CutGoal {
        offset_m: scene.planner.offset_m,
    };
    let mut rows: Vec<CycleRow> = Vec::new();
    let result = run_scripted_cuts(dev, &plans, Duration::from_secs(5), |i, report| {
        let path_world: Vec<_> = paths[i]
            .points_in_trachea
            .iter()
            .map(|p| world_from_trachea * p)
            .collect();
        let (err_m, removed) = backend.with_cell(|c| {
            let t_end = c.time_s();
            let t_off = t_end - plans[i].retract.duration_s();
            let t_on = t_off - report.energized_s;
            // The motion poll adds up to 10 ms between the cut's end and the retract's start;
            // trim the window so the first millimetres of the retract are not counted.
            let t_off = t_off - 0.02;
            let err = c
                .tip_track()
                .iter()
                .filter(|(t, _)| *t >= t_on && *t <= t_off)
                .map(|(_, p)| distance_to_polyline(p, &path_world))
                .fold(0.0, f64::max);
            c.record_tip_track(true);
            (err, c.tissue().summary(&goal).tumor_volume_removed_pct)
        });
        backend.gripper.retract_m(RETRACT_PER_CUT_M)?;
        if args.captures {
            write_capture(
                &CapturePaths::new(&out, format!("cycle_{i}")),
                &report.frame,
                None,
            )
            .map_err(|e| HalError::Backend(e.to_string()))?;
        }
        eprintln!(
            "      cut {}/{}: x = {:+.1} mm, energized {:.1} s, max path error {:.3} mm, tumor removed {:.1} %",
            i + 1,
            plans.len(),
            paths[i].x_m * 1e3,
            report.energized_s,
            err_m * 1e3,
            removed
        );
        rows.push(CycleRow {
            cycle: i,
            x_mm: paths[i].x_m * 1e3,
            energized_s: report.energized_s,
            max_path_error_mm: err_m * 1e3,
            valid_depth_px: report.frame.valid_depth_count(),
            tumor_volume_removed_pct: removed,
        });
        Ok(())
    });

    eprintln!("[4/4] measuring the outcome ...");
    let (outcome, sim_time_s, events) = backend.with_cell(|c| {
        (
            c.tissue().summary(&goal),
            c.time_s(),
            c.events()
                .iter()
                .map(|e| format!("{e:?}"))
                .collect::<Vec<_>>(),
        )
    });
    let wall_time_s = wall.elapsed().as_secs_f64();
    let summary = RunSummary {
        scene: scene.name.clone(),
        scene_file: args.scene.display().to_string(),
        seed: scene.seed,
        planning: "ground_truth_surface (open loop: no perception or surface fit yet)",
        completed: result.is_ok(),
        error: result.as_ref().err().map(|e| e.to_string()),
        cuts_planned: plans.len(),
        cuts: rows.len(),
        sim_time_s,
        wall_time_s,
        real_time_factor: sim_time_s / wall_time_s.max(1e-9),
        max_path_error_mm: rows.iter().map(|r| r.max_path_error_mm).fold(0.0, f64::max),
        outcome,
        events,
    };
    write_json(&out.join("summary.json"), &summary)?;
    write_cycles_csv(&out.join("cycles.csv"), &rows)?;
    if let Err(e) = result {
        bail!(
            "the run stopped after {} of {} cuts: {e} (partial results in {})",
            rows.len(),
            plans.len(),
            out.display()
        );
    }
    let o = &summary.outcome;
    println!(
        "{}: {} cuts, tumor removed {:.1} %, healthy removed {:.1} mm³, perforated {}, lumen reopened {:.1} %, cut-surface RMSE {} mm, max path error {:.3} mm, {:.0} s simulated in {:.1} s",
        scene.name,
        rows.len(),
        o.tumor_volume_removed_pct,
        o.healthy_volume_removed_mm3,
        o.perforated,
        o.lumen_reopening_pct,
        o.cut_surface_rmse_mm
            .map_or("n/a".to_string(), |v| format!("{v:.2}")),
        summary.max_path_error_mm,
        sim_time_s,
        wall_time_s
    );
    println!("results in {}", out.display());
    Ok(())
}
