//! Targets whose reader takes a file path: scene TOML, URDF, COCO, the UR `cell.toml`; and the
//! ONNX model-file checks (in memory).

use super::{bytes_dict, dict, rejected, seed_file};
use crate::engine::{Target, Verdict};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A private folder holding the one input file a harness rewrites for every input.
pub(crate) struct Scratch {
    _dir: tempfile::TempDir,
    /// The input file.
    pub path: PathBuf,
}

impl Scratch {
    pub(crate) fn new(file: &str) -> Self {
        let dir = tempfile::Builder::new()
            .prefix("carina-fuzz-")
            .tempdir()
            .unwrap_or_else(|e| panic!("cannot create a scratch folder for the fuzz harness: {e}"));
        let path = dir.path().join(file);
        Self { _dir: dir, path }
    }

    pub(crate) fn write(&self, bytes: &[u8]) -> Result<&Path, String> {
        std::fs::write(&self.path, bytes)
            .map_err(|e| format!("harness cannot write its input: {e}"))?;
        Ok(&self.path)
    }
}

const FIELD: [&str; 1] = ["field `"];

fn toml_tokens() -> Vec<Vec<u8>> {
    dict(&[
        "[",
        "]",
        "[[",
        "]]",
        "{",
        "}",
        "=",
        "\"",
        "'''",
        "\n",
        ",",
        ".",
        "#",
        "inf",
        "nan",
        "-0.0",
        "1e400",
        "true",
        "0x7fffffffffffffff",
        "1979-05-27T07:32:00Z",
        "[robots.ur10e]\n",
        "[camera]\n",
        "[tissue]\n",
        "[planner]\n",
        "urdf = \"/dev/zero\"\n",
        "a = [[[[[[[[[[[[[[[[",
        "a = {b = {c = {d = {",
        "cuts = 4294967296\n",
        "seed = -1\n",
    ])
}

/// Scene TOML through `Scene::load`.
pub fn scene() -> Target {
    let scratch = Scratch::new("fuzz_scene.toml");
    let mut seeds: Vec<(String, Vec<u8>)> = (1..=5)
        .filter_map(|i| seed_file(&format!("scenes/model_{i}.toml")))
        .collect();
    seeds.push((
        "deep arrays".into(),
        format!("name = \"x\"\na = {}", "[".repeat(50_000)).into_bytes(),
    ));
    seeds.push((
        "deep tables".into(),
        format!("name = \"x\"\n{}", "a.".repeat(20_000) + "b = 1").into_bytes(),
    ));
    Target {
        name: "scene",
        seeds,
        dict: toml_tokens(),
        max_len: 256 << 10,
        mem_limit: |len| super::limit(8 << 20, 200, len),
        time_limit: Duration::from_millis(500),
        harness: Box::new(move |b| {
            let p = scratch.write(b)?;
            match carina_core::scene::Scene::load(p) {
                Ok(s) => {
                    // What the trial does next with a loaded scene must not panic either.
                    let _ = s.summary();
                    let _ = s.resolve(&s.robots.ur10e.urdf);
                    Ok(Verdict::Accepted)
                }
                Err(e) => rejected(e.to_string(), "fuzz_scene.toml", &FIELD),
            }
        }),
    }
}

