use super::*;
use std::ffi::OsString;

fn no_env(_: &str) -> Option<OsString> {
    None
}

#[test]
fn missing_runtime_error_names_make_venv() {
    let dir = tempfile::tempdir().unwrap();
    let err = find_with_env(dir.path(), no_env).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("`make venv`") && msg.contains("CARINA_ORT_DYLIB"),
        "{msg}"
    );
}

#[test]
fn finds_the_venv_library_from_a_subdirectory() {
    let dir = tempfile::tempdir().unwrap();
    let capi = dir
        .path()
        .join(".venv/lib/python3.11/site-packages/onnxruntime/capi");
    std::fs::create_dir_all(&capi).unwrap();
    std::fs::write(capi.join("libonnxruntime.so.1.32.0"), b"").unwrap();
    std::fs::write(capi.join("libonnxruntime_providers_shared.so"), b"").unwrap();
    let sub = dir.path().join("crates/x");
    std::fs::create_dir_all(&sub).unwrap();
    let found = find_with_env(&sub, no_env).unwrap();
    assert!(
        found.ends_with("capi/libonnxruntime.so.1.32.0"),
        "{found:?}"
    );
}

#[test]
fn environment_variables_win_and_a_dangling_one_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("libonnxruntime.so");
    std::fs::write(&lib, b"").unwrap();
    let set = |path: PathBuf| {
        move |var: &str| (var == "ORT_DYLIB_PATH").then(|| path.clone().into_os_string())
    };
    assert_eq!(find_with_env(dir.path(), set(lib.clone())).unwrap(), lib);
    let err = find_with_env(dir.path(), set(dir.path().join("gone.so"))).unwrap_err();
    assert!(
        err.to_string().contains("ORT_DYLIB_PATH") && err.to_string().contains("gone.so"),
        "{err}"
    );
}
