//! The learned model of the max-weight particle as a JSON file (`model.json`): its
//! lexicon with word frequencies, its concepts (word and image counts, position
//! distributions used), its position distributions' statistics and its whole language
//! model — enough to recognise places with `spcoslam ask`, and for `spcoslam eval model`
//! to answer the test utterances exactly as the scorecard did. A file without a
//! language model (one written by hand, or by another learner) is recognised with a
//! unigram model over its lexicon's counts.

use super::estimates::{estimates, Estimates};
use crate::concepts::{Concept, ConceptParams, ConceptState, PositionStats};
use crate::det::DetHashMap;
use crate::engine::{Learner, Method};
use crate::io::{read_text, write_atomic, FileError};
use crate::lexicon::{add_utterance, Npylm, OnlineOptions, SavedModelError, SavedNpylm, Scales};
use crate::rng::{stream, Channel};
use crate::speech::{ids_to_romaji, parse_romaji, syllable_ids};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Version of the model file format.
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// One concept in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConceptEntry {
    /// Events assigned.
    pub n: u32,
    /// Word counts, by index into [`ModelFile::lexicon`].
    pub words: Vec<(usize, u32)>,
    /// Image-feature counts.
    pub image: Vec<u32>,
    /// Events per position distribution.
    pub positions: Vec<(usize, u32)>,
}

/// The file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    /// [`MODEL_FORMAT_VERSION`].
    pub format_version: u32,
    /// What wrote it.
    pub generator: String,
    /// The method that learned it.
    pub method: Method,
    /// Concept hyperparameters.
    pub params: ConceptParams,
    /// Known words (romaji) with their frequency in the particle's segmentations.
    pub lexicon: Vec<(String, u32)>,
    /// Concepts.
    pub concepts: Vec<ConceptEntry>,
    /// Position distributions' sufficient statistics.
    pub positions: Vec<PositionStats>,
    /// `(C_t, i_t)` of every teaching event.
    pub assignments: Vec<(usize, usize)>,
    /// Θ derived from the counts above (for reading; not read back).
    #[serde(default)]
    pub estimates: Estimates,
    /// The particle's language model; without it, a unigram model over the lexicon.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub language_model: Option<SavedLanguageModel>,
    /// How the learner's scorecard recognized the test utterances.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recognition: Option<Recognition>,
}

/// A particle's whole language model, and where the lexicon's words are in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedLanguageModel {
    /// The model.
    pub model: SavedNpylm,
    /// The model's word id of each [`ModelFile::lexicon`] entry, ascending.
    pub lexicon_ids: Vec<u32>,
}

/// The settings of the scorecard's recognition of the test utterances: its candidates
/// were drawn from evaluation stream `stream` of `seed` (the particle's index), its
/// lattices weighted by `scales`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Recognition {
    /// The learner's seed.
    pub seed: u64,
    /// The evaluation stream's index.
    pub stream: u64,
    /// Exponent of the language model's probabilities.
    pub lm_scale: f64,
    /// Exponent of the lattices' acoustic probabilities.
    pub acoustic_scale: f64,
}

impl Recognition {
    /// The scales.
    pub fn scales(&self) -> Scales {
        Scales {
            lm: self.lm_scale,
            acoustic: self.acoustic_scale,
        }
    }
}

/// A model file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// Reading or parsing failed.
    #[error(transparent)]
    File(#[from] FileError),
    /// Written by another format version.
    #[error("{path}: model format {found}; this spcoslam reads format {MODEL_FORMAT_VERSION} (learn it again)")]
    Version {
        /// The file.
        path: String,
        /// Its version.
        found: u32,
    },
    /// A field contradicts another.
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// The field.
        field: String,
        /// What is wrong.
        message: String,
    },
}

