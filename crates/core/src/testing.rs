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

/// The states the vector-kernel equality tests run on: every robot of
/// [`vector_kernel_robots`] at its neutral configuration and 19 random ones (seed 7).
pub(crate) fn vector_kernel_states() -> Vec<(String, Model, Vec<Vec<f64>>)> {
    vector_kernel_robots()
        .into_iter()
        .map(|(name, model)| {
            let mut rng = <rand::rngs::SmallRng as rand::SeedableRng>::seed_from_u64(7);
            let mut qs = vec![model.neutral()];
            qs.extend((1..20).map(|_| model.random_configuration(&mut rng)));
            (name, model, qs)
        })
        .collect()
}

/// The seeded generator of the unit tests that need no `rand`: Marsaglia's xorshift64
/// (shifts 13, 7, 17), reproducible across platforms; the seed must be non-zero.
pub(crate) struct XorShift(pub(crate) u64);

impl XorShift {
    /// The next state.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// The next state's top 53 bits as a number in `[0, 1)`.
    pub(crate) fn next_unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}
