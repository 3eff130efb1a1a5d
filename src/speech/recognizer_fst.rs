//! Lattices as a real recognizer's tools write them (Julius, converted for latticelm as
//! SpCoSLAM's authors do): OpenFst text in UTF-8 or a legacy Japanese encoding, word
//! labels in kana, silences, weights as costs or log-likelihoods ([`super::fst`] parses
//! the text).

use super::fst::{parse_fst_weighted, Weights};
use super::lattice::Lattice;
use crate::io::FileError;
use encoding_rs::{EUC_JP, SHIFT_JIS};
use std::path::Path;

/// A text encoding of lattice files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// UTF-8 (a byte-order mark is skipped).
    Utf8,
    /// Shift-JIS (Windows code page 932), as Julius writes on Windows.
    ShiftJis,
    /// EUC-JP, as Julius's older dictionaries are written.
    EucJp,
}

impl std::fmt::Display for Encoding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Encoding::Utf8 => "utf-8",
            Encoding::ShiftJis => "shift-jis",
            Encoding::EucJp => "euc-jp",
        })
    }
}

impl std::str::FromStr for Encoding {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().replace('_', "-").as_str() {
            "utf-8" | "utf8" => Ok(Encoding::Utf8),
            "shift-jis" | "sjis" | "cp932" => Ok(Encoding::ShiftJis),
            "euc-jp" | "eucjp" => Ok(Encoding::EucJp),
            other => Err(format!(
                "`{other}`: encodings are utf-8, shift-jis and euc-jp"
            )),
        }
    }
}

/// How lattice files are written: their encoding (`None`: detected) and weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LatticeFormat {
    /// The encoding; `None` detects it: UTF-8 if the file is valid UTF-8, otherwise the
    /// one of Shift-JIS and EUC-JP in which the file decodes and parses (both: refused as
    /// ambiguous, unless they give the same lattice).
    pub encoding: Option<Encoding>,
    /// What the weights are.
    pub weights: Weights,
}

/// Reads the lattice file `path` written in `format`; the lattice and the encoding it
/// was read in.
pub fn read_lattice(path: &Path, format: &LatticeFormat) -> Result<(Lattice, Encoding), FileError> {
    let bytes = crate::io::read_bytes(path)?;
    parse_lattice(path, &bytes, format)
}

/// Parses the bytes of the lattice file `path` (which errors name) written in `format`.
pub fn parse_lattice(
    path: &Path,
    bytes: &[u8],
    format: &LatticeFormat,
) -> Result<(Lattice, Encoding), FileError> {
    let parse = |encoding: Encoding| -> Result<(Lattice, Encoding), FileError> {
        let text = decode(path, bytes, encoding)?;
        Ok((parse_fst_weighted(path, &text, format.weights)?, encoding))
    };
    if let Some(encoding) = format.encoding {
        return parse(encoding);
    }
    if std::str::from_utf8(bytes).is_ok() {
        return parse(Encoding::Utf8);
    }
    match (parse(Encoding::ShiftJis), parse(Encoding::EucJp)) {
        (Ok(s), Ok(e)) if s.0 == e.0 => Ok(s),
        (Ok(_), Ok(_)) => Err(FileError::parse(
            path,
            1,
            "encoding",
            "reads as Shift-JIS and as EUC-JP, with different lattices: give the encoding (--encoding)",
        )),
        (Ok(found), Err(_)) | (Err(_), Ok(found)) => Ok(found),
        (Err(s), Err(e)) => Err(FileError::parse(
            path,
            first_bad_line(bytes, Encoding::Utf8),
            "encoding",
            format!("not UTF-8; as Shift-JIS: {s}; as EUC-JP: {e}"),
        )),
    }
}

