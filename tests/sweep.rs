//! Issue 6: `sweep` shards and `merge` give the same table as one sweep; `run`, `ask`
//! and bad method names from the command line.

mod common;

use common::{bin, ok};
use std::path::Path;
use std::process::Command;

fn scenario(dir: &Path) -> std::path::PathBuf {
    common::office_scenario_file(dir, "small.toml", "seed = 3\nsteps = 6\n")
}

/// `run` of method A with 3 particles, quietly.
const SMALL_RUN: [&str; 6] = ["run", "--method", "A", "--particles", "3", "--quiet"];

#[test]
fn two_shards_merge_into_the_table_of_one_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario(tmp.path());
    let sweep_with = |out: &str, shard: Option<&str>, more: &[&str]| {
        let mut c = bin();
        c.args([
            "sweep",
            "--trials",
            "2",
            "--methods",
            "C",
            "--particles",
            "3",
            "--scenario",
        ])
        .arg(&s)
        .arg("--out")
        .arg(tmp.path().join(out))
        .args(more);
        if let Some(sh) = shard {
            c.args(["--shard", sh]);
        }
        c.output().unwrap()
    };
    let sweep = |out: &str, shard: Option<&str>| {
        let out = sweep_with(out, shard, &[]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    sweep("whole", None);
    // `run --seed N` is the sweep's trial of seed N (here trial 1, seed 3 + 1).
    let single = tmp.path().join("single");
    ok(bin()
        .args(["run", "--method", "C", "--particles", "3", "--quiet"])
        .args(["--seed", "4", "--scenario"])
        .arg(&s)
        .arg("--out")
        .arg(&single));
    let json = |path: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    let untimed = |mut card: serde_json::Value| {
        card.as_object_mut().unwrap().remove("seconds");
        card
    };
    let trial = json(&tmp.path().join("whole/trials/trial-001.json"));
    assert_eq!(trial["seed"], 4);
    assert_eq!(
        untimed(json(&single.join("C/scorecard.json"))),
        untimed(trial["methods"][0][0].clone())
    );
    sweep("a", Some("1/2"));
    sweep("b", Some("2/2"));
    let merged = tmp.path().join("merged");
    ok(bin()
        .arg("merge")
        .arg(tmp.path().join("a"))
        .arg(tmp.path().join("b"))
        .arg("--out")
        .arg(&merged));
    let table = |dir: &Path| std::fs::read_to_string(dir.join("table.txt")).unwrap();
    // Wall times differ between runs: compare every column but the last.
    let strip = |t: String| -> Vec<String> {
        t.lines()
            .map(|l| l.rsplit_once(' ').map_or(l, |x| x.0).to_string())
            .collect()
    };
    let whole = table(&tmp.path().join("whole"));
    assert!(whole.lines().nth(1).unwrap().starts_with("C"));
    assert!(whole.lines().nth(1).unwrap().contains(" 2 "));
    assert_eq!(strip(whole.clone()), strip(table(&merged)));
    // A sweep extended from one trial to two keeps its first and gives the same table;
    // a shorter sweep into it tables its own trials only.
    let grown = tmp.path().join("grown");
    let sweep_of = |trials: &str| {
        ok(bin()
            .args(["sweep", "--trials", trials, "--methods", "C"])
            .args(["--particles", "3", "--scenario"])
            .arg(&s)
            .arg("--out")
            .arg(&grown))
    };
    sweep_of("1");
    let one = table(&grown);
    sweep_of("2");
    assert_eq!(strip(table(&grown)), strip(whole.clone()));
    sweep_of("1");
    assert_eq!(strip(table(&grown)), strip(one));
    let curves = std::fs::read_to_string(merged.join("curves.csv")).unwrap();
    assert_eq!(curves.lines().count(), 1 + 6);
    let png = std::fs::read(merged.join("curves.png")).unwrap();
    assert!(png::Decoder::new(std::io::Cursor::new(png))
        .read_info()
        .is_ok());
    let merge = |a: &str, b: &str, out: &str| {
        let (a, b, out) = (tmp.path().join(a), tmp.path().join(b), tmp.path().join(out));
        bin()
            .arg("merge")
            .arg(a)
            .arg(b)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap()
    };
    // Merging a shard twice is refused, and so is merging into a directory of other
    // files, or into an input (here a shard's trials folder); into a sweep directory
    // is fine.
    assert!(!merge("a", "whole", "bad").status.success());
    std::fs::create_dir_all(tmp.path().join("other")).unwrap();
    std::fs::write(tmp.path().join("other/notes.txt"), "mine").unwrap();
    for (out, says) in [
        ("other", "holds files but no sweep table"),
        ("a/trials", "lies inside the input"),
    ] {
        let refused = merge("a", "b", out);
        let err = String::from_utf8_lossy(&refused.stderr);
        assert!(!refused.status.success() && err.contains(says), "{err}");
    }
    assert!(merge("a", "b", "whole").status.success());

    // Each trial records its setup; a shard run otherwise (here another lag) is
    // refused by merge, naming the difference, and so is a sweep into a directory
    // whose kept trials were run otherwise.
    let other = sweep_with("c", Some("2/2"), &["--lag", "4"]);
    assert!(other.status.success());
    let mixed = merge("a", "c", "mixed");
    let err = String::from_utf8_lossy(&mixed.stderr);
    let says = "run with lag = 4, not 10 as";
    assert!(!mixed.status.success() && err.contains(says), "{err}");
    assert!(!tmp.path().join("mixed/table.txt").exists());
    let kept = sweep_with("a", Some("1/2"), &["--acoustic-scale", "2"]);
    let err = String::from_utf8_lossy(&kept.stderr);
    let says = "kept trial was run with acoustic_scale = 1, not 2 as now";
    assert!(!kept.status.success() && err.contains(says), "{err}");

    // `--nav-steps`: the trial drives at step 3 too; its SR and SPL there are in the
    // trial's step record and the curves, and a shard driven otherwise does not merge.
    let driven = sweep_with("d", Some("2/2"), &["--nav-steps", "3"]);
    assert!(driven.status.success());
    let trial = json(&tmp.path().join("d/trials/trial-001.json"));
    let (card, steps) = (&trial["methods"][0][0], &trial["methods"][0][1]);
    let at = &card["navigation_at"][0];
    assert_eq!(at["step"], 3);
    let record = steps
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["step"] == 3)
        .unwrap();
    assert_eq!(record["nav_sr"], at["scores"]["success_rate"]);
    assert_eq!(record["nav_spl"], at["scores"]["spl"]);
    let curves = std::fs::read_to_string(tmp.path().join("d/curves.csv")).unwrap();
    let header: Vec<&str> = curves.lines().next().unwrap().split(',').collect();
    let sr = header.iter().position(|h| *h == "nav_sr_mean").unwrap();
    let row = curves.lines().find(|l| l.starts_with("C,3,")).unwrap();
    let value: f64 = row.split(',').nth(sr).unwrap().parse().unwrap();
    assert_eq!(value, at["scores"]["success_rate"].as_f64().unwrap());
    let mixed = merge("a", "d", "mixed");
    let err = String::from_utf8_lossy(&mixed.stderr);
    assert!(
        !mixed.status.success() && err.contains("nav_steps"),
        "{err}"
    );
}

