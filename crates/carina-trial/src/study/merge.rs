//! Joining shards: the shards' rows, run folders and scenes into one folder with the outputs
//! the unsplit study writes.

use super::row::Row;
use super::{Result, StudyError, StudyReport, finalize, mkdir, read_manifest, read_rows};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Merges the study folders `dirs` (shards of one study) into `out`. The shards must come from
/// the same study (their `study.json` equal but for the shard) and hold every model of it
/// exactly once.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<StudyReport> {
    let first = dirs
        .first()
        .ok_or_else(|| StudyError::Invalid("merge needs at least one study folder".into()))?;
    let mut manifest = read_manifest(first)?;
    manifest.shard = None;
    let mut rows: BTreeMap<usize, (Row, &Path)> = BTreeMap::new();
    let mut timings = Vec::new();
    for dir in dirs {
        if same_folder(dir, out) {
            return Err(StudyError::Invalid(format!(
                "the merge output {} is one of its inputs; write it elsewhere",
                out.display()
            )));
        }
        let mut m = read_manifest(dir)?;
        m.shard = None;
        if m != manifest {
            return Err(StudyError::Invalid(format!(
                "{} is not a shard of the same study as {} (their study.json differ beyond the shard)",
                dir.display(),
                first.display()
            )));
        }
        for r in read_rows(dir)? {
            let i = r.index();
            if let Some((_, other)) = rows.get(&i) {
                return Err(StudyError::Invalid(format!(
                    "model {i} is in both {} and {}",
                    other.display(),
                    dir.display()
                )));
            }
            rows.insert(i, (r, dir.as_path()));
        }
        let t = std::fs::read_to_string(dir.join("study_timing.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
        timings.push(serde_json::json!({ "dir": dir.display().to_string(), "timing": t }));
    }
    let missing: Vec<usize> = manifest
        .all_indices()
        .into_iter()
        .filter(|i| !rows.contains_key(i))
        .collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(|i| i.to_string()).collect();
        return Err(StudyError::Invalid(format!(
            "the shards lack {} of the study's {} models (indices {}{}); merge every shard",
            missing.len(),
            manifest.models,
            shown.join(", "),
            if missing.len() > 10 { ", …" } else { "" }
        )));
    }
    mkdir(&out.join("runs"))?;
    for (r, dir) in rows.values() {
        let name = r.get("name");
        copy_dir(&dir.join("runs").join(name), &out.join("runs").join(name))?;
        let scene = r.get("scene_file");
        if manifest.kind == "random" && !scene.is_empty() {
            copy_file(&dir.join(scene), &out.join(scene))?;
        }
    }
    if manifest.kind == "random" {
        copy_dir(&first.join("urdf"), &out.join("urdf"))?;
    }
    let (summary, files) = finalize(out, &manifest, rows.into_values().map(|(r, _)| r).collect())?;
    super::write_json(
        &out.join("study_timing.json"),
        &serde_json::json!({ "merged_from": timings }),
    )?;
    Ok(StudyReport {
        out: out.to_path_buf(),
        summary,
        files,
        timing_line: format!(
            "merged {} shards (their timings in study_timing.json)",
            dirs.len()
        ),
    })
}

fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

fn copy_file(src: &Path, dst: &Path) -> Result<()> {
    if let Some(p) = dst.parent() {
        mkdir(p)?;
    }
    std::fs::copy(src, dst)
        .map(|_| ())
        .map_err(|e| StudyError::io(src, e))
}

/// Copies the files of `src` (recursively) into `dst`.
fn copy_dir(src: &Path, dst: &Path) -> Result<()> {
    if !src.exists() {
        // A model whose trial never started has no folder, in the shard as in a whole run.
        return Ok(());
    }
    mkdir(dst)?;
    let entries = std::fs::read_dir(src).map_err(|e| StudyError::io(src, e))?;
    for e in entries {
        let e = e.map_err(|e| StudyError::io(src, e))?;
        let path = e.path();
        let to = dst.join(e.file_name());
        if path.is_dir() {
            copy_dir(&path, &to)?;
        } else {
            copy_file(&path, &to)?;
        }
    }
    Ok(())
}
