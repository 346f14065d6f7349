//! Helpers of the crate's own unit tests.

use crate::model::{Base, Model};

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

/// The robots the vector-kernel equality tests run on, with their names: every bundled
/// robot, Talos, Solo-12 and the Panda on a free-flyer, the TIAGo on a planar base,
/// pybullet's humanoid (spherical joints) on a free-flyer and the bundled MJCF Fetch;
/// empty when the CPU lacks AVX2/FMA or `OPSPACE_SIMD=0`.
pub(crate) fn vector_kernel_robots() -> Vec<(String, Model)> {
    if !crate::math::simd::available() {
        eprintln!("no AVX2/FMA here (or OPSPACE_SIMD=0): nothing to compare");
        return Vec::new();
    }
    every_joint_kind_robots()
}

/// The robots of [`vector_kernel_robots`] on every CPU: fixed, floating, planar,
/// spherical and continuous joints.
pub(crate) fn every_joint_kind_robots() -> Vec<(String, Model)> {
    let root = format!("{}/../..", env!("CARGO_MANIFEST_DIR"));
    let mut robots = bundled_robots();
    let based = |file: &str, base: Base| {
        let model = crate::model::ModelBuilder::from_urdf_file(format!("{root}/{file}"))
            .and_then(|b| b.base(base).build())
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        (format!("{file} ({base:?})"), model)
    };
    robots.push(based("robots/talos.urdf", Base::Floating));
    robots.push(based("robots/solo12.urdf", Base::Floating));
    robots.push(based("robots/panda.urdf", Base::Floating));
    robots.push(based("robots/tiago.urdf", Base::Planar));
    robots.push(based(
        "tests/fixtures/pybullet_humanoid/humanoid.urdf",
        Base::Floating,
    ));
    let fetch = Model::from_mjcf_file(format!("{root}/robots/fetch/fetch.xml"))
        .unwrap_or_else(|e| panic!("fetch.xml: {e}"));
    robots.push(("fetch.xml".into(), fetch));
    robots
}

/// The states the vector-kernel equality tests run on: every robot of
/// [`vector_kernel_robots`] at its neutral configuration and 19 random ones (seed 7).
pub(crate) fn vector_kernel_states() -> Vec<(String, Model, Vec<Vec<f64>>)> {
    states_of(vector_kernel_robots())
}

/// [`vector_kernel_states`] on every CPU (the robots of [`every_joint_kind_robots`]).
pub(crate) fn every_joint_kind_states() -> Vec<(String, Model, Vec<Vec<f64>>)> {
    states_of(every_joint_kind_robots())
}

/// Each robot at its neutral configuration and 19 random ones (seed 7).
fn states_of(robots: Vec<(String, Model)>) -> Vec<(String, Model, Vec<Vec<f64>>)> {
    robots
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
