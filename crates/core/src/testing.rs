//! Helpers of the crate's own unit tests.

use crate::model::Model;

/// Every bundled robot (`robots/*.urdf`, in name order) with its name.
pub(crate) fn bundled_robots() -> Vec<(String, Model)> {
    let dir = format!("{}/../../robots", env!("CARGO_MANIFEST_DIR"));
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("the robots folder")
        .map(|e| e.expect("a folder entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "urdf"))
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no robot in {dir}");
    paths
        .into_iter()
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            let model = Model::from_urdf_file(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
            (name, model)
        })
        .collect()
}

/// The bundled robots the vector kernels of the sweeps over bodies run on (one-axis
/// joints only), with their names; empty when the CPU lacks AVX2/FMA or `OPSPACE_SIMD=0`.
pub(crate) fn vector_kernel_robots() -> Vec<(String, Model)> {
    let robots: Vec<_> = bundled_robots()
        .into_iter()
        .filter(|(_, m)| m.vector_kernels())
        .collect();
    if robots.is_empty() {
        eprintln!("no AVX2/FMA here (or OPSPACE_SIMD=0): nothing to compare");
    }
    robots
}