impl ModelFile {
    /// The file of one learner.
    pub fn new(learner: &Learner, method: Method, params: &ConceptParams) -> Self {
        let model = learner.segmenter.model();
        let mut frequency: DetHashMap<u32, u32> = DetHashMap::default();
        for ws in learner.segmenter.segmentations() {
            for &w in ws {
                *frequency.entry(w).or_default() += 1;
            }
        }
        let mut ids: Vec<u32> = frequency.keys().copied().collect();
        ids.sort_unstable();
        let index: DetHashMap<u32, usize> = ids.iter().enumerate().map(|(i, &w)| (w, i)).collect();
        let sorted = |m: &DetHashMap<u32, u32>| {
            let mut v: Vec<(usize, u32)> = m
                .iter()
                .filter_map(|(w, &c)| index.get(w).map(|&i| (i, c)))
                .collect();
            v.sort_unstable();
            v
        };
        let concepts = learner
            .concepts
            .concepts
            .iter()
            .map(|c| {
                let mut positions: Vec<(usize, u32)> =
                    c.positions.iter().map(|(&k, &n)| (k, n)).collect();
                positions.sort_unstable();
                ConceptEntry {
                    n: c.n,
                    words: sorted(&c.words),
                    image: c.image.clone(),
                    positions,
                }
            })
            .collect();
        Self {
            format_version: MODEL_FORMAT_VERSION,
            generator: format!("spcoslam {}", env!("CARGO_PKG_VERSION")),
            method,
            params: *params,
            lexicon: ids
                .iter()
                .map(|&w| (ids_to_romaji(model.spelling(w)), frequency[&w]))
                .collect(),
            concepts,
            language_model: Some(SavedLanguageModel {
                model: model.saved(),
                lexicon_ids: ids.clone(),
            }),
            recognition: None,
            positions: learner.concepts.positions.clone(),
            assignments: learner.concepts.assignments.clone(),
            estimates: estimates(
                &learner.concepts,
                params,
                model.known_words().count(),
                &|w| ids_to_romaji(model.spelling(w)),
            ),
        }
    }

    /// The concept state, with the word ids of [`ModelFile::language_model`].
    pub fn concept_state(&self) -> ConceptState {
        ConceptState::from_counts(
            self.concepts
                .iter()
                .map(|c| Concept {
                    n: c.n,
                    words: c.words.iter().map(|&(w, n)| (self.word_id(w), n)).collect(),
                    image: c.image.clone(),
                    positions: c.positions.iter().copied().collect(),
                    members: Vec::new(),
                })
                .collect(),
            self.positions.clone(),
            self.assignments.clone(),
        )
    }

    /// The language model: the particle's own, or (a file without one) a model over the
    /// lexicon with its unigram frequencies, lexicon entry `i` word `i + 2`.
    pub fn language_model(&self) -> Result<Npylm, SavedModelError> {
        match &self.language_model {
            Some(saved) => {
                Npylm::restored(&saved.model).map_err(|e| e.within("language_model.model"))
            }
            None => Ok(self.unigram_model()),
        }
    }

    fn unigram_model(&self) -> Npylm {
        let o = OnlineOptions::syllables();
        let mut model = Npylm::new(o.chars, o.max_len, o.char_order);
        let mut rng = stream(0, Channel::Lexicon, 0);
        let spellings: Vec<Vec<u32>> = self
            .lexicon
            .iter()
            .map(|(w, _)| {
                parse_romaji(w)
                    .map(|s| syllable_ids(&s))
                    .unwrap_or_default()
            })
            .collect();
        let ids: Vec<u32> = spellings.iter().map(|s| model.intern(s)).collect();
        for (&id, (_, count)) in ids.iter().zip(&self.lexicon) {
            for _ in 0..*count {
                add_utterance(&mut model, &[id], &mut rng);
            }
        }
        model
    }

    /// The language model's id of lexicon entry `i`.
    pub fn word_id(&self, i: usize) -> u32 {
        match &self.language_model {
            Some(saved) => saved.lexicon_ids[i],
            None => i as u32 + 2,
        }
    }

    /// The lexicon entry of the language model's word `id`.
    pub fn lexicon_index(&self, id: u32) -> Option<usize> {
        match &self.language_model {
            Some(saved) => saved.lexicon_ids.binary_search(&id).ok(),
            None => (id as usize).checked_sub(2),
        }
    }

