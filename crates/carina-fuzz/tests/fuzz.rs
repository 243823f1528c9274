//! The brief fuzz pass of every target (1000 mutated inputs each, `CARINA_FUZZ_MUTATIONS`; `make fuzz`
//! runs the long one). A failure lists each property violation and where its input was saved.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[global_allocator]
static ALLOC: carina_fuzz::alloc::Counting = carina_fuzz::alloc::Counting;

fn fuzz(name: &str) {
    assert!(
        carina_fuzz::alloc::installed(),
        "the counting allocator must be installed"
    );
    let stats = carina_fuzz::fuzz_target(name);
    assert!(stats.execs > 0, "{name}: nothing ran");
    assert!(
        stats.failures.is_empty(),
        "{name}: {} failure(s):\n{}",
        stats.failures.len(),
        carina_fuzz::failure_report(&stats)
    );
}

macro_rules! targets {
    ($($name:ident),*) => {
        $(#[test] fn $name() { fuzz(stringify!($name)); })*
        #[test]
        fn every_target_has_a_test() {
            let tested = [$(stringify!($name)),*];
            assert_eq!(tested, carina_fuzz::targets::NAMES);
        }
    };
}

targets!(
    scene,
    urdf,
    pcd,
    ply,
    capture_json,
    capture_png,
    coco,
    onnx,
    ur_cell
);