/// URDF through `read_robot`, then the chains and fixed transforms the cell takes from it.
pub fn urdf() -> Target {
    let scratch = Scratch::new("fuzz_robot.urdf");
    let mut seeds: Vec<(String, Vec<u8>)> = [
        "urdf/ur10e.urdf",
        "urdf/ur5.urdf",
        "urdf/cautery_tool.urdf",
        "urdf/camera_mount.urdf",
        "urdf/gripper.urdf",
        "crates/carina-kinematics/tests/data/ur10e_ros_industrial.urdf",
    ]
    .iter()
    .filter_map(|f| seed_file(f))
    .collect();
    seeds.push((
        "deep nesting".into(),
        format!(
            "<robot name=\"r\"><link name=\"a\">{}{}</link></robot>",
            "<visual>".repeat(5000),
            "</visual>".repeat(5000)
        )
        .into_bytes(),
    ));
    seeds.push((
        "entity bomb".into(),
        crate::hostile::entity_bomb_urdf().into_bytes(),
    ));
    // Element, line, joint/link names, or the limit: what a URDF error must point at.
    let markers = [
        "line ", "<", "joint", "link", "`", "element", "limit", "field",
    ];
    Target {
        name: "urdf",
        seeds,
        dict: dict(&[
            "<robot name=\"r\">",
            "</robot>",
            "<link name=\"base_link\"/>",
            "<link name=\"base\"/>",
            "<link name=\"tool0\"/>",
            "<link name=\"base_link_inertia\"/>",
            "<link name=\"",
            "</link>",
            "<joint name=\"j\" type=\"revolute\">",
            "</joint>",
            "<parent link=\"",
            "<child link=\"",
            "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>",
            "<axis xyz=\"0 0 1\"/>",
            "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>",
            "<visual>",
            "</visual>",
            "<geometry><box size=\"1 1 1\"/></geometry>",
            "<mesh filename=\"/dev/zero\"/>",
            "<!DOCTYPE r [<!ENTITY a \"b\">]>",
            "&a;",
            "&lt;",
            "&#x41;",
            "<![CDATA[",
            "]]>",
            "<!--",
            "-->",
            "<?xml version=\"1.0\"?>",
            "type=\"continuous\"",
            "type=\"floating\"",
            "NaN",
            "1e999",
            "\"",
            " quat_xyzw=\"0 0 0 1\"",
            " version=\"1.1\"",
        ]),
        max_len: 256 << 10,
        mem_limit: |len| super::limit(8 << 20, 400, len),
        time_limit: Duration::from_millis(1000),
        harness: Box::new(move |b| {
            let p = scratch.write(b)?;
            let file = "fuzz_robot.urdf";
            let robot = match carina_kinematics::read_robot(p) {
                Ok(r) => r,
                Err(e) => return rejected(e.to_string(), file, &markers),
            };
            // The chains and transforms the sim cell and the UR backend take from a URDF.
            let chains = [
                ("base_link", "tool0"),
                ("base_link", "wrist_3_link"),
                ("flange", "tcp"),
                ("flange", "camera_optical"),
            ];
            for (base, tip) in chains {
                if let Err(e) = carina_kinematics::chain_from_robot(&robot, p, base, tip) {
                    rejected(e.to_string(), file, &markers)?;
                }
            }
            if let Err(e) = carina_kinematics::ArmModel::ur10e_from_urdf(p, None) {
                rejected(e.to_string(), file, &markers)?;
            }
            if let Err(e) = carina_kinematics::load_fixed_transform(p, "flange", "tcp") {
                rejected(e.to_string(), file, &markers)?;
            }
            Ok(Verdict::Accepted)
        }),
    }
}

