//! A self-contained `report.html` for one run: the scorecard, each method's map with its
//! concepts (PNG embedded as base64), and per teaching step the utterance as said, as
//! heard (the lattice's 1-best) and as segmented by the method's max-weight particle,
//! next to the place it was said in and the concept it was assigned; then each test
//! utterance as heard, the concept it was taken to name, the answer and whether it is
//! right.

use super::tables::or_dash;
use crate::eval::learning::{ConceptScores, Scorecard};
use crate::session::Session;
use crate::speech::to_romaji;
use std::fmt::Write as _;

/// What the report shows of one method.
#[derive(Debug, Clone)]
pub struct MethodReport<'a> {
    /// Its scorecard.
    pub card: &'a Scorecard,
    /// Its `map.png`.
    pub map_png: Vec<u8>,
    /// The same picture at chosen teaching steps: `(step, PNG)`.
    pub snapshots: Vec<(usize, Vec<u8>)>,
    /// Per teaching step, the segmented words (romaji).
    pub words: Vec<Vec<String>>,
    /// Per teaching step, `(C_t, i_t)`.
    pub labels: Vec<(usize, usize)>,
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The test utterances ("{name} ni iqte") as the max-weight particle answered them.
fn queries_table(card: &Scorecard) -> String {
    let mut h = String::from(
        "<h3>Test utterances</h3><table><tr><th>place</th><th>heard (best recognition)</th>\
         <th>concept named, P</th><th>its commonest words</th><th>answer x, y</th><th>correct</th></tr>",
    );
    for q in &card.queries {
        let concept = q
            .concept
            .map_or_else(String::new, |(l, p)| format!("C{l}, {p:.2}"));
        let answer = q
            .answer
            .map_or_else(|| "none".to_string(), |[x, y]| format!("{x:.1}, {y:.1}"));
        let correct = match q.correct {
            Some(true) => "yes",
            Some(false) => "<b>no</b>",
            None => "-",
        };
        let _ = write!(
            h,
            "<tr><td class=\"t\">{} ({})</td><td class=\"t\">{}</td><td>{concept}</td>\
             <td class=\"t\">{}</td><td>{answer}</td><td>{correct}</td></tr>",
            escape(&q.place),
            escape(&q.name),
            escape(&q.heard.join(" | ")),
            escape(&q.concept_words_text())
        );
    }
    h.push_str("</table>");
    h
}

/// The report of one run on `session`.
pub fn html_report(session: &Session, methods: &[MethodReport]) -> String {
    let mut h = String::new();
    let m = &session.meta;
    let _ = write!(
        h,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>spcoslam run: {}</title>\
         <style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}}td.t{{text-align:left}}</style>\
         </head><body><h1>spcoslam run: scenario {}, seed {}</h1><p>{} teaching steps, {} frames; \
         max-weight particle at the end.</p><h2>Scorecard</h2><table><tr><th>method</th>",
        escape(&m.scenario),
        escape(&m.scenario),
        m.seed,
        m.steps,
        m.frames
    );
    for name in ConceptScores::NAMES {
        let _ = write!(h, "<th>{name}</th>");
    }
    h.push_str(
        "<th>PRR</th><th>words / phrase</th><th>names</th><th>naming</th><th>ATE m</th><th>time s</th></tr>",
    );
    for r in methods {
        let c = r.card;
        let _ = write!(h, "<tr><td class=\"t\">{}</td>", c.method.name());
        for v in c.best.values() {
            let _ = write!(h, "<td>{v:.3}</td>");
        }
        let _ = write!(
            h,
            "<td>{:.2}</td><td>{}/{}</td><td>{}/{}</td><td>{}</td><td>{:.3}</td><td>{:.1}</td></tr>",
            c.prr,
            c.words.words,
            c.words.phrase_words,
            c.words.names_found,
            c.words.names_taught,
            or_dash(c.naming, 2),
            c.ate,
            c.seconds
        );
    }
    h.push_str("</table>");
    shared_concepts_notes(&mut h, methods);
    let heard: Vec<String> = session
        .teachings()
        .map(|t| to_romaji(&t.lattice.best_path()))
        .collect();
    for r in methods {
        method_section(&mut h, session, r, &heard);
    }
    h.push_str("</body></html>\n");
    h
}

/// Per method, the differently named places whose events share a concept.
fn shared_concepts_notes(h: &mut String, methods: &[MethodReport]) {
    for r in methods
        .iter()
        .filter(|r| !r.card.shared_concepts.is_empty())
    {
        let pairs: Vec<String> = r
            .card
            .shared_concepts
            .iter()
            .map(|[p, q]| format!("{} + {}", escape(p), escape(q)))
            .collect();
        let _ = write!(
            h,
            "<p>{}: differently named places in one concept (one answer for both): {}</p>",
            r.card.method.name(),
            pairs.join(", ")
        );
    }
}

/// One method's section: its concept map and snapshots, then per teaching step the
/// place, the utterance as said, as `heard` (the 1-best) and as segmented, and its
/// concept and position distribution; then its test utterances.
fn method_section(h: &mut String, session: &Session, r: &MethodReport, heard: &[String]) {
    let truths = &session.truth.utterances;
    let name = r.card.method.name();
    let _ = write!(
        h,
        "<h2>Method {name}</h2><img alt=\"map of method {name}\" src=\"data:image/png;base64,{}\">",
        base64(&r.map_png)
    );
    if !r.snapshots.is_empty() {
        h.push_str("<p>");
        for (step, png) in &r.snapshots {
            let _ = write!(
                h,
                "<figure style=\"display:inline-block\"><img alt=\"method {name} at step {step}\" \
                 width=\"400\" src=\"data:image/png;base64,{}\"><figcaption>step {step}</figcaption></figure>",
                base64(png)
            );
        }
        h.push_str("</p>");
    }
    h.push_str(
        "<table><tr><th>step</th><th>place</th><th>said</th><th>heard (1-best)</th>\
         <th>segmented</th><th>C, i</th></tr>",
    );
    for (t, e) in session.truth.events.iter().enumerate() {
        let said = truths
            .get(t)
            .map_or_else(String::new, |u| u.spoken.phrase_words.join(" "));
        let words = r.words.get(t).map_or_else(String::new, |w| w.join(" | "));
        let label = r
            .labels
            .get(t)
            .map_or_else(String::new, |(l, k)| format!("C{l}, {k}"));
        let _ = write!(
            h,
            "<tr><td>{}</td><td class=\"t\">{} ({})</td><td class=\"t\">{}</td><td class=\"t\">{}</td>\
             <td class=\"t\">{}</td><td>{}</td></tr>",
            e.step,
            escape(&e.place),
            escape(&e.name),
            escape(&said),
            escape(heard.get(t).map_or("", String::as_str)),
            escape(&words),
            label
        );
    }
    h.push_str("</table>");
    h.push_str(&queries_table(r.card));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_examples() {
        for (plain, encoded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), encoded);
        }
    }
}
