//! Issue 26: any learner's labels scored as the built-in learners are — (A)'s own
//! labels, exported by `run`, reproduce its scorecard. Issue 24: so does its saved
//! model (`eval model`), whose language model is the particle's own.

mod common;

use common::{bin, ok, refused, workdir};
use spcoslam::eval::labels::{read_labels, score_labels, LabelScores};
use spcoslam::session::load_session;

#[test]
fn a_methods_exported_labels_and_model_reproduce_its_scorecard_and_bad_labels_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let run = common::kept_run(tmp.path(), "A,D", 8);
    let session = load_session(&run.join("session")).unwrap();
    for method in ["A", "D"] {
        let labels = read_labels(&run.join(method).join("labels.json"), &session).unwrap();
        let scores = score_labels(&session, &labels);
        let text = std::fs::read_to_string(run.join(method).join("scorecard.json")).unwrap();
        let card: serde_json::Value = serde_json::from_str(&text).unwrap();
        let want = LabelScores {
            best: serde_json::from_value(card["best"].clone()).unwrap(),
            prr: card["prr"].as_f64(),
            prr_retired: card["prr_retired"].as_f64(),
            naming: card["naming"].as_f64(),
            shared_concepts: serde_json::from_value(card["shared_concepts"].clone()).unwrap(),
            words: serde_json::from_value(card["words"].clone()).unwrap(),
            par_heard: card["par_heard"].as_f64().unwrap(),
        };
        assert_eq!(scores, want, "{method}");
        // The saved model answers every test utterance as the scorecard did.
        let path = run.join(method).join("model.json");
        let model = spcoslam::report::read_model(&path).unwrap();
        let rescored = spcoslam::experiment::score_model(&session, &model, &path, None).unwrap();
        assert_eq!(Some(rescored.prr), card["prr"].as_f64(), "{method}");
        let queries = serde_json::to_value(&rescored.queries).unwrap();
        assert_eq!(queries, card["queries"], "{method}");
        // Issue 27: syllables no learned word is near are "don't know"; a learned word is
        // explained.
        let nonsense = spcoslam::experiment::ask(&model, "qqqq nunununu", 1, 1).unwrap();
        assert!(nonsense.is_unexplained(), "{method}: {nonsense}");
        assert!(nonsense.to_string().starts_with("don't know"), "{nonsense}");
        // An utterance far longer than speech is refused before its 10-best search,
        // which grew to 24 GB on 2000 syllables.
        let long = spcoslam::experiment::ask(&model, &"ka".repeat(2000), 1, 1).unwrap_err();
        assert!(
            long.to_string()
                .contains("2000 syllables: an utterance has at most 256"),
            "{long}"
        );
        let word = &model.lexicon.iter().max_by_key(|(_, n)| *n).unwrap().0;
        let known = spcoslam::experiment::ask(&model, word, 1, 1).unwrap();
        assert_eq!(known.unexplained, 0.0, "{method}: {word}: {known}");
    }
    let out = ok(bin()
        .args(["eval", "labels", "--session"])
        .arg(run.join("session"))
        .arg("--labels")
        .arg(run.join("A/labels.json")));
    assert!(
        out.starts_with("NMI(C) ") && out.contains("token F"),
        "{out}"
    );

    // Labels a user writes by hand: a bare labelling is scored without PRR or words;
    // wrong ones are refused by field.
    let events = session.truth.events.len();
    let label = |concept: usize| format!("{{\"concept\": {concept}, \"position\": {concept}}}");
    let all: Vec<String> = (0..events).map(|_| label(0)).collect();
    let bare = format!(
        "{{\"format_version\": 1, \"events\": [{}]}}",
        all.join(", ")
    );
    let short = format!("{{\"format_version\": 1, \"events\": [{}]}}", label(0));
    let with_words =
        |words: &str| format!("{{\"concept\": 0, \"position\": 0, \"words\": [{words}]}}");
    let mut worded: Vec<String> = (0..events).map(|_| with_words("\"koko\"")).collect();
    worded[0] = with_words("\"koko\", \"xyz\"");
    let bad_word = format!(
        "{{\"format_version\": 1, \"events\": [{}]}}",
        worded.join(", ")
    );
    let unnamed = format!(
        "{{\"format_version\": 1, \"events\": [{}], \"names\": []}}",
        all.join(", ")
    )
    .replace(
        "\"names\": []",
        "\"names\": [\"koko\"], \"answers\": [[1.0, 2.0]]",
    );
    let dir = workdir(&[
        ("bare.json", &bare),
        ("short.json", &short),
        ("word.json", &bad_word),
        ("answers.json", &unnamed),
        ("typo.json", "{\"format_version\": 1, \"event\": []}"),
    ]);
    let cwd = dir.path();
    std::os::unix::fs::symlink(run.join("session"), cwd.join("session")).unwrap();
    let out = ok(bin()
        .args([
            "eval",
            "labels",
            "--session",
            "session",
            "--labels",
            "bare.json",
        ])
        .current_dir(cwd));
    assert!(out.contains("PRR - ") && !out.contains("token F"), "{out}");
    let labels = |file: &str| format!("eval labels --session session --labels {file}");
    let says = format!("short.json: events: 1 labels for the session's {events} teaching events");
    refused(&labels("short.json"), cwd, &says);
    refused(&labels("word.json"), cwd, "word.json: events[0].words[1]");
    let queries = session.truth.queries.len();
    let says = format!("answers: 1 answers for the session's {queries} test utterances");
    refused(&labels("answers.json"), cwd, &says);
    refused(&labels("typo.json"), cwd, "unknown field `event`");
}
