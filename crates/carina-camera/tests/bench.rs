//! `carina bench camera`'s bookkeeping: every shader this CPU runs is timed at each resolution,
//! the reference first, with speed-ups relative to it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_camera::Simd;
use carina_camera::bench::{CameraBenchSpec, run};
use carina_core::scene::{CameraResolution, Scene};

#[test]
fn the_camera_bench_times_every_shader_against_the_reference() {
    let spec = CameraBenchSpec {
        scene: Scene::load(carina_core::fixtures::scene_path("model_1")).unwrap(),
        resolutions: vec![CameraResolution::Sub4x4],
        threads: 1,
        rounds: 2,
    };
    let mut rounds = 0;
    let report = run(&spec, |_| rounds += 1).unwrap();
    assert_eq!(rounds, 2);
    assert_eq!(report.detected, Simd::detect().name());
    let r = &report.resolutions[0];
    assert_eq!((r.resolution.as_str(), r.pixels), ("612x512", 612 * 512));
    let names: Vec<&str> = r.shaders.iter().map(|s| s.shader.as_str()).collect();
    let mut expected = vec!["reference"];
    expected.extend(
        Simd::ALL
            .into_iter()
            .filter(|s| s.is_available())
            .map(Simd::name),
    );
    assert_eq!(names, expected);
    assert_eq!(r.shaders[0].speedup_vs_reference, 1.0);
    for s in &r.shaders {
        assert!(s.min_ms > 0.0 && s.min_ms <= s.median_ms, "{s:?}");
        assert!((s.median_fps - 1e3 / s.median_ms).abs() < 1e-9, "{s:?}");
    }
    assert!(report.table().contains("612x512"));
}
