//! `carina bench camera`: the renderer's speed on a scene at the camera's resolutions, each
//! shader timed in turn within every round (so a machine whose speed drifts slows every shader
//! alike), with the per-pixel reference shader as the baseline of the same run.

use crate::render::{RenderOptions, render_per_pixel, render_staged};
use crate::simd::Simd;
use crate::{Result, SyntheticCamera, scene_world};
use carina_core::scene::{CameraResolution, Scene};
use std::time::Instant;

/// What to time.
#[derive(Debug, Clone)]
pub struct CameraBenchSpec {
    /// The scene imaged from its UR5 home pose.
    pub scene: Scene,
    /// Resolutions, each timed on its own.
    pub resolutions: Vec<CameraResolution>,
    /// Render threads.
    pub threads: usize,
    /// Rounds: every shader renders once per round.
    pub rounds: usize,
}

/// One shader at one resolution.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ShaderTiming {
    /// `reference` (per pixel) or the staged shader's instruction set (`baseline`, `avx2`,
    /// `avx512`).
    pub shader: String,
    /// Fastest round (ms).
    pub min_ms: f64,
    /// Median round (ms).
    pub median_ms: f64,
    /// Frames per second of the median round.
    pub median_fps: f64,
    /// The reference's median over this shader's median (same run).
    pub speedup_vs_reference: f64,
}

/// The shaders at one resolution.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ResolutionTimings {
    /// `width×height`.
    pub resolution: String,
    /// Pixels per frame.
    pub pixels: u64,
    /// Each shader, the reference first.
    pub shaders: Vec<ShaderTiming>,
}

/// The whole run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CameraBenchReport {
    /// Render threads.
    pub threads: usize,
    /// Rounds per shader.
    pub rounds: usize,
    /// The instruction set [`crate::render`] picks on this CPU.
    pub detected: &'static str,
    /// Per resolution.
    pub resolutions: Vec<ResolutionTimings>,
}

#[derive(Clone, Copy)]
enum Shader {
    Reference,
    Staged(Simd),
}

/// Runs the benchmark; `progress` is told each finished round.
pub fn run(spec: &CameraBenchSpec, mut progress: impl FnMut(&str)) -> Result<CameraBenchReport> {
    let world = scene_world(&spec.scene)?;
    let opts = RenderOptions {
        threads: spec.threads.max(1),
        seed: 1,
    };
    let mut shaders = vec![Shader::Reference];
    shaders.extend(
        Simd::ALL
            .into_iter()
            .filter(|s| s.is_available())
            .map(Shader::Staged),
    );
    let mut out = Vec::new();
    for &res in &spec.resolutions {
        let mut scene = spec.scene.clone();
        scene.camera.resolution = res;
        let cam = SyntheticCamera::from_scene(&scene, None)?;
        let k = cam.view.intrinsics;
        let mut ms = vec![Vec::new(); shaders.len()];
        for round in 0..spec.rounds.max(1) {
            // Rotate the order so that no shader always runs first (or after the slowest).
            for i in 0..shaders.len() {
                let s = (i + round) % shaders.len();
                let t0 = Instant::now();
                let frame = match shaders[s] {
                    Shader::Reference => render_per_pixel(&world, &cam.view, &cam.sensor, &opts)?,
                    Shader::Staged(simd) => {
                        render_staged(&world, &cam.view, &cam.sensor, &opts, simd)?
                    }
                };
                ms[s].push(t0.elapsed().as_secs_f64() * 1e3);
                std::hint::black_box(frame);
            }
            progress(&format!(
                "{}×{}: round {}/{}",
                k.width_px,
                k.height_px,
                round + 1,
                spec.rounds.max(1)
            ));
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let mut rows: Vec<(String, f64, f64)> = shaders
            .iter()
            .zip(ms.iter_mut())
            .map(|(s, v)| {
                let name = match s {
                    Shader::Reference => "reference".to_string(),
                    Shader::Staged(simd) => simd.name().to_string(),
                };
                let med = median(v);
                (name, v[0], med)
            })
            .collect();
        let reference = rows[0].2;
        out.push(ResolutionTimings {
            resolution: format!("{}x{}", k.width_px, k.height_px),
            pixels: k.pixel_count() as u64,
            shaders: rows
                .drain(..)
                .map(|(shader, min_ms, median_ms)| ShaderTiming {
                    shader,
                    min_ms,
                    median_ms,
                    median_fps: 1e3 / median_ms,
                    speedup_vs_reference: reference / median_ms,
                })
                .collect(),
        });
    }
    Ok(CameraBenchReport {
        threads: opts.threads,
        rounds: spec.rounds.max(1),
        detected: Simd::detect().name(),
        resolutions: out,
    })
}

impl CameraBenchReport {
    /// The report as a plain-text table.
    pub fn table(&self) -> String {
        let mut s = format!(
            "camera, {} threads, {} rounds (render picks {})\n",
            self.threads, self.rounds, self.detected
        );
        for r in &self.resolutions {
            s += &format!("{}:\n", r.resolution);
            for t in &r.shaders {
                s += &format!(
                    "  {:10} median {:8.1} ms ({:5.1} fps)  min {:8.1} ms  {:4.2}× the reference\n",
                    t.shader, t.median_ms, t.median_fps, t.min_ms, t.speedup_vs_reference
                );
            }
        }
        s
    }
}