    /// The scorecard's recognition settings; for a file without them, `seed`'s stream 0
    /// and unit scales.
    pub fn recognition_or(&self, seed: u64) -> Recognition {
        let scales = Scales::default();
        self.recognition.unwrap_or(Recognition {
            seed,
            stream: 0,
            lm_scale: scales.lm,
            acoustic_scale: scales.acoustic,
        })
    }

    /// Whether the lexicon's entries are the saved language model's words `lexicon_ids`,
    /// spelled alike: `Err((field, message))` otherwise.
    fn check_language_model(&self) -> Result<(), (String, String)> {
        let Some(saved) = &self.language_model else {
            return Ok(());
        };
        let model = Npylm::restored(&saved.model)
            .map_err(|e| (format!("language_model.model.{}", e.field), e.message))?;
        let ids = &saved.lexicon_ids;
        let field = "language_model.lexicon_ids".to_string();
        if ids.len() != self.lexicon.len() {
            let message = format!(
                "{} ids for {} lexicon entries",
                ids.len(),
                self.lexicon.len()
            );
            return Err((field, message));
        }
        let words = saved.model.spellings.len() as u32 + 2;
        for (i, (&id, (word, _))) in ids.iter().zip(&self.lexicon).enumerate() {
            if i > 0 && ids[i - 1] >= id {
                return Err((
                    format!("{field}[{i}]"),
                    format!("{id} is not above {}", ids[i - 1]),
                ));
            }
            if !(2..words).contains(&id) || ids_to_romaji(model.spelling(id)) != *word {
                let message =
                    format!("{id} is not the language model's word `{word}` (lexicon[{i}])");
                return Err((format!("{field}[{i}]"), message));
            }
        }
        if let Some(r) = &self.recognition {
            for (name, v) in [
                ("lm_scale", r.lm_scale),
                ("acoustic_scale", r.acoustic_scale),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err((
                        format!("recognition.{name}"),
                        format!("{v}: must be positive"),
                    ));
                }
            }
        }
        Ok(())
    }

    fn validate(&self, path: &Path) -> Result<(), ModelError> {
        let invalid = |field: String, message: String| ModelError::Invalid {
            path: path.display().to_string(),
            field,
            message,
        };
        self.params.validate().map_err(|e| {
            let message = format!("{}, got {}", e.reason, e.value);
            invalid(format!("params.{}", e.name), message)
        })?;
        for (i, (w, _)) in self.lexicon.iter().enumerate() {
            parse_romaji(w).map_err(|e| invalid(format!("lexicon[{i}]"), e.to_string()))?;
        }
        for (l, c) in self.concepts.iter().enumerate() {
            if let Some(&(w, _)) = c.words.iter().find(|(w, _)| *w >= self.lexicon.len()) {
                return Err(invalid(
                    format!("concepts[{l}].words"),
                    format!("word {w} is not in the lexicon"),
                ));
            }
            if let Some(&(k, _)) = c.positions.iter().find(|(k, _)| *k >= self.positions.len()) {
                return Err(invalid(
                    format!("concepts[{l}].positions"),
                    format!("position distribution {k} does not exist"),
                ));
            }
        }
        if let Some((t, _)) = self
            .assignments
            .iter()
            .enumerate()
            .find(|(_, &(l, k))| l >= self.concepts.len() || k >= self.positions.len())
        {
            return Err(invalid(
                format!("assignments[{t}]"),
                "refers to a missing concept or position".into(),
            ));
        }
        self.check_counts()
            .and_then(|()| self.check_language_model())
            .map_err(|(field, message)| invalid(field, message))
    }

    /// Whether the concepts' and position distributions' counts are those of the
    /// assignments, every concept's image histogram has one length, and the position
    /// statistics are finite: `Err((field, message))` otherwise.
    fn check_counts(&self) -> Result<(), (String, String)> {
        let mut per_concept = vec![DetHashMap::<usize, u32>::default(); self.concepts.len()];
        let mut per_position = vec![0u32; self.positions.len()];
        for &(l, k) in &self.assignments {
            *per_concept[l].entry(k).or_default() += 1;
            per_position[k] += 1;
        }
        let dimensions = self.concepts.first().map_or(0, |c| c.image.len());
        for (l, (c, assigned)) in self.concepts.iter().zip(&per_concept).enumerate() {
            let events: u32 = assigned.values().sum();
            if c.n != events {
                let message = format!("{} events, but {events} assignments name concept {l}", c.n);
                return Err((format!("concepts[{l}].n"), message));
            }
            // (An entry counting 0 events is harmless.)
            let used: Vec<(usize, u32)> = c.positions.iter().copied().filter(|p| p.1 > 0).collect();
            let listed: DetHashMap<usize, u32> = used.iter().copied().collect();
            if listed != *assigned || listed.len() != used.len() {
                let message = "are not the assignments' position distributions of this concept";
                return Err((format!("concepts[{l}].positions"), message.into()));
            }
            if c.image.len() != dimensions {
                let message = format!("{} dimensions; concepts[0] has {dimensions}", c.image.len());
                return Err((format!("concepts[{l}].image"), message));
            }
        }
        for (k, (p, &assigned)) in self.positions.iter().zip(&per_position).enumerate() {
            if p.n != assigned {
                let message = format!(
                    "{} positions, but {assigned} assignments name distribution {k}",
                    p.n
                );
                return Err((format!("positions[{k}].n"), message));
            }
            if !scatter_fits_sum(p) {
                let message = "scatter is not the Σ x xᵀ of positions whose sum is sum";
                return Err((format!("positions[{k}].scatter"), message.into()));
            }
        }
        Ok(())
    }
}

