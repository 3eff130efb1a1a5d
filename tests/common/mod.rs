//! Helpers shared by the integration tests.

use spcoslam::sim::Scenario;

/// A scenario on the shipped office world with `keys` (TOML, after `world = …`),
/// written to a temporary file and loaded.
pub fn office_scenario(keys: &str) -> Scenario {
    let tmp = tempfile::tempdir().unwrap();
    let world = std::fs::canonicalize("worlds/office.toml").unwrap();
    let path = tmp.path().join("scenario.toml");
    std::fs::write(&path, format!("world = \"{}\"\n{keys}", world.display())).unwrap();
    Scenario::load(&path).unwrap()
}
