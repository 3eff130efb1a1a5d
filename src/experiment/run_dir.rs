//! A run directory: every method learned from one session, and everything written of it
//! — per method `steps.csv`, `model.json`, `scorecard.json`, `map.png` (and snapshots),
//! `trajectory.tum`, `map.pgm` + `map.yaml`, `particles.jsonl`, `labels.json`; beside them `truth.json`, `scorecard.txt`,
//! `slam.toml` and `report.html`.

use super::learn::{check_snapshots, learn_and_score, truth_card, Scored};
use super::{ExperimentError, Observer};
use crate::engine::{EngineParams, Learned, Method};
use crate::eval::labels::{EventLabel, LabelsFile, LABELS_FORMAT_VERSION};
use crate::eval::learning::Scorecard;
use crate::io::{map_server, tum, write_atomic, FileError};
use crate::render::{render_concepts, Canvas};
use crate::report::{
    html_report, scorecard_table, steps_csv, write_model, MethodReport, ModelFile, Recognition,
};
use crate::session::Session;
use crate::slam::{map_server_grid, OccupancyMap, SlamParams};
use crate::speech::ids_to_romaji;
use std::path::Path;

/// Pixels per metre of `map.png`.
const MAP_SCALE: f64 = 25.0;

/// Learns `session` with every one of `methods` and writes every output under `out` (a
/// directory that exists); returns the scorecard table, which is also `scorecard.txt`.
pub fn learn_into(
    session: &Session,
    methods: &[Method],
    params: &EngineParams,
    out: &Path,
    observer: &dyn Observer,
) -> Result<String, ExperimentError> {
    check_snapshots(session.meta.steps, &params.snapshots)?;
    let learn = &mut |method| learn_and_score(session, method, params, observer);
    write_run(session, methods, params, out, observer, learn)
}

/// Writes the run directory of `methods` on `session` under `out`, each method's
/// results from `learn` (learning now, or scoring what was learned in the loop);
/// returns the scorecard table.
pub fn write_run(
    session: &Session,
    methods: &[Method],
    params: &EngineParams,
    out: &Path,
    observer: &dyn Observer,
    learn: &mut dyn FnMut(Method) -> Result<Scored, ExperimentError>,
) -> Result<String, ExperimentError> {
    let mut cards = Vec::new();
    let mut pages = Vec::new();
    for &method in methods {
        let scored = learn(method)?;
        let dir = out.join(method.name());
        std::fs::create_dir_all(&dir).map_err(|e| FileError::io(&dir, e))?;
        pages.push(write_method(
            session, method, params, &scored, &dir, observer,
        )?);
        let (learned, card) = (&scored.learned, &scored.card);
        observer.note(&format!(
            "{method}: learned in {:.1} s, NMI(C) {:.3} NMI(i) {:.3} PRR {:.2}",
            learned.seconds, card.best.nmi_c, card.best.nmi_i, card.prr
        ));
        cards.push(scored.card);
    }
    let truth = truth_card(session, params)?;
    write_json(&out.join("truth.json"), &truth)?;
    let table = scorecard_table(&[cards.as_slice(), &[truth]].concat());
    write_atomic(&out.join("scorecard.txt"), table.as_bytes())?;
    write_slam_params(&params.slam, out)?;
    let reports: Vec<MethodReport> = cards
        .iter()
        .zip(pages)
        .map(|(card, page)| MethodReport {
            card,
            map_png: page.map_png,
            snapshots: page.snapshots,
            words: page.words,
            labels: page.labels,
        })
        .collect();
    write_atomic(
        &out.join("report.html"),
        html_report(session, &reports).as_bytes(),
    )?;
    Ok(table)
}

/// The `model.json` of `method`'s max-weight particle, with the scorecard's
/// recognition settings (`params`' seed and scales, the particle's evaluation stream).
pub fn model_file(learned: &Learned, method: Method, params: &EngineParams) -> ModelFile {
    let best = &learned.learners[learned.best];
    ModelFile {
        recognition: Some(Recognition {
            seed: params.seed,
            stream: learned.best as u64,
            lm_scale: params.lexicon.scales.lm,
            acoustic_scale: params.lexicon.scales.acoustic,
        }),
        ..ModelFile::new(best, method, &params.concepts_for(method))
    }
}

/// What the report shows of one method but its scorecard ([`MethodReport`]).
struct Page {
    map_png: Vec<u8>,
    snapshots: Vec<(usize, Vec<u8>)>,
    words: Vec<Vec<String>>,
    labels: Vec<(usize, usize)>,
}

