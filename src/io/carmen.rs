//! CARMEN log files (`.clf`): reading FLASER, ODOM and ROBOTLASER1 messages, and
//! writing FLASER lines.
//!
//! - `FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_timestamp host logger_timestamp`
//! - `ODOM x y theta tv rv accel ipc_timestamp host logger_timestamp`
//! - `ROBOTLASER1 type start_angle fov resolution max_range accuracy remission_mode
//!   n r1..rn m e1..em laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv
//!   forward_safety side_safety turn_axis ipc_timestamp host logger_timestamp`
//!
//! Other messages (PARAM, SYNC, raw lasers, ...) and `#` comments are skipped.

use super::{Fields, FileError};
use crate::math::Pose2;
use crate::sensors::LaserGeometry;
use std::fmt::Write as _;
use std::path::Path;

/// One laser scan of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserScan {
    /// 1-based line in the log.
    pub line: usize,
    /// Ranges (m).
    pub ranges: Vec<f32>,
    /// Start angle and spacing, when the message carries them (ROBOTLASER1).
    pub geometry: Option<LaserGeometry>,
    /// Pose of the laser (as logged: raw odometry in most logs).
    pub laser_pose: Pose2,
    /// Odometry of the robot at the scan.
    pub odometry: Pose2,
    /// IPC timestamp (s), the key of ground-truth relations.
    pub timestamp: f64,
}

/// One odometry message.
#[derive(Debug, Clone, PartialEq)]
pub struct OdometryReading {
    /// 1-based line in the log.
    pub line: usize,
    /// The pose.
    pub pose: Pose2,
    /// IPC timestamp (s).
    pub timestamp: f64,
}

/// A message read from a log.
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// FLASER or ROBOTLASER1.
    Laser(LaserScan),
    /// ODOM.
    Odometry(OdometryReading),
}

/// Reads the log at `path`.
pub fn read_log(path: &Path) -> Result<Vec<Record>, FileError> {
    parse_log(path, &super::read_text(path)?)
}

/// Parses the text of a log; `path` names it in errors.
pub fn parse_log(path: &Path, text: &str) -> Result<Vec<Record>, FileError> {
    let mut out = Vec::new();
    let mut order = Order::default();
    for (k, line) in text.lines().enumerate() {
        if let Some(record) = parse_line(path, k + 1, line)? {
            order.check(path, &record)?;
            out.push(record);
        }
    }
    Ok(out)
}

/// The last time stamp of each kind of message read, and its line: a log's lasers (and
/// its odometry) must not go back in time.
#[derive(Debug, Default)]
struct Order {
    laser: Option<(f64, usize)>,
    odometry: Option<(f64, usize)>,
}

impl Order {
    /// Fails if `record` is stamped before the last message of its kind; else records it.
    fn check(&mut self, path: &Path, record: &Record) -> Result<(), FileError> {
        let (last, time, line) = match record {
            Record::Laser(l) => (&mut self.laser, l.timestamp, l.line),
            Record::Odometry(o) => (&mut self.odometry, o.timestamp, o.line),
        };
        if let Some((before, at)) = *last {
            if time < before {
                return Err(FileError::parse(
                    path,
                    line,
                    "ipc_timestamp",
                    format!("{time} goes back in time from {before} at line {at}"),
                ));
            }
        }
        *last = Some((time, line));
        Ok(())
    }
}

/// A log read leniently: the messages of its well-formed lines, and the error of each
/// malformed one.
#[derive(Debug)]
pub struct LenientLog {
    /// The messages read.
    pub records: Vec<Record>,
    /// The lines skipped, each with its error (`file:line: field: message`).
    pub skipped: Vec<FileError>,
}

/// Reads the log at `path`, skipping malformed lines instead of stopping at the first.
pub fn read_log_lenient(path: &Path) -> Result<LenientLog, FileError> {
    let text = super::read_text(path)?;
    let mut log = LenientLog {
        records: Vec::new(),
        skipped: Vec::new(),
    };
    let mut order = Order::default();
    for (k, line) in text.lines().enumerate() {
        let checked = parse_line(path, k + 1, line)
            .and_then(|r| r.map(|r| order.check(path, &r).map(|()| r)).transpose());
        match checked {
            Ok(record) => log.records.extend(record),
            Err(e) => log.skipped.push(e),
        }
    }
    Ok(log)
}