/// Whether `stats` could be the statistics of `n` real positions: finite, and the
/// scatter about their mean, `Σ x xᵀ − s sᵀ / n`, positive semi-definite (to rounding);
/// without positions, zero.
fn scatter_fits_sum(stats: &PositionStats) -> bool {
    let [[a, b], [c, d]] = stats.scatter;
    let [sx, sy] = stats.sum;
    if ![a, b, c, d, sx, sy].iter().all(|v| v.is_finite()) || b != c {
        return false;
    }
    if stats.n == 0 {
        return [a, b, d, sx, sy].iter().all(|&v| v == 0.0);
    }
    let n = f64::from(stats.n);
    let (xx, xy, yy) = (a - sx * sx / n, b - sx * sy / n, d - sy * sy / n);
    let scale = a.abs().max(d.abs()).max(1.0);
    let tolerance = 1e-9 * scale;
    xx >= -tolerance && yy >= -tolerance && xx * yy - xy * xy >= -tolerance * scale
}

/// Writes `model` to `path` atomically.
pub fn write_model(path: &Path, model: &ModelFile) -> Result<(), FileError> {
    let text = serde_json::to_string_pretty(model)
        .map_err(|e| FileError::parse(path, 0, "model", e.to_string()))?;
    write_atomic(path, text.as_bytes())
}

/// Reads and checks a model file.
pub fn read_model(path: &Path) -> Result<ModelFile, ModelError> {
    parse_model(path, &read_text(path)?)
}

/// Parses and checks the text of a model file (read from `path`, which errors name).
pub fn parse_model(path: &Path, text: &str) -> Result<ModelFile, ModelError> {
    #[derive(Deserialize)]
    struct Version {
        format_version: u32,
    }
    let v: Version = serde_json::from_str(text)
        .map_err(|e| FileError::parse(path, e.line(), "model", e.to_string()))?;
    if v.format_version != MODEL_FORMAT_VERSION {
        return Err(ModelError::Version {
            path: path.display().to_string(),
            found: v.format_version,
        });
    }
    let model: ModelFile = serde_json::from_str(text)
        .map_err(|e| FileError::parse(path, e.line(), "model", e.to_string()))?;
    model.validate(path)?;
    Ok(model)
}
