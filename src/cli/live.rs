//! `run --rerun FILE.rrd` / `--rerun-connect` (cargo feature `rerun`): a live stream of a
//! run to the rerun viewer, on the `frame` timeline: the true pose at every frame; per
//! filter update the lidar scan (world/…) and every particle's pose; at each teaching
//! event the max-weight particle's map, its position distributions' 2σ ellipses and the
//! utterance as said, heard and segmented (`{method}/…`). The true map is logged once,
//! as static data.

use anyhow::{Context, Result};
use spcoslam::engine::{EngineParams, Method, UpdateView};
use spcoslam::render::ellipse;
use spcoslam::report::estimates;
use spcoslam::session::Session;
use spcoslam::speech::{ids_to_romaji, to_romaji};
use std::path::Path;

/// Where the stream goes.
pub fn open(file: Option<&Path>, connect: bool) -> Result<rerun::RecordingStream> {
    let builder = rerun::RecordingStreamBuilder::new("spcoslam");
    match file {
        Some(path) if !connect => builder
            .save(path)
            .with_context(|| format!("opening {} for the rerun stream", path.display())),
        _ => builder
            .connect_grpc()
            .context("connecting to a rerun viewer (start one with `rerun`)"),
    }
}

/// Occupied cells of a grid as points.
fn cells(points: impl Iterator<Item = [f64; 2]>) -> rerun::Points2D {
    rerun::Points2D::new(points.map(|[x, y]| (x as f32, y as f32))).with_radii([0.025])
}

/// The ground truth that does not change: the true map.
pub fn log_world(rec: &rerun::RecordingStream, session: &Session) -> Result<()> {
    let map = &session.truth.map;
    let g = map.geometry;
    let occupied = (0..g.height)
        .flat_map(|j| (0..g.width).map(move |i| (i, j)))
        .filter(|&(i, j)| *map.get(i, j))
        .map(|(i, j)| g.center_of(i, j));
    rec.log_static(
        "world/map",
        &cells(occupied).with_colors([rerun::Color::from_rgb(90, 90, 90)]),
    )?;
    Ok(())
}

/// One filter update of `method`; `from` is the first frame not logged yet, whose true
/// poses are logged up to this update's frame.
pub fn log_update(
    rec: &rerun::RecordingStream,
    session: &Session,
    method: Method,
    params: &EngineParams,
    view: &UpdateView<'_>,
    from: usize,
) -> Result<()> {
    let concepts = &params.concepts_for(method);
    for frame in from..=view.frame {
        rec.set_time_sequence("frame", frame as i64);
        let p = session.truth.poses[frame];
        rec.log(
            "world/robot",
            &rerun::Points2D::new([(p.x as f32, p.y as f32)])
                .with_radii([0.2])
                .with_colors([rerun::Color::from_rgb(0, 0, 0)]),
        )?;
    }
    let truth = session.truth.poses[view.frame];
    let o = &session.observations[view.frame];
    let lidar = session.meta.lidar;
    let hits = o.ranges.iter().enumerate().filter_map(|(k, &r)| {
        let r = f64::from(r);
        (r < lidar.max_range).then(|| {
            let a = truth.theta + lidar.min_angle() + k as f64 * lidar.increment();
            (
                (truth.x + r * a.cos()) as f32,
                (truth.y + r * a.sin()) as f32,
            )
        })
    });
    rec.log(
        "world/scan",
        &rerun::Points2D::new(hits)
            .with_radii([0.03])
            .with_colors([rerun::Color::from_rgb(230, 120, 0)]),
    )?;
    let name = method.name();
    let particles = view.filter.particles().iter();
    rec.log(
        format!("{name}/particles"),
        &rerun::Points2D::new(particles.map(|p| (p.pose.x as f32, p.pose.y as f32)))
            .with_radii([0.06])
            .with_colors([rerun::Color::from_rgb(30, 90, 220)]),
    )?;
    let Some(step) = view.step else {
        return Ok(());
    };
    let best = &view.filter.particles()[view.filter.best_index()];
    let grid = spcoslam::slam::map_server_grid(&best.map, params.slam.occupied_threshold);
    let g = grid.geometry;
    let occupied = (0..g.height)
        .flat_map(|j| (0..g.width).map(move |i| (i, j)))
        .filter(|&(i, j)| *grid.get(i, j) == spcoslam::io::map_server::OCCUPIED)
        .map(|(i, j)| g.center_of(i, j));
    rec.log(format!("{name}/map"), &cells(occupied))?;
    let learner = view.best_learner;
    let model = learner.segmenter.model();
    let vocabulary = model.known_words().count();
    let e = estimates(&learner.concepts, concepts, vocabulary, &|w| {
        ids_to_romaji(model.spelling(w))
    });
    let strips: Vec<Vec<(f32, f32)>> = e
        .positions
        .iter()
        .filter_map(|p| {
            let points = ellipse(p.mean, p.covariance?, 48).into_iter();
            Some(points.map(|[x, y]| (x as f32, y as f32)).collect())
        })
        .collect();
    rec.log(
        format!("{name}/ellipses"),
        &rerun::LineStrips2D::new(strips.into_iter().map(rerun::LineStrip2D::from_iter)),
    )?;
    let t = step.step - 1;
    let said = session
        .truth
        .utterances
        .get(t)
        .map_or_else(String::new, |u| u.spoken.phrase_words.join(" "));
    let heard = session
        .teachings()
        .nth(t)
        .map_or_else(String::new, |h| to_romaji(&h.lattice.best_path()));
    let segmented: Vec<String> = learner
        .segmenter
        .words(t)
        .iter()
        .map(|w| ids_to_romaji(w))
        .collect();
    rec.log(
        format!("{name}/utterances"),
        &rerun::TextLog::new(format!(
            "step {}: said \"{said}\", heard \"{heard}\", segmented {}",
            step.step,
            segmented.join(" | ")
        )),
    )?;
    Ok(())
}
