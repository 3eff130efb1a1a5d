//! Checks of a scenario file's tour, renames, categories and speech against its world,
//! each error naming its field.

use super::super::world::{check_name, World};
use super::file::{CategoryFile, RenameFile, SpeechFile, TourFile, BALANCED};
use crate::config::{ConfigError, SourceFile};
use crate::speech::{ChannelConfig, Phrase, SpeechConfig};
use serde::{Deserialize, Serialize};

/// The order of teaching places.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tour {
    /// Random order from the tour stream, each place about equally often: a sequence of
    /// random permutations of all places, never the same place twice in a row.
    Balanced,
    /// These place indices in this order, repeated until `steps` events are reached.
    Places(Vec<usize>),
}

/// A place's name changes from a teaching step on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rename {
    /// First teaching step (1-based) with the new name.
    pub step: usize,
    /// Index of the place in the world.
    pub place: usize,
    /// The new name.
    pub name: String,
}

/// `tour`: the balanced rule or a non-empty list of the world's place ids.
pub(super) fn parse_tour(
    src: &SourceFile,
    world: &World,
    tour: &TourFile,
) -> Result<Tour, ConfigError> {
    match tour {
        TourFile::Rule(rule) if rule == BALANCED => Ok(Tour::Balanced),
        TourFile::Rule(rule) => Err(src.error(
            "tour",
            format!("unknown tour rule `{rule}`; use \"{BALANCED}\" or a list of place ids"),
        )),
        TourFile::Places(ids) if ids.is_empty() => {
            Err(src.error("tour", "the tour lists no places"))
        }
        TourFile::Places(ids) => Ok(Tour::Places(
            ids.iter()
                .enumerate()
                .map(|(i, id)| place_index(src, world, &format!("tour[{i}]"), id))
                .collect::<Result<_, _>>()?,
        )),
    }
}

/// `[[rename]]`: each at a step of the session, to a spoken name, of a known place, at
/// most one per place and step; sorted by step.
pub(super) fn parse_renames(
    src: &SourceFile,
    world: &World,
    renames: &[RenameFile],
    steps: usize,
) -> Result<Vec<Rename>, ConfigError> {
    let mut out: Vec<Rename> = Vec::new();
    for (i, r) in renames.iter().enumerate() {
        let field = format!("rename[{i}]");
        if r.step == 0 || r.step > steps {
            return Err(src.error(
                &format!("{field}.step"),
                format!("step {} is outside 1..={steps}", r.step),
            ));
        }
        check_name(src, &format!("{field}.name"), &r.name)?;
        let place = place_index(src, world, &format!("{field}.place"), &r.place)?;
        let twice = |q: &Rename| q.place == place && q.step == r.step;
        if let Some(earlier) = out.iter().position(twice) {
            return Err(src.error(
                &field,
                format!(
                    "rename[{earlier}] already renames `{}` at step {}",
                    r.place, r.step
                ),
            ));
        }
        out.push(Rename {
            step: r.step,
            place,
            name: r.name.clone(),
        });
    }
    out.sort_by_key(|r| r.step);
    Ok(out)
}

/// `[[category]]`: a known place's scene category instead of the world's.
pub(super) fn set_categories(
    src: &SourceFile,
    world: &mut World,
    categories: &[CategoryFile],
) -> Result<(), ConfigError> {
    for (i, c) in categories.iter().enumerate() {
        let field = format!("category[{i}]");
        let place = place_index(src, world, &format!("{field}.place"), &c.place)?;
        if c.category.trim().is_empty() {
            return Err(src.error(&format!("{field}.category"), "must not be empty"));
        }
        world.places[place].category = c.category.clone();
    }
    Ok(())
}

/// The index of the place `id` of `world`; `field` names it in the error.
fn place_index(
    src: &SourceFile,
    world: &World,
    field: &str,
    id: &str,
) -> Result<usize, ConfigError> {
    world.place_index(id).ok_or_else(|| {
        let known: Vec<&str> = world.places.iter().map(|p| p.id.as_str()).collect();
        src.error(
            field,
            format!(
                "unknown place id `{id}`; the world has {}",
                known.join(", ")
            ),
        )
    })
}

/// `[speech]`: the channel's rates in range and the carrier phrases parsed.
pub(super) fn validate_speech(
    src: &SourceFile,
    s: &SpeechFile,
) -> Result<(SpeechConfig, Vec<Phrase>), ConfigError> {
    let defaults = SpeechConfig::default();
    let channel = ChannelConfig {
        error_rate: s.error_rate.unwrap_or(defaults.channel.error_rate),
        alternatives: s.alternatives.unwrap_or(defaults.channel.alternatives),
        recovery: s.recovery.unwrap_or(defaults.channel.recovery),
    };
    let why = "competing arcs per heard syllable; each utterance's decoding grows with them";
    src.check_count("speech.alternatives", channel.alternatives, (0, 20), why)?;
    if !(0.0..1.0).contains(&channel.error_rate) {
        return Err(src.error(
            "speech.error_rate",
            format!("must be in [0, 1), got {}", channel.error_rate),
        ));
    }
    if !(0.0..=1.0).contains(&channel.recovery) {
        return Err(src.error(
            "speech.recovery",
            format!("must be in [0, 1], got {}", channel.recovery),
        ));
    }
    let templates = s.phrases.clone().unwrap_or(defaults.phrases);
    if templates.is_empty() {
        return Err(src.error("speech.phrases", "at least one phrase is needed"));
    }
    let phrases = templates
        .iter()
        .enumerate()
        .map(|(i, t)| {
            Phrase::parse(t).map_err(|e| src.error(&format!("speech.phrases[{i}]"), e.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((
        SpeechConfig {
            channel,
            phrases: templates,
        },
        phrases,
    ))
}
