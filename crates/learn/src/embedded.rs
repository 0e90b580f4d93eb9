//! The project's default robot description and demonstration set, compiled into the binaries
//! and the wheel so that they work outside the source tree (`pbd-learn demo`,
//! `pbd.learn.run_embedded_demo()`, `pbd.learn.learn(demos)` without `urdf`).

use crate::config::TCP_FRAMES;
use crate::synth::TruthFile;
use crate::{parse_demo, Demo, LearnError};
use pbd_dualarm::Model;

/// `models/bimanual_lwr4.urdf`: two KUKA LWR4-class arms on a torso joint.
pub const DEFAULT_URDF: &str = include_str!("../../../models/bimanual_lwr4.urdf");
/// How the embedded description is named in skill files' provenance and in messages.
pub const DEFAULT_URDF_NAME: &str = "bimanual_lwr4.urdf (embedded)";

/// `data/demos`: five demonstrations of the tube assembly (file name, text).
const DEMOS: [(&str, &str); 5] = [
    (
        "demo_00.demo",
        include_str!("../../../data/demos/demo_00.demo"),
    ),
    (
        "demo_01.demo",
        include_str!("../../../data/demos/demo_01.demo"),
    ),
    (
        "demo_02.demo",
        include_str!("../../../data/demos/demo_02.demo"),
    ),
    (
        "demo_03.demo",
        include_str!("../../../data/demos/demo_03.demo"),
    ),
    (
        "demo_04.demo",
        include_str!("../../../data/demos/demo_04.demo"),
    ),
];
/// `data/demos/truth.json`: the ground truth of the embedded set.
const TRUTH: &str = include_str!("../../../data/demos/truth.json");

/// The default robot model (TCPs `left_tcp`, `right_tcp`).
pub fn default_model() -> Result<Model, LearnError> {
    Ok(Model::from_urdf_str(
        DEFAULT_URDF,
        TCP_FRAMES[0],
        TCP_FRAMES[1],
    )?)
}

/// The embedded demonstrations, named `embedded:demo_00.demo` and so on.
pub fn demos() -> Result<Vec<Demo>, LearnError> {
    DEMOS
        .iter()
        .map(|(name, text)| parse_demo(text, &format!("embedded:{name}")))
        .collect()
}

/// The ground truth of the embedded demonstrations.
pub fn truth() -> Result<TruthFile, LearnError> {
    TruthFile::from_json(TRUTH, "embedded:truth.json")
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_embedded_data_is_the_repository_data() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let files = crate::read_demo_dir(&root.join("data/demos")).unwrap();
        let embedded = super::demos().unwrap();
        assert_eq!(files.len(), embedded.len());
        for (f, e) in files.iter().zip(&embedded) {
            assert_eq!(
                (&f.times, &f.angles, &f.hands),
                (&e.times, &e.angles, &e.hands)
            );
        }
        assert_eq!(super::default_model().unwrap().nv(), 15);
        super::truth().unwrap();
    }
}