/// `bytes` as text in `encoding`; a byte sequence it does not allow is an error naming
/// its line.
fn decode(path: &Path, bytes: &[u8], encoding: Encoding) -> Result<String, FileError> {
    let decoded = match encoding {
        Encoding::Utf8 => std::str::from_utf8(bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes))
            .ok()
            .map(str::to_string),
        Encoding::ShiftJis => SHIFT_JIS
            .decode_without_bom_handling_and_without_replacement(bytes)
            .map(|t| t.into_owned()),
        Encoding::EucJp => EUC_JP
            .decode_without_bom_handling_and_without_replacement(bytes)
            .map(|t| t.into_owned()),
    };
    decoded.ok_or_else(|| {
        let line = first_bad_line(bytes, encoding);
        FileError::parse(path, line, "encoding", format!("not valid {encoding}"))
    })
}

/// The first line (from 1) of `bytes` that is not valid in `encoding` (the byte `\n`
/// ends a line in all three).
fn first_bad_line(bytes: &[u8], encoding: Encoding) -> usize {
    let valid = |line: &[u8]| match encoding {
        Encoding::Utf8 => std::str::from_utf8(line).is_ok(),
        Encoding::ShiftJis => SHIFT_JIS
            .decode_without_bom_handling_and_without_replacement(line)
            .is_some(),
        Encoding::EucJp => EUC_JP
            .decode_without_bom_handling_and_without_replacement(line)
            .is_some(),
    };
    bytes
        .split(|&b| b == b'\n')
        .position(|line| !valid(line))
        .map_or(1, |k| k + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const UTF8: &str = "0 1 <s> <s> -0.5\n1 2 きゅうけい きゅうけい -1.25\n2 3 じょ じょ -0.5\n\
                        2 3 しょ しょ -2.0\n3 4 </s> </s> 0\n4\n";

    fn encoded(encoding: &'static encoding_rs::Encoding) -> Vec<u8> {
        let (bytes, _, unmappable) = encoding.encode(UTF8);
        assert!(!unmappable);
        bytes.into_owned()
    }

    fn loglik(encoding: Option<Encoding>) -> LatticeFormat {
        LatticeFormat {
            encoding,
            weights: Weights::LogLik,
        }
    }

    #[test]
    fn each_encoding_reads_to_the_same_lattice_and_is_detected() {
        let p = Path::new("t.fst");
        let (want, found) = parse_lattice(p, UTF8.as_bytes(), &loglik(None)).unwrap();
        assert_eq!(found, Encoding::Utf8);
        assert_eq!(want.n_best(1)[0].0.len(), 5, "kyu u ke i jo");
        for (bytes, encoding) in [
            (encoded(SHIFT_JIS), Encoding::ShiftJis),
            (encoded(EUC_JP), Encoding::EucJp),
        ] {
            assert_ne!(bytes, UTF8.as_bytes());
            let (given, _) = parse_lattice(p, &bytes, &loglik(Some(encoding))).unwrap();
            assert_eq!(given, want, "{encoding}");
            let (detected, found) = parse_lattice(p, &bytes, &loglik(None)).unwrap();
            assert_eq!((detected, found), (want.clone(), encoding));
        }
        let bom = [b"\xEF\xBB\xBF".as_slice(), UTF8.as_bytes()].concat();
        assert_eq!(parse_lattice(p, &bom, &loglik(None)).unwrap().0, want);
    }

    #[test]
    fn a_wrong_encoding_or_bytes_of_none_are_named_with_their_line() {
        let p = Path::new("t.fst");
        let sjis = encoded(SHIFT_JIS);
        let e = parse_lattice(p, &sjis, &loglik(Some(Encoding::Utf8))).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("t.fst:2: encoding: not valid utf-8"),
            "{e}"
        );
        let garbage = b"0 1 ka ka\n1 2 \xFF\xFF \xFF\xFF\n2\n";
        let e = parse_lattice(p, garbage, &loglik(None))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.fst:2: encoding: not UTF-8; as Shift-JIS:"),
            "{e}"
        );
        assert_eq!("SJIS".parse(), Ok(Encoding::ShiftJis));
        assert!("latin-1".parse::<Encoding>().is_err());
    }
}
