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

/// How far from 1 a quaternion's norm may be (files written with few decimals).
const QUATERNION_TOLERANCE: f64 = 0.01;

/// Parses a TUM file's text into `(timestamp, pose)` pairs (the yaw of each quaternion).
pub fn parse_trajectory(path: &Path, text: &str) -> Result<Vec<(f64, Pose2)>, FileError> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let mut f = Fields::new(path, k + 1, line);
        let t: f64 = f.real("timestamp")?;
        let x: f64 = f.real("tx")?;
        let y: f64 = f.real("ty")?;
        let _z: f64 = f.real("tz")?;
        let qx: f64 = f.real("qx")?;
        let qy: f64 = f.real("qy")?;
        let qz: f64 = f.real("qz")?;
        let qw: f64 = f.real("qw")?;
        f.end()?;
        let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
        if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
            let message =
                format!("({qx}, {qy}, {qz}, {qw}) is not a unit quaternion (norm {norm})");
            return Err(FileError::parse(path, k + 1, "qx qy qz qw", message));
        }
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

    #[test]
    fn non_unit_quaternions_and_non_finite_numbers_are_refused_by_line() {
        let path = Path::new("t.tum");
        let text = "# header\n0.0 1 2 0 0 0 0 1\n0.2 1 2 0 0 0 0 0\n";
        let e = parse_trajectory(path, text).unwrap_err().to_string();
        assert!(
            e.contains("t.tum:3: qx qy qz qw: (0, 0, 0, 0) is not a unit quaternion"),
            "{e}"
        );
        let e = parse_trajectory(path, "nan 1 2 0 0 0 0 1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t.tum:1: timestamp: `NaN` is not a finite number"),
            "{e}"
        );
        // Four decimals, as some tools write, are a unit quaternion.
        let rounded = parse_trajectory(path, "0 0 0 0 0 0 0.7071 0.7071\n").unwrap();
        assert!((rounded[0].1.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-4);
    }
}