#[test]
fn run_writes_a_model_that_ask_answers_from_and_bad_names_are_explained() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario(tmp.path());
    let out = tmp.path().join("run");
    let table = ok(bin()
        .args(SMALL_RUN)
        .args(["--keep-session", "--snapshots", "3,5", "--nav-steps", "4"])
        .arg("--scenario")
        .arg(&s)
        .arg("--out")
        .arg(&out));
    assert!(table.contains("NMI(C)") && table.lines().nth(1).unwrap().starts_with("A "));
    assert!(out.join("A/model.json").exists() && out.join("A/steps.csv").exists());
    let png = std::fs::read(out.join("A/map.png")).unwrap();
    let info = png::Decoder::new(std::io::Cursor::new(png))
        .read_info()
        .unwrap()
        .info()
        .clone();
    assert!(
        info.width > 100 && info.height > 100,
        "{}x{}",
        info.width,
        info.height
    );
    // Snapshots at the chosen steps: pictures of the same map frame.
    for step in [3, 5] {
        let png = std::fs::read(out.join(format!("A/map-step{step:03}.png"))).unwrap();
        let snapshot = png::Decoder::new(std::io::Cursor::new(png))
            .read_info()
            .unwrap()
            .info()
            .clone();
        assert!(snapshot.width > 100 && snapshot.height > 100, "step {step}");
    }
    assert!(!out.join("A/map-step002.png").exists());
    // The saved model re-scored from its file agrees with the run's scorecard.
    let card: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("A/scorecard.json")).unwrap())
            .unwrap();
    let scored = ok(bin()
        .args(["eval", "model", "--session"])
        .arg(out.join("session"))
        .arg("--model")
        .arg(out.join("A")));
    let nmi = format!("NMI(C) {:.3}", card["best"]["nmi_c"].as_f64().unwrap());
    assert!(scored.contains(&nmi), "{scored} vs {nmi}");
    // The path and map a standard tool can check: trajectory.tum paired with the
    // session's truth/poses.tum by timestamp gives the scorecard's ATE.
    let tum = |p: &Path| {
        let text = std::fs::read_to_string(p).unwrap();
        spcoslam::io::tum::parse_trajectory(p, &text).unwrap()
    };
    let estimate = tum(&out.join("A/trajectory.tum"));
    let truth = tum(&out.join("session/truth/poses.tum"));
    let (est, tru): (Vec<_>, Vec<_>) = estimate
        .iter()
        .map(|(t, p)| {
            (
                *p,
                truth.iter().find(|(u, _)| u == t).expect("a true pose").1,
            )
        })
        .unzip();
    assert!(est.len() > 10);
    let ate = spcoslam::eval::ate::ate_rmse(&est, &tru);
    let want = card["ate"].as_f64().unwrap();
    assert!(
        (ate - want).abs() < 1e-9,
        "ATE {ate} from the files, {want} in the scorecard"
    );
    // Issue 25: after learning, one drive per name in use; a success is a stop inside
    // the teaching positions, grown by 0.5 m, of a place bearing the name (the PRR rule,
    // recomputed here from the session), and SR and SPL are the drives' mean success and
    // S·ℓ/max(p, ℓ).
    let session_truth = spcoslam::session::load_session(&out.join("session")).unwrap();
    let drives = card["drives"].as_array().unwrap();
    let truth = &session_truth.truth;
    // A name no taught place bears has no rectangle to arrive in: it is not driven to.
    let taught = |place: &str| truth.events.iter().any(|e| e.place == place);
    let borne = |name: &str| {
        truth
            .queries
            .iter()
            .any(|u| u.name == name && taught(&u.place))
    };
    let driven: Vec<_> = truth.queries.iter().filter(|q| borne(&q.name)).collect();
    assert!(!driven.is_empty());
    assert_eq!(drives.len(), driven.len());
    let (mut successes, mut spl, mut bumps) = (0, 0.0, 0);
    for (d, q) in drives.iter().zip(&driven) {
        assert_eq!(d["place"].as_str().unwrap(), q.place);
        let (x, y) = (d["end"][0].as_f64().unwrap(), d["end"][1].as_f64().unwrap());
        let inside = common::stops_in_a_place_named(truth, &q.name, [x, y], usize::MAX);
        assert_eq!(d["success"].as_bool().unwrap(), inside, "{d}");
        if inside {
            successes += 1;
            let (p, l) = (
                d["length"].as_f64().unwrap(),
                d["shortest"].as_f64().unwrap(),
            );
            spl += if l <= 0.0 { 1.0 } else { l / p.max(l) };
        }
        bumps += d["bumps"].as_u64().unwrap();
    }
    assert_eq!(card["navigation"]["bumps"].as_u64().unwrap(), bumps);
    // At --nav-steps 4: one drive per name borne by a place taught by then, each a
    // success as its stop lies in such a place's teaching positions up to step 4.
    let at = &card["navigation_at"][0];
    assert_eq!(at["step"], 4);
    let taught_by = |place: &str| truth.events.iter().any(|e| e.place == place && e.step <= 4);
    let then = |name: &str| {
        truth
            .queries
            .iter()
            .any(|u| u.name == name && taught_by(&u.place))
    };
    let at_drives = at["drives"].as_array().unwrap();
    assert_eq!(
        at_drives.len(),
        truth.queries.iter().filter(|q| then(&q.name)).count()
    );
    let mut arrived = 0;
    for d in at_drives {
        let q = truth
            .queries
            .iter()
            .find(|q| q.place == d["place"].as_str().unwrap())
            .unwrap();
        let (x, y) = (d["end"][0].as_f64().unwrap(), d["end"][1].as_f64().unwrap());
        let inside = common::stops_in_a_place_named(truth, &q.name, [x, y], 4);
        assert_eq!(d["success"].as_bool().unwrap(), inside, "{d}");
        arrived += usize::from(inside);
    }
    let rate = at["scores"]["success_rate"].as_f64().unwrap();
    assert_eq!(rate, arrived as f64 / at_drives.len() as f64);
    // steps.csv: SR and SPL at the steps driven from (4, and the last, after the
    // session), empty at the others.
    let csv = std::fs::read_to_string(out.join("A/steps.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (sr_column, spl_column) = (column("nav_sr"), column("nav_spl"));
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let last = rows.len();
    let value = |row: &[&str], k: usize| row[k].parse::<f64>().ok();
    for row in &rows {
        let step: usize = row[0].parse().unwrap();
        let (want_sr, want_spl) = match step {
            4 => (Some(rate), at["scores"]["spl"].as_f64()),
            s if s == last => (
                card["navigation"]["success_rate"].as_f64(),
                card["navigation"]["spl"].as_f64(),
            ),
            _ => (None, None),
        };
        let near = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => (a - b).abs() < 1e-6,
            (a, b) => a.is_none() && b.is_none(),
        };
        assert!(near(value(row, sr_column), want_sr), "step {step}: {row:?}");
        assert!(
            near(value(row, spl_column), want_spl),
            "step {step}: {row:?}"
        );
    }
    assert!(
        out.join("A/map-step004.png").exists(),
        "a navigation step is drawn"
    );
    let nav = &card["navigation"];
    let n = drives.len() as f64;
    assert_eq!(nav["success_rate"].as_f64().unwrap(), successes as f64 / n);
    assert!((nav["spl"].as_f64().unwrap() - spl / n).abs() < 1e-12);
    assert!(table.contains("A: drove to"), "{table}");
    // The final particles' labels and weights recompute the scorecard's `mean` block.
    let session = spcoslam::session::load_session(&out.join("session")).unwrap();
    let particles: Vec<serde_json::Value> = std::fs::read_to_string(out.join("A/particles.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(particles.len(), 3);
    let weight = |p: &serde_json::Value| p["weight"].as_f64().unwrap();
    let total: f64 = particles.iter().map(weight).sum();
    assert!((total - 1.0).abs() < 1e-12, "weights sum to {total}");
    let fields = ["nmi_c", "nmi_i", "ari_c", "ari_i", "ear_l", "ear_k"];
    let mut mean = [0.0; 6];
    for p in &particles {
        let labels: Vec<(usize, usize)> = serde_json::from_value(p["labels"].clone()).unwrap();
        assert_eq!(labels.len(), session.truth.events.len());
        let s = spcoslam::eval::learning::score_labels(&session, &labels);
        let values = [s.nmi_c, s.nmi_i, s.ari_c, s.ari_i, s.ear_l, s.ear_k];
        for (m, v) in mean.iter_mut().zip(values) {
            *m += weight(p) / total * v;
        }
    }
    for (field, m) in fields.iter().zip(mean) {
        let want = card["mean"][field].as_f64().unwrap();
        assert!(
            (m - want).abs() < 1e-12,
            "mean {field}: {m} from particles.jsonl, {want}"
        );
    }
    let (pgm, yaml) = (
        std::fs::read(out.join("A/map.pgm")).unwrap(),
        std::fs::read_to_string(out.join("A/map.yaml")).unwrap(),
    );
    let map = spcoslam::io::map_server::parse(&out.join("A/map.yaml"), &pgm, &yaml).unwrap();
    assert!(map.geometry.width > 50 && map.geometry.height > 50);
    // The HTML report holds the same scorecard values and the picture.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("method A at step 3") && html.contains("method A at step 5"));
    // Tables hold rows only: the pictures come before them, not inside.
    for table in html.split("<table>").skip(1) {
        let inside = &table[..table.find("</table>").expect("a closed table")];
        for tag in ["<p>", "<figure", "<img", "<h2>", "<table"] {
            assert!(!inside.contains(tag), "{tag} inside a table");
        }
    }
    let cell = format!("<td>{:.3}</td>", card["best"]["nmi_i"].as_f64().unwrap());
    assert!(
        html.contains(&cell) && html.contains("data:image/png;base64,iVBOR"),
        "{cell}"
    );
    let answer =
        ok(bin()
            .args(["ask", "--model"])
            .arg(out.join("A"))
            .args(["toireniiqte", "--nbest", "3"]));
    assert!(answer.contains("position: ("), "{answer}");
    // The run directory itself holds one model per method: the error names them, and
    // a session directory named as a model or a run directory as a session is explained.
    let err = |cmd: &mut Command| {
        let out = cmd.output().unwrap();
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let e = err(bin().args(["ask", "--model"]).arg(&out).arg("toireniiqte"));
    assert!(
        e.contains("a run directory with one model per method (A): name one"),
        "{e}"
    );
    let e = err(bin().args(["learn", "--session"]).arg(&out));
    assert!(
        e.contains("not a session directory (no session.json"),
        "{e}"
    );
    // Three ranked recognitions, best first, each spelling the whole utterance.
    let ranked: Vec<&str> = answer.lines().filter(|l| l.contains("(ln score")).collect();
    assert_eq!(ranked.len(), 3, "{answer}");
    let scores: Vec<f64> = ranked
        .iter()
        .map(|l| {
            l.rsplit("ln score ")
                .next()
                .unwrap()
                .trim_end_matches(')')
                .parse()
                .unwrap()
        })
        .collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "{answer}");
    for l in &ranked {
        let words = l.split_once(". ").unwrap().1.split("  (").next().unwrap();
        assert_eq!(words.replace([' ', '|', '?'], ""), "toireniiqte", "{l}");
    }
    // A word of the lexicon that only one concept holds is answered with that concept.
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("A/model.json")).unwrap()).unwrap();
    let concepts = model["concepts"].as_array().unwrap();
    let holders = |w: u64| {
        concepts
            .iter()
            .enumerate()
            .filter(|(_, c)| c["words"].as_array().unwrap().iter().any(|x| x[0] == w))
            .map(|(l, _)| l)
            .collect::<Vec<_>>()
    };
    let lexicon = model["lexicon"].as_array().unwrap();
    let (w, l) = (0..lexicon.len() as u64)
        .find_map(|w| match holders(w).as_slice() {
            [l] if lexicon[w as usize][0].as_str().unwrap().len() >= 4 => Some((w, *l)),
            _ => None,
        })
        .expect("a word held by one concept");
    let word = lexicon[w as usize][0].as_str().unwrap();
    let answer = ok(bin().args(["ask", "--model"]).arg(out.join("A")).arg(word));
    assert!(
        answer.contains(&format!("concept {l} (")),
        "{word}: {answer}"
    );
    let ask_refused = |utterance: &str| {
        let answer = bin()
            .args(["ask", "--model"])
            .arg(out.join("A"))
            .arg(utterance)
            .output()
            .unwrap();
        assert!(!answer.status.success(), "{utterance}");
        String::from_utf8_lossy(&answer.stderr).into_owned()
    };
    let e = ask_refused("toirexniiqte");
    assert!(e.contains("toirexniiqte") && e.contains('x'), "{e}");
    // Spaces between words are not syllables, and not an error: the same answer.
    let spaced = ok(bin()
        .args(["ask", "--model"])
        .arg(out.join("A"))
        .arg("toire ni iqte"));
    let unspaced = ok(bin()
        .args(["ask", "--model"])
        .arg(out.join("A"))
        .arg("toireniiqte"));
    assert_eq!(spaced, unspaced);
    let e = ask_refused("  ");
    assert!(e.contains("the utterance is empty"), "{e}");
    let bad = bin().args(["run", "--method", "E"]).output().unwrap();
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && e.contains("A, A-paper, B, C, D"),
        "{e}"
    );
}