/// The message on line `number` of `path`, if it is one this reader knows.
fn parse_line(path: &Path, number: usize, line: &str) -> Result<Option<Record>, FileError> {
    let mut f = Fields::new(path, number, line);
    let Ok(kind) = f.word("message") else {
        return Ok(None);
    };
    Ok(Some(match kind {
        "FLASER" => Record::Laser(parse_flaser(f, number)?),
        "ROBOTLASER1" => Record::Laser(parse_robotlaser1(f, number)?),
        "ODOM" => Record::Odometry(parse_odom(f, number)?),
        _ => return Ok(None),
    }))
}

fn pose(f: &mut Fields, name: &str) -> Result<Pose2, FileError> {
    let x = f.real(&format!("{name}_x"))?;
    let y = f.real(&format!("{name}_y"))?;
    let theta = f.real(&format!("{name}_theta"))?;
    Ok(Pose2::new(x, y, theta))
}

fn ranges(f: &mut Fields) -> Result<Vec<f32>, FileError> {
    let n: usize = f.next("num_readings")?;
    let left = f.remaining();
    if n > left {
        let message =
            format!("{n} readings declared, but the line has only {left} fields after the count");
        return Err(f.error("num_readings", message));
    }
    // A range is a distance: finite and not negative (no return reads the maximum).
    (0..n)
        .map(|i| {
            let field = format!("range[{i}]");
            let r: f32 = f.next(&field)?;
            if !(r.is_finite() && r >= 0.0) {
                let message = format!("`{r}` is not a range (finite, zero or more metres)");
                return Err(f.error(&field, &message));
            }
            Ok(r)
        })
        .collect()
}

fn trailer(mut f: Fields) -> Result<f64, FileError> {
    let timestamp = f.real("ipc_timestamp")?;
    f.word("ipc_hostname")?;
    f.next::<f64>("logger_timestamp")?;
    f.end()?;
    Ok(timestamp)
}

fn parse_flaser(mut f: Fields, line: usize) -> Result<LaserScan, FileError> {
    let ranges = ranges(&mut f)?;
    let laser_pose = pose(&mut f, "laser")?;
    let odometry = pose(&mut f, "odom")?;
    let timestamp = trailer(f)?;
    Ok(LaserScan {
        line,
        ranges,
        geometry: None,
        laser_pose,
        odometry,
        timestamp,
    })
}

fn parse_robotlaser1(mut f: Fields, line: usize) -> Result<LaserScan, FileError> {
    f.next::<i64>("laser_type")?;
    let start_angle = f.next("start_angle")?;
    f.next::<f64>("field_of_view")?;
    let increment = f.next("angular_resolution")?;
    let max_range = f.next("maximum_range")?;
    f.next::<f64>("accuracy")?;
    f.next::<i64>("remission_mode")?;
    let ranges = ranges(&mut f)?;
    let m: usize = f.next("num_remissions")?;
    for i in 0..m {
        f.next::<f64>(&format!("remission[{i}]"))?;
    }
    let laser_pose = pose(&mut f, "laser_pose")?;
    let odometry = pose(&mut f, "robot_pose")?;
    for field in [
        "laser_tv",
        "laser_rv",
        "forward_safety_dist",
        "side_safety_dist",
        "turn_axis",
    ] {
        f.next::<f64>(field)?;
    }
    let timestamp = trailer(f)?;
    let geometry = Some(LaserGeometry {
        start_angle,
        increment,
        max_range,
    });
    Ok(LaserScan {
        line,
        ranges,
        geometry,
        laser_pose,
        odometry,
        timestamp,
    })
}

fn parse_odom(mut f: Fields, line: usize) -> Result<OdometryReading, FileError> {
    let pose = pose(&mut f, "odom")?;
    for field in ["tv", "rv", "accel"] {
        f.next::<f64>(field)?;
    }
    let timestamp = trailer(f)?;
    Ok(OdometryReading {
        line,
        pose,
        timestamp,
    })
}

