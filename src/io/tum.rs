//! TUM trajectory files: `timestamp tx ty tz qx qy qz qw` per line (Sturm et al. 2012),
//! written for planar poses (z = 0, rotation about z).

use super::{Fields, FileError};
use crate::math::Pose2;
use std::fmt::Write as _;
use std::path::Path;

/// The text of a TUM file with one line per `(timestamp, pose)`.
pub fn format_trajectory(poses: impl IntoIterator<Item = (f64, Pose2)>) -> String {
    let mut out = String::from("# timestamp tx ty tz qx qy qz qw\n");
    for (t, p) in poses {
        let [qx, qy, qz, qw] = p.quaternion();
        let _ = writeln!(out, "{t} {} {} 0 {qx} {qy} {qz} {qw}", p.x, p.y);
    }
    out
}

/// Parses a TUM file's text into `(timestamp, pose)` pairs (the yaw of each quaternion).
pub fn parse_trajectory(path: &Path, text: &str) -> Result<Vec<(f64, Pose2)>, FileError> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let mut f = Fields::new(path, k + 1, line);
        let t: f64 = f.next("timestamp")?;
        let x: f64 = f.next("tx")?;
        let y: f64 = f.next("ty")?;
        let _z: f64 = f.next("tz")?;
        let qx: f64 = f.next("qx")?;
        let qy: f64 = f.next("qy")?;
        let qz: f64 = f.next("qz")?;
        let qw: f64 = f.next("qw")?;
        f.end()?;
        let yaw = (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz));
        out.push((t, Pose2::new(x, y, yaw)));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_planar_poses() {
        let poses = vec![
            (0.0, Pose2::new(1.0, -2.0, 3.0)),
            (0.2, Pose2::new(0.5, 0.25, -1.2)),
        ];
        let back = parse_trajectory(Path::new("t.tum"), &format_trajectory(poses.clone())).unwrap();
        for ((t, p), (u, q)) in poses.iter().zip(&back) {
            assert_eq!((t, p.x, p.y), (u, q.x, q.y));
            assert!((p.theta - q.theta).abs() < 1e-12);
        }
    }
}