/// COCO annotations through `read_coco`.
pub fn coco() -> Target {
    let scratch = Scratch::new("fuzz_coco.json");
    let mut seeds: Vec<(String, Vec<u8>)> = seed_file("datasets/synthetic_small/coco.json")
        .into_iter()
        .collect();
    seeds.push(("one image, one annotation".into(), br#"{"info":{"description":"x","seed":1},"images":[{"id":1,"file_name":"images/1.png","width":4,"height":3,"depth_file":"depth/1_depth.png","label_file":"labels/1_label.png"}],"annotations":[{"id":1,"image_id":1,"category_id":2,"bbox":[1,0,2,2],"area":2,"iscrowd":0,"segmentation":{"counts":[3,1,2,1,5],"size":[3,4]},"mask_file":"masks/1_tumor.png"}],"categories":[{"id":2,"name":"tumor","supercategory":"cao"}]}"#.to_vec()));
    Target {
        name: "coco",
        seeds,
        dict: dict(&[
            "{",
            "}",
            "[",
            "]",
            ",",
            ":",
            "\"",
            "null",
            "true",
            "-1",
            "4294967295",
            "1e999",
            "\"../x\"",
            "\"/etc/passwd\"",
            "\"width\":",
            "\"height\":",
            "\"counts\":",
            "\"size\":",
            "\"bbox\":",
            "\"area\":",
            "\"image_id\":",
            "\"category_id\":",
            "[[[[[[[[[[[[[[[[[[[[",
        ]),
        max_len: 128 << 10,
        mem_limit: |len| super::limit(4 << 20, 64, len),
        time_limit: Duration::from_millis(500),
        harness: Box::new(move |b| {
            let p = scratch.write(b)?;
            match carina_camera::dataset::coco::read_coco(p) {
                Ok(_) => Ok(Verdict::Accepted),
                Err(e) => rejected(e.to_string(), "fuzz_coco.json", &FIELD),
            }
        }),
    }
}

/// ONNX model-file checks through `check_model_bytes` and `check_segmenter_bytes` (what runs
/// before ONNX Runtime).
pub fn onnx() -> Target {
    let seeds: Vec<(String, Vec<u8>)> = [
        "models/carina_seg_cnn.onnx",
        "models/baseline_color.onnx",
        "models/carina_prompt_seg.onnx",
    ]
    .iter()
    .filter_map(|f| seed_file(f))
    .collect();
    Target {
        name: "onnx",
        seeds,
        dict: bytes_dict(&[
            b"carina.height_ref_m",
            b"carina.height_scale_m",
            b"carina.height_clip",
            b"input",
            b"probs",
            b"nan",
            b"inf",
            b"-1",
            b"\x08\x07",
            b"\x3a",
            b"\x72",
            b"\x5a",
            b"\x62",
            b"\x0a\xff\xff\xff\xff\x0f",
            b"\x80\x80\x80\x80\x80\x80\x80\x80\x80\x80\x01",
        ]),
        max_len: 64 << 10,
        mem_limit: |len| super::limit(1 << 20, 8, len),
        time_limit: Duration::from_millis(100),
        harness: Box::new(move |b| {
            let file = "fuzz_model.onnx";
            // Either reader may accept; each rejection must name the file and a field.
            let segmenter = match carina_perception::onnx::check_segmenter_bytes(Path::new(file), b)
            {
                Ok(info) if info.crop_size < 2 || info.classes.is_empty() => {
                    return Err(format!("accepted a degenerate segmenter: {info:?}"));
                }
                Ok(_) => Verdict::Accepted,
                Err(e) => rejected(e.to_string(), file, &["model `"])?,
            };
            let model = match carina_perception::onnx::check_model_bytes(Path::new(file), b) {
                Ok(info) if info.input_size.0 == 0 || info.input_size.1 == 0 => {
                    return Err(format!("accepted a zero input size: {info:?}"));
                }
                Ok(_) => Verdict::Accepted,
                Err(e) => rejected(e.to_string(), file, &["model `"])?,
            };
            Ok(match (segmenter, model) {
                (Verdict::Rejected(_), v) => v,
                (accepted, _) => accepted,
            })
        }),
    }
}

/// The UR backend's `cell.toml` through `CellConfig::load`.
pub fn ur_cell() -> Target {
    let scratch = Scratch::new("fuzz_cell.toml");
    let mut seeds: Vec<(String, Vec<u8>)> =
        seed_file("crates/carina-ur/examples/cell.example.toml")
            .into_iter()
            .collect();
    seeds.push((
        "deep arrays".into(),
        format!("a = {}", "[".repeat(50_000)).into_bytes(),
    ));
    Target {
        name: "ur_cell",
        seeds,
        dict: toml_tokens()
            .into_iter()
            .chain(dict(&[
                "[safety]\n",
                "[cautery]\n",
                "[gripper]\n",
                "[procedure]\n",
                "host = \"::1\"\n",
                "rtde_port = 70000\n",
                "watchdog_ms = 0\n",
                "kind = \"tool\"\n",
                "index = 99\n",
            ]))
            .collect(),
        max_len: 128 << 10,
        mem_limit: |len| super::limit(8 << 20, 200, len),
        time_limit: Duration::from_millis(500),
        harness: Box::new(move |b| {
            let p = scratch.write(b)?;
            match carina_ur::config::CellConfig::load(p) {
                Ok(_) => Ok(Verdict::Accepted),
                Err(e) => rejected(e.to_string(), "fuzz_cell.toml", &FIELD),
            }
        }),
    }
}
