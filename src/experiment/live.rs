//! `run --rerun FILE.rrd` / `--rerun-connect` (cargo feature `rerun`): a live stream of a
//! run to the rerun viewer, on the `frame` timeline: the true pose at every frame; per
//! filter update the lidar scan (world/…) and every particle's pose; at each teaching
//! event the max-weight particle's map, its position distributions' 2σ ellipses and the
//! utterance as said, heard and segmented (`{method}/…`). The true map is logged once,
//! as static data.

use super::{ExperimentError, Observer};
use crate::engine::{EngineParams, Method, UpdateView};
use crate::io::map_server::OCCUPIED;
use crate::render::ellipse;
use crate::report::estimates;
use crate::session::Session;
use crate::slam::map_server_grid;
use crate::speech::{ids_to_romaji, to_romaji};
use std::path::Path;
use std::sync::{Mutex, OnceLock};

/// Where the stream goes.
fn open(file: Option<&Path>, connect: bool) -> Result<rerun::RecordingStream, ExperimentError> {
    let builder = rerun::RecordingStreamBuilder::new("spcoslam");
    match file {
        Some(path) if !connect => builder.save(path).map_err(|e| {
            stream_error(
                &format!("opening {} for the rerun stream", path.display()),
                e,
            )
        }),
        _ => builder
            .connect_grpc()
            .map_err(|e| stream_error("connecting to a rerun viewer (start one with `rerun`)", e)),
    }
}

/// A stream error of `what`.
fn stream_error(what: &str, e: impl std::fmt::Display) -> ExperimentError {
    ExperimentError::Stream(format!("{what}: {e}"))
}

/// Logs `data` at `path`.
fn put<A: rerun::AsComponents + ?Sized>(
    rec: &rerun::RecordingStream,
    path: impl Into<String>,
    data: &A,
) -> Result<(), ExperimentError> {
    let path = path.into();
    rec.log(path.as_str(), data)
        .map_err(|e| stream_error(&format!("logging {path}"), e))
}

/// Logs `data` at `path` as static (timeless) data.
fn put_static<A: rerun::AsComponents + ?Sized>(
    rec: &rerun::RecordingStream,
    path: &str,
    data: &A,
) -> Result<(), ExperimentError> {
    rec.log_static(path, data)
        .map_err(|e| stream_error(&format!("logging {path}"), e))
}

/// Occupied cells of a grid as points.
fn cells(points: impl Iterator<Item = [f64; 2]>) -> rerun::Points2D {
    rerun::Points2D::new(points.map(|[x, y]| (x as f32, y as f32))).with_radii([0.025])
}

/// The ground truth that does not change: the true map.
fn log_world(rec: &rerun::RecordingStream, session: &Session) -> Result<(), ExperimentError> {
    let map = &session.truth.map;
    let g = map.geometry;
    let occupied = (0..g.height)
        .flat_map(|j| (0..g.width).map(move |i| (i, j)))
        .filter(|&(i, j)| *map.get(i, j))
        .map(|(i, j)| g.center_of(i, j));
    put_static(
        rec,
        "world/map",
        &cells(occupied).with_colors([rerun::Color::from_rgb(90, 90, 90)]),
    )?;
    Ok(())
}

/// One filter update of `method`; `from` is the first frame not logged yet, whose true
/// poses are logged up to this update's frame.
fn log_update(
    rec: &rerun::RecordingStream,
    session: &Session,
    method: Method,
    params: &EngineParams,
    view: &UpdateView<'_>,
    from: usize,
) -> Result<(), ExperimentError> {
    let concepts = &params.concepts_for(method);
    for frame in from..=view.frame {
        rec.set_time_sequence("frame", frame as i64);
        let p = session.truth.poses[frame];
        put(
            rec,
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
    put(
        rec,
        "world/scan",
        &rerun::Points2D::new(hits)
            .with_radii([0.03])
            .with_colors([rerun::Color::from_rgb(230, 120, 0)]),
    )?;
    let name = method.name();
    let particles = view.filter.particles().iter();
    put(
        rec,
        format!("{name}/particles"),
        &rerun::Points2D::new(particles.map(|p| (p.pose.x as f32, p.pose.y as f32)))
            .with_radii([0.06])
            .with_colors([rerun::Color::from_rgb(30, 90, 220)]),
    )?;
    let Some(step) = view.step else {
        return Ok(());
    };
    let best = &view.filter.particles()[view.filter.best_index()];
    let grid = map_server_grid(&best.map, params.slam.occupied_threshold);
    let g = grid.geometry;
    let occupied = (0..g.height)
        .flat_map(|j| (0..g.width).map(move |i| (i, j)))
        .filter(|&(i, j)| *grid.get(i, j) == OCCUPIED)
        .map(|(i, j)| g.center_of(i, j));
    put(rec, format!("{name}/map"), &cells(occupied))?;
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
    put(
        rec,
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
    put(
        rec,
        format!("{name}/utterances"),
        &rerun::TextLog::new(format!(
            "step {}: said \"{said}\", heard \"{heard}\", segmented {}",
            step.step,
            segmented.join(" | ")
        )),
    )?;
    Ok(())
}

/// An [`Observer`] that streams every filter update to rerun, passing progress and
/// notes on to `inner`.
struct Live<'a> {
    inner: &'a dyn Observer,
    rec: rerun::RecordingStream,
    session: &'a Session,
    /// Per method, the first frame whose true pose is not logged yet.
    next: Mutex<(Method, usize)>,
    failed: OnceLock<ExperimentError>,
}

impl Observer for Live<'_> {
    fn progress(&self, method: Method, done: usize, total: usize) {
        self.inner.progress(method, done, total);
    }

    fn note(&self, line: &str) {
        self.inner.note(line);
    }

    fn stopped(&self) -> bool {
        self.inner.stopped()
    }

    fn update(&self, method: Method, params: &EngineParams, view: &UpdateView<'_>) {
        let mut next = self.next.lock().unwrap_or_else(|e| e.into_inner());
        let from = if next.0 == method { next.1 } else { 0 };
        *next = (method, view.frame + 1);
        if let Err(e) = log_update(&self.rec, self.session, method, params, view, from) {
            let _ = self.failed.set(e);
        }
    }
}

/// Runs `work` with `inner`, or, if a stream is asked for (`file` or `connect`), with an
/// observer that also streams `session` and every filter update to rerun.
pub fn streamed<T>(
    file: Option<&Path>,
    connect: bool,
    session: &Session,
    inner: &dyn Observer,
    work: impl FnOnce(&dyn Observer) -> Result<T, ExperimentError>,
) -> Result<T, ExperimentError> {
    if file.is_none() && !connect {
        return work(inner);
    }
    let rec = open(file, connect)?;
    log_world(&rec, session)?;
    let live = Live {
        inner,
        rec,
        session,
        next: Mutex::new((Method::A, 0)),
        failed: OnceLock::new(),
    };
    let result = work(&live)?;
    if let Some(e) = live.failed.into_inner() {
        inner.note(&format!("warning: the rerun stream stopped: {e}"));
    }
    live.rec
        .flush_blocking()
        .map_err(|e| stream_error("flushing the rerun stream", e))?;
    Ok(result)
}