/// Appends one FLASER line; the laser pose is the odometry, as in raw logs.
pub fn write_flaser(
    out: &mut String,
    ranges: &[f32],
    odometry: &Pose2,
    timestamp: f64,
    host: &str,
) {
    let _ = write!(out, "FLASER {}", ranges.len());
    for r in ranges {
        let _ = write!(out, " {r}");
    }
    let p = odometry;
    let _ = writeln!(
        out,
        " {x} {y} {t} {x} {y} {t} {timestamp} {host} {timestamp}",
        x = p.x,
        y = p.y,
        t = p.theta
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lenient_reading_keeps_good_lines_and_names_each_bad_one_by_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.clf");
        let good = "FLASER 2 1.0 1.1 0 0 0 0 0 0 1.0 h 1.0";
        let text =
            format!("{good}\nFLASER 2 1.0 x 0 0 0 0 0 0 2.0 h 2.0\n# note\n{good}\nODOM 1 2\n");
        std::fs::write(&path, text).unwrap();
        let log = read_log_lenient(&path).unwrap();
        assert_eq!(log.records.len(), 2);
        let lines: Vec<usize> = log
            .skipped
            .iter()
            .map(|e| match e {
                FileError::Parse { line, .. } => *line,
                other => panic!("{other}"),
            })
            .collect();
        assert_eq!(lines, vec![2, 5]);
        assert!(
            log.skipped[0].to_string().contains("log.clf:2: range[1]"),
            "{}",
            log.skipped[0]
        );
        // Read strictly, the first bad line stops the reading with the same error.
        assert_eq!(
            read_log(&path).unwrap_err().to_string(),
            log.skipped[0].to_string()
        );
    }

    #[test]
    fn reads_all_three_messages_and_skips_others() {
        let text = "# comment\nPARAM robot_front_laser_max 81.9\n\
            FLASER 3 1.5 2.0 81.91 1.0 2.0 0.5 1.1 2.1 0.6 100.25 host 0.1\n\
            ODOM 1.0 2.0 0.5 0.3 0.0 0.0 100.5 host 0.2\n\
            ROBOTLASER1 0 -1.57 3.14 1.57 80.0 0.01 0 3 1 2 3 0 0.1 0.2 0.3 0.4 0.5 0.6 0 0 0 0 0 101 host 0.3\n";
        let records = parse_log(Path::new("t.clf"), text).unwrap();
        assert_eq!(records.len(), 3);
        let Record::Laser(l) = &records[0] else {
            panic!()
        };
        assert_eq!(l.ranges, vec![1.5, 2.0, 81.91]);
        assert_eq!((l.odometry.x, l.timestamp, l.line), (1.1, 100.25, 3));
        let Record::Laser(r) = &records[2] else {
            panic!()
        };
        assert_eq!(r.geometry.unwrap().increment, 1.57);
        assert_eq!((r.odometry.x, r.laser_pose.theta), (0.4, 0.3));
    }

    #[test]
    fn negative_or_infinite_ranges_and_time_going_back_are_refused_by_line() {
        let scan = |ranges: &str, t: f64| format!("FLASER 2 {ranges} 0 0 0 0 0 0 {t} h {t}\n");
        let t = Path::new("t.clf");
        for bad in ["-5 1.0", "1.0 inf", "-inf 1.0"] {
            let e = parse_log(t, &scan(bad, 1.0)).unwrap_err().to_string();
            assert!(
                e.starts_with("t.clf:1: range[") && e.contains("is not a range"),
                "{e}"
            );
        }
        let back = format!(
            "{}{}{}",
            scan("1 1", 2.0),
            scan("1 1", 3.0),
            scan("1 1", 2.5)
        );
        let e = parse_log(t, &back).unwrap_err().to_string();
        assert_eq!(
            e,
            "t.clf:3: ipc_timestamp: 2.5 goes back in time from 3 at line 2"
        );
        // Read leniently, the line going back is skipped and the others kept.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.clf");
        std::fs::write(&path, format!("{back}{}", scan("1 1", 4.0))).unwrap();
        let log = read_log_lenient(&path).unwrap();
        assert_eq!((log.records.len(), log.skipped.len()), (3, 1));
    }

    #[test]
    fn malformed_line_names_line_and_field() {
        let text = "\nFLASER 2 1.0 x 0 0 0 0 0 0 1 h 1\n";
        let e = parse_log(Path::new("t.clf"), text).unwrap_err().to_string();
        assert!(e.starts_with("t.clf:2: range[1]: `x` is not"), "{e}");
        let e = parse_log(Path::new("t.clf"), "FLASER 2 1.0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(
                "t.clf:1: num_readings: 2 readings declared, but the line has only 1 fields"
            ),
            "{e}"
        );
        // Issue 27: a count beyond the line is named as the count, not as a later field.
        let line = "FLASER 1000000000 1.0 2.0 0 0 0 0 0 0 1 host 1\n";
        let e = parse_log(Path::new("t.clf"), line).unwrap_err().to_string();
        assert!(
            e.starts_with("t.clf:1: num_readings: 1000000000 readings declared"),
            "{e}"
        );
    }
}