/// Writes one method's outputs into `dir`; returns its page of the report.
fn write_method(
    session: &Session,
    method: Method,
    params: &EngineParams,
    scored: &Scored,
    dir: &Path,
    observer: &dyn Observer,
) -> Result<Page, ExperimentError> {
    let Scored {
        learned,
        card,
        steps,
    } = scored;
    write_atomic(&dir.join("steps.csv"), steps_csv(steps).as_bytes())?;
    let concepts = params.concepts_for(method);
    let model = model_file(learned, method, params);
    write_model(&dir.join("model.json"), &model)?;
    let best = &learned.learners[learned.best];
    let frames = session.truth.poses.len();
    let drives: Vec<(Vec<[f64; 2]>, bool)> = card
        .drives
        .iter()
        .map(|d| (d.path.clone(), d.success))
        .collect();
    let picture = draw_map(
        session,
        &learned.map,
        &model,
        params.slam.occupied_threshold,
        frames,
        &drives,
    );
    picture.save_png(&dir.join("map.png"))?;
    write_path_and_map(session, learned, params, dir)?;
    write_atomic(
        &dir.join("particles.jsonl"),
        particles_jsonl(learned).as_bytes(),
    )?;
    if method == Method::D && !params.snapshots.is_empty() {
        observer.note("D: no snapshots (a batch method learns at the end, with no state before)");
    }
    let mut snapshots = Vec::new();
    for s in &learned.snapshots {
        let model = ModelFile::new(&s.learner, method, &concepts);
        let frame = session.truth.events.get(s.step - 1).map_or(0, |e| e.frame);
        let picture = draw_map(
            session,
            &s.map,
            &model,
            params.slam.occupied_threshold,
            frame + 1,
            &[],
        );
        let name = format!("map-step{:03}.png", s.step);
        picture.save_png(&dir.join(&name))?;
        snapshots.push((s.step, png(&picture, &name)?));
    }
    write_json(&dir.join("scorecard.json"), card)?;
    write_json(&dir.join("labels.json"), &labels_of(best, card))?;
    let words = (0..best.segmenter.segmentations().len())
        .map(|t| {
            let words = best.segmenter.words(t);
            words.iter().map(|w| ids_to_romaji(w)).collect()
        })
        .collect();
    Ok(Page {
        map_png: png(&picture, "map.png")?,
        snapshots,
        words,
        labels: best.concepts.assignments.clone(),
    })
}

/// What `learner` (the max-weight particle) made of the session, with the scorecard's
/// answers, as a labels file that `eval labels` scores.
pub fn labels_of(learner: &crate::engine::Learner, card: &Scorecard) -> LabelsFile {
    let events = learner.concepts.assignments.iter().enumerate();
    let words = |t: usize| {
        learner
            .segmenter
            .words(t)
            .iter()
            .map(|w| ids_to_romaji(w))
            .collect()
    };
    LabelsFile {
        format_version: LABELS_FORMAT_VERSION,
        events: events
            .map(|(t, &(concept, position))| EventLabel {
                concept,
                position,
                words: Some(words(t)),
            })
            .collect(),
        names: learner.concept_names(),
        answers: Some(card.queries.iter().map(|q| q.answer).collect()),
    }
}

/// The final particles, one JSON object per line: `particle` (its slot), `weight`
/// (normalised) and `labels` (`[C_t, i_t]` per teaching event) — what the scorecard's
/// `mean` block averages.
fn particles_jsonl(learned: &Learned) -> String {
    let particles = learned.learners.iter().zip(&learned.weights).enumerate();
    particles
        .map(|(r, (learner, weight))| {
            let labels = &learner.concepts.assignments;
            let line = serde_json::json!({"particle": r, "weight": weight, "labels": labels});
            format!("{line}\n")
        })
        .collect()
}

/// The learned `map` (its cells occupied above `occupied_threshold`) with the position
/// distributions of `model`, the true tour of the first `frames` frames faint underneath
/// and the `drives` after learning over it.
pub(super) fn draw_map(
    session: &Session,
    map: &OccupancyMap,
    model: &ModelFile,
    occupied_threshold: f64,
    frames: usize,
    drives: &[(Vec<[f64; 2]>, bool)],
) -> Canvas {
    let grid = map_server_grid(map, occupied_threshold);
    let tour: Vec<[f64; 2]> = session.truth.poses[..frames.min(session.truth.poses.len())]
        .iter()
        .step_by(5)
        .map(|p| [p.x, p.y])
        .collect();
    render_concepts(&grid, &model.estimates, &tour, drives, MAP_SCALE)
}

/// `picture` as PNG bytes; `name` says which in an error.
fn png(picture: &Canvas, name: &str) -> Result<Vec<u8>, ExperimentError> {
    picture
        .to_png()
        .map_err(|e| ExperimentError::encode(name, e))
}

/// Writes the max-weight particle's path at the filter updates as `trajectory.tum`
/// (timestamped as the session's `truth/poses.tum`, so that standard tools can pair and
/// score them) and its map as `map.pgm` + `map.yaml` (map_server format) into `dir`.
fn write_path_and_map(
    session: &Session,
    learned: &Learned,
    params: &EngineParams,
    dir: &Path,
) -> Result<(), FileError> {
    let poses = learned
        .path
        .iter()
        .map(|&(frame, pose)| (session.observations[frame].time, pose));
    write_atomic(
        &dir.join("trajectory.tum"),
        tum::format_trajectory(poses).as_bytes(),
    )?;
    let grid = map_server_grid(&learned.map, params.slam.occupied_threshold);
    write_atomic(&dir.join("map.pgm"), &map_server::pgm(&grid))?;
    write_atomic(
        &dir.join("map.yaml"),
        map_server::yaml(&grid, "map.pgm").as_bytes(),
    )
}

/// Writes the learner's SLAM filter parameters to `out/slam.toml`, in the form
/// `--slam-params` reads, so that a run can be repeated with them.
pub fn write_slam_params(slam: &SlamParams, out: &Path) -> Result<(), ExperimentError> {
    let params = toml::to_string(slam).map_err(|e| ExperimentError::encode("slam.toml", e))?;
    let text = format!(
        "# The SLAM filter parameters these results were learned with (`--slam-params`\n# reads this file).\n{params}"
    );
    write_atomic(&out.join("slam.toml"), text.as_bytes())?;
    Ok(())
}

/// Writes `value` as pretty JSON to `path`.
pub(crate) fn write_json(
    path: &Path,
    value: &impl serde::Serialize,
) -> Result<(), ExperimentError> {
    let name = path.display().to_string();
    let json =
        serde_json::to_string_pretty(value).map_err(|e| ExperimentError::encode(&name, e))?;
    write_atomic(path, json.as_bytes())?;
    Ok(())
}
