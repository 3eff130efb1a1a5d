//! The shipped worlds and scenarios, compiled into the binary so that `spcoslam` runs
//! with no files at hand.

use crate::config::{ConfigError, SourceFile};
use std::path::PathBuf;

/// Every shipped file: its path in the repository and its text.
pub const FILES: &[(&str, &str)] = &[
    (
        "worlds/office.toml",
        include_str!("../../worlds/office.toml"),
    ),
    (
        "worlds/apartment.toml",
        include_str!("../../worlds/apartment.toml"),
    ),
    (
        "worlds/clinic.toml",
        include_str!("../../worlds/clinic.toml"),
    ),
    (
        "worlds/school.toml",
        include_str!("../../worlds/school.toml"),
    ),
    ("worlds/ring.toml", include_str!("../../worlds/ring.toml")),
    (
        "scenarios/office.toml",
        include_str!("../../scenarios/office.toml"),
    ),
    (
        "scenarios/apartment.toml",
        include_str!("../../scenarios/apartment.toml"),
    ),
    (
        "scenarios/noisy-odometry.toml",
        include_str!("../../scenarios/noisy-odometry.toml"),
    ),
    (
        "scenarios/clean-speech.toml",
        include_str!("../../scenarios/clean-speech.toml"),
    ),
    (
        "scenarios/sparse-lidar.toml",
        include_str!("../../scenarios/sparse-lidar.toml"),
    ),
    (
        "scenarios/rename.toml",
        include_str!("../../scenarios/rename.toml"),
    ),
    (
        "scenarios/swap.toml",
        include_str!("../../scenarios/swap.toml"),
    ),
    (
        "scenarios/new-room.toml",
        include_str!("../../scenarios/new-room.toml"),
    ),
    (
        "scenarios/long.toml",
        include_str!("../../scenarios/long.toml"),
    ),
    (
        "scenarios/ring.toml",
        include_str!("../../scenarios/ring.toml"),
    ),
    (
        "scenarios/look-alike-offices.toml",
        include_str!("../../scenarios/look-alike-offices.toml"),
    ),
    (
        "scenarios/clinic.toml",
        include_str!("../../scenarios/clinic.toml"),
    ),
    (
        "scenarios/school.toml",
        include_str!("../../scenarios/school.toml"),
    ),
];

/// The shipped file at `path` (e.g. `worlds/office.toml`).
pub fn source(path: &str) -> Result<SourceFile, ConfigError> {
    FILES
        .iter()
        .find(|(p, _)| *p == path)
        .map(|(p, text)| SourceFile::from_text(format!("<embedded>/{p}"), *text))
        .ok_or_else(|| ConfigError::Io {
            path: PathBuf::from(format!("<embedded>/{path}")),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file is embedded"),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Scenario;

    #[test]
    fn every_shipped_scenario_loads() {
        let scenarios = FILES.iter().filter(|(p, _)| p.starts_with("scenarios/"));
        for (path, _) in scenarios {
            if let Err(e) = Scenario::embedded(path) {
                panic!("{path}: {e}");
            }
        }
        let category = |s: &Scenario, id: &str| {
            let i = s.world.place_index(id).unwrap();
            s.world.places[i].category.clone()
        };
        // The default world: every name its own scene category (the two dead ends,
        // one name, share theirs); the stress scenario puts both offices in one.
        let office = Scenario::embedded("scenarios/office.toml").unwrap();
        assert_eq!(category(&office, "professor"), "study");
        assert_eq!(category(&office, "admin"), "office");
        let places = &office.world.places;
        for a in places {
            for b in places {
                assert_eq!(
                    a.name == b.name,
                    a.category == b.category,
                    "{} {}",
                    a.id,
                    b.id
                );
            }
        }
        let alike = Scenario::embedded("scenarios/look-alike-offices.toml").unwrap();
        assert_eq!(category(&alike, "professor"), "office");
        assert_eq!(category(&alike, "admin"), "office");
        let clean = Scenario::embedded("scenarios/clean-speech.toml").unwrap();
        assert_eq!(clean.speech.channel.error_rate, 0.0);
    }

    #[test]
    fn every_scenario_in_the_repository_is_embedded() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        for entry in std::fs::read_dir(dir).unwrap() {
            let name = entry.unwrap().file_name().into_string().unwrap();
            let path = format!("scenarios/{name}");
            assert!(source(&path).is_ok(), "{path} is not embedded");
        }
    }
}
