//! The MIT Killian Court log (`../shared/data/mit-killian`): the relation metric against
//! a computation written here from the files' text alone, and the filter's output on
//! one and on two threads.

use spcoslam::eval::relations::{parse_relations, score_relations, DEFAULT_TOLERANCE};
use spcoslam::experiment::slam::{FlaserLaser, ScanLog};
use spcoslam::math::Pose2;
use spcoslam::slam::{map_server_grid, run_scans, ParticleFilter, RunOutput, SlamParams};
use std::ops::ControlFlow;
use std::path::Path;

const LOG: &str = "../shared/data/mit-killian/mit-killian.clf";
const RELATIONS: &str = "../shared/data/mit-killian/mit-killian.relations";

/// A rigid motion as a 3 × 3 homogeneous matrix.
type Matrix = [[f64; 3]; 3];

fn matrix(x: f64, y: f64, theta: f64) -> Matrix {
    let (s, c) = theta.sin_cos();
    [[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]]
}

fn product(a: &Matrix, b: &Matrix) -> Matrix {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

/// The inverse of a rigid motion: `[Rᵀ, −Rᵀ t]`.
fn inverse(a: &Matrix) -> Matrix {
    let (c, s) = (a[0][0], a[1][0]);
    let (x, y) = (a[0][2], a[1][2]);
    [
        [c, s, -(c * x + s * y)],
        [-s, c, s * x - c * y],
        [0.0, 0.0, 1.0],
    ]
}

/// Per ROBOTLASER1 line: its time stamp and the robot's pose (the odometry), read from
/// the fields as the CARMEN format lays them out.
fn odometry_from_text(text: &str) -> Vec<(f64, Matrix)> {
    let mut out = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.first() != Some(&"ROBOTLASER1") {
            continue;
        }
        let ranges: usize = f[8].parse().unwrap();
        let remissions: usize = f[9 + ranges].parse().unwrap();
        let robot = 9 + ranges + 1 + remissions + 3;
        let value = |k: usize| f[k].parse::<f64>().unwrap();
        let time = value(f.len() - 3);
        out.push((
            time,
            matrix(value(robot), value(robot + 1), value(robot + 2)),
        ));
    }
    out
}

#[test]
fn the_relation_metric_on_killian_equals_a_computation_from_the_text() {
    let log = std::fs::read_to_string(LOG).expect("the Killian log is in ../shared");
    let relations_text = std::fs::read_to_string(RELATIONS).unwrap();
    let poses = odometry_from_text(&log);
    assert_eq!(poses.len(), 3873);

    // Independent: homogeneous matrices, exact look-up of each time within 1 ms.
    let mut errors = Vec::new();
    let mut times = Vec::new();
    for line in relations_text.lines() {
        let f: Vec<f64> = line
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let at = |t: f64| {
            let near = poses.iter().filter(|(s, _)| (s - t).abs() <= 1e-3);
            near.min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
        };
        let (Some((_, a)), Some((_, b))) = (at(f[0]), at(f[1])) else {
            continue;
        };
        let measured = product(&inverse(a), b);
        let error = product(&inverse(&matrix(f[2], f[3], f[7])), &measured);
        errors.push((
            error[0][2].hypot(error[1][2]),
            error[1][0].atan2(error[0][0]).abs().to_degrees(),
        ));
        times.push((f[0], f[1]));
    }
    let n = errors.len() as f64;
    let mean = |k: fn(&(f64, f64)) -> f64| errors.iter().map(k).sum::<f64>() / n;
    let (t_mean, r_mean) = (mean(|e| e.0), mean(|e| e.1));
    let sd = |k: fn(&(f64, f64)) -> f64, m: f64| {
        (errors.iter().map(|e| (k(e) - m).powi(2)).sum::<f64>() / n).sqrt()
    };

    let trajectory: Vec<(f64, Pose2)> = poses
        .iter()
        .map(|(t, m)| (*t, Pose2::new(m[0][2], m[1][2], m[1][0].atan2(m[0][0]))))
        .collect();
    let relations = parse_relations(Path::new(RELATIONS), &relations_text).unwrap();
    let score = score_relations(&trajectory, &relations, DEFAULT_TOLERANCE);
    assert_eq!(score.relations, errors.len());
    assert_eq!(
        score.relations, 658,
        "the README's count of relations on these scans"
    );
    assert_eq!(score.unmatched, relations.len() - 658);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    assert!(
        close(score.translation_mean, t_mean),
        "{} vs {t_mean}",
        score.translation_mean
    );
    assert!(close(score.translation_sd, sd(|e| e.0, t_mean)));
    assert!(
        close(score.rotation_mean, r_mean),
        "{} vs {r_mean}",
        score.rotation_mean
    );
    assert!(close(score.rotation_sd, sd(|e| e.1, r_mean)));

    // The median of the 658 errors is the 330th smallest (index round(657 / 2)); the
    // worst is the first relation of the largest error in the file's order.
    let mut sorted: Vec<f64> = errors.iter().map(|e| e.0).collect();
    sorted.sort_by(f64::total_cmp);
    assert!(close(score.translation_median, sorted[329]));
    let worst = (0..errors.len()).fold(0, |w, k| if errors[k].0 > errors[w].0 { k } else { w });
    assert!(close(score.translation_max, errors[worst].0));
    assert_eq!((score.worst_t1, score.worst_t2), times[worst]);
}

/// The filter with `params` over the first `scans` scans of the log.
fn filter_prefix(scans: usize, params: SlamParams) -> RunOutput {
    let flaser = FlaserLaser {
        fov_deg: 180.0,
        max_range: 80.0,
    };
    let (log, _) = ScanLog::read_log(Path::new(LOG), flaser, false).unwrap();
    let inputs = log.inputs();
    let filter = ParticleFilter::new(params, log.geometry, log.beams, log.laser, 1).unwrap();
    run_scans(filter, &inputs[..scans], &|_, _| ControlFlow::Continue(())).unwrap()
}

#[test]
fn a_killian_prefix_is_filtered_identically_on_one_and_two_threads() {
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    // As shipped, and without the odometry fits and the loop search.
    let unfitted = SlamParams::read(Path::new("params/no-loop-closure.toml")).unwrap();
    for params in [SlamParams::default(), unfitted] {
        let a = pool(1).install(|| filter_prefix(400, params));
        let b = pool(2).install(|| filter_prefix(400, params));
        assert!(a.stats.updates > 100, "{} updates", a.stats.updates);
        assert!(
            a.scan_poses == b.scan_poses,
            "paths differ between 1 and 2 threads"
        );
        assert!(a.online == b.online);
        assert_eq!(a.stats, b.stats);
        assert_eq!(a.stats.loop_searches > 0, params.loop_closure.enabled);
        let grid = |o: &RunOutput| map_server_grid(&o.map, 0.25).cells;
        assert!(grid(&a) == grid(&b), "maps differ between 1 and 2 threads");
    }
}