/// Issue 8: with the `rerun` feature, a short run writes a stream holding every entity.
#[cfg(feature = "rerun")]
#[test]
fn a_short_run_streams_the_world_particles_maps_and_utterances_to_rerun() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario(tmp.path());
    let rrd = tmp.path().join("run.rrd");
    ok(bin()
        .args(SMALL_RUN)
        .arg("--scenario")
        .arg(&s)
        .arg("--rerun")
        .arg(&rrd)
        .arg("--out")
        .arg(tmp.path().join("run")));
    let bytes = std::fs::read(&rrd).unwrap();
    assert!(bytes.starts_with(b"RRF2"), "not a rerun file");
    let text = String::from_utf8_lossy(&bytes);
    for entity in [
        "world/map",
        "world/robot",
        "world/scan",
        "A/particles",
        "A/map",
        "A/ellipses",
        "A/utterances",
    ] {
        assert!(text.contains(entity), "{entity} is not in the stream");
    }
}

/// Issue 27: a sweep stopped by Ctrl-C leaves its finished trials, each whole, and
/// nothing unfinished (no temporary file or staging directory); run again, it keeps
/// those trials and goes on.
#[cfg(unix)]
#[test]
fn an_interrupted_sweep_leaves_whole_trials_only_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario(tmp.path());
    let out = tmp.path().join("out");
    let sweep = |trials: &str| {
        let mut c = bin();
        c.args([
            "sweep",
            "--trials",
            trials,
            "--methods",
            "C",
            "--particles",
            "3",
        ])
        .args(["--parallel", "1", "--scenario"])
        .arg(&s)
        .arg("--out")
        .arg(&out);
        c
    };
    // Twenty trials one at a time: many seconds after the first is written.
    let mut child = sweep("20")
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let first = out.join("trials/trial-000.json");
    let ended = "the sweep ended before its first trial was written";
    assert_eq!(
        common::interrupt_when(&mut child, || first.exists(), ended),
        Some(130)
    );
    let mut trials = Vec::new();
    for entry in common::entries_under(&out) {
        let name = entry.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !name.starts_with('.'),
            "left unfinished: {}",
            entry.display()
        );
        if name.starts_with("trial-") {
            let text = std::fs::read_to_string(&entry).unwrap();
            let trial: serde_json::Value = serde_json::from_str(&text)
                .unwrap_or_else(|e| panic!("{}: not whole: {e}", entry.display()));
            trials.push(trial["trial"].as_u64().unwrap());
        }
    }
    assert!(trials.contains(&0) && trials.len() < 20, "{trials:?}");
    let again = sweep("1").output().unwrap();
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{err}");
    assert!(err.contains("trial 0: kept"), "{err}");
    assert!(out.join("table.txt").exists());
}
