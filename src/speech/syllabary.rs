//! The 115 syllables of Julius's Japanese syllable dictionary, with kana, a romaji
//! spelling (Julius's phonemes joined: `shi`, `tsu`, `N` for ん, `q` for っ) and the
//! phonetic features the acoustic channel's confusions are built on.

use serde::{Deserialize, Serialize};
use std::fmt;

/// One syllable, by its index in [`TABLE`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Syllable(pub u8);

/// `(kana, romaji)` of every syllable, in the order of Julius's dictionary.
pub const TABLE: [(&str, &str); 115] = [
    ("あ", "a"),
    ("い", "i"),
    ("う", "u"),
    ("え", "e"),
    ("お", "o"),
    ("か", "ka"),
    ("き", "ki"),
    ("く", "ku"),
    ("け", "ke"),
    ("こ", "ko"),
    ("さ", "sa"),
    ("し", "shi"),
    ("す", "su"),
    ("せ", "se"),
    ("そ", "so"),
    ("た", "ta"),
    ("ち", "chi"),
    ("つ", "tsu"),
    ("て", "te"),
    ("と", "to"),
    ("な", "na"),
    ("に", "ni"),
    ("ぬ", "nu"),
    ("ね", "ne"),
    ("の", "no"),
    ("は", "ha"),
    ("ひ", "hi"),
    ("ふ", "fu"),
    ("へ", "he"),
    ("ほ", "ho"),
    ("ま", "ma"),
    ("み", "mi"),
    ("む", "mu"),
    ("め", "me"),
    ("も", "mo"),
    ("ら", "ra"),
    ("り", "ri"),
    ("る", "ru"),
    ("れ", "re"),
    ("ろ", "ro"),
    ("や", "ya"),
    ("ゆ", "yu"),
    ("よ", "yo"),
    ("わ", "wa"),
    ("を", "wo"),
    ("ん", "N"),
    ("が", "ga"),
    ("ぎ", "gi"),
    ("ぐ", "gu"),
    ("げ", "ge"),
    ("ご", "go"),
    ("ざ", "za"),
    ("じ", "ji"),
    ("ず", "zu"),
    ("ぜ", "ze"),
    ("ぞ", "zo"),
    ("ば", "ba"),
    ("び", "bi"),
    ("ぶ", "bu"),
    ("べ", "be"),
    ("ぼ", "bo"),
    ("だ", "da"),
    ("で", "de"),
    ("ど", "do"),
    ("ぱ", "pa"),
    ("ぴ", "pi"),
    ("ぷ", "pu"),
    ("ぺ", "pe"),
    ("ぽ", "po"),
    ("きゃ", "kya"),
    ("きゅ", "kyu"),
    ("きょ", "kyo"),
    ("ぎゃ", "gya"),
    ("ぎゅ", "gyu"),
    ("ぎょ", "gyo"),
    ("しゃ", "sha"),
    ("しゅ", "shu"),
    ("しょ", "sho"),
    ("じゃ", "ja"),
    ("じゅ", "ju"),
    ("じょ", "jo"),
    ("ちゃ", "cha"),
    ("ちゅ", "chu"),
    ("ちょ", "cho"),
    ("にゃ", "nya"),
    ("にゅ", "nyu"),
    ("にょ", "nyo"),
    ("ひゃ", "hya"),
    ("ひゅ", "hyu"),
    ("ひょ", "hyo"),
    ("びゃ", "bya"),
    ("びゅ", "byu"),
    ("びょ", "byo"),
    ("ぴゃ", "pya"),
    ("ぴゅ", "pyu"),
    ("ぴょ", "pyo"),
    ("みゃ", "mya"),
    ("みゅ", "myu"),
    ("みょ", "myo"),
    ("りゃ", "rya"),
    ("りゅ", "ryu"),
    ("りょ", "ryo"),
    ("っ", "q"),
    ("てぃ", "ti"),
    ("でぃ", "di"),
    ("でゅ", "dyu"),
    ("とぅ", "tu"),
    ("どぅ", "du"),
    ("ふぁ", "fa"),
    ("ふぃ", "fi"),
    ("ふぇ", "fe"),
    ("ふぉ", "fo"),
    ("ちぇ", "che"),
    ("しぇ", "she"),
    ("じぇ", "je"),
];

/// Number of syllables.
pub const COUNT: usize = TABLE.len();

impl Syllable {
    /// Every syllable, in table order.
    pub fn all() -> impl Iterator<Item = Syllable> {
        (0..COUNT as u8).map(Syllable)
    }

    /// The romaji spelling.
    pub fn romaji(self) -> &'static str {
        TABLE[self.0 as usize].1
    }

    /// The kana spelling.
    pub fn kana(self) -> &'static str {
        TABLE[self.0 as usize].0
    }

    /// The syllable spelled `romaji` exactly.
    pub fn from_romaji(romaji: &str) -> Option<Syllable> {
        TABLE
            .iter()
            .position(|(_, r)| *r == romaji)
            .map(|i| Syllable(i as u8))
    }

    /// The syllable spelled `kana` exactly.
    pub fn from_kana(kana: &str) -> Option<Syllable> {
        TABLE
            .iter()
            .position(|(k, _)| *k == kana)
            .map(|i| Syllable(i as u8))
    }

    /// The vowel (`a i u e o`), or `None` for ん and っ.
    pub fn vowel(self) -> Option<char> {
        let r = self.romaji();
        r.chars().last().filter(|c| "aiueo".contains(*c))
    }

    /// The consonant onset in romaji (`""` for a bare vowel, `"ky"`, `"sh"`, ...).
    pub fn onset(self) -> &'static str {
        let r = self.romaji();
        match self.vowel() {
            Some(_) => &r[..r.len() - 1],
            None => r,
        }
    }

    /// ん (the moraic nasal).
    pub fn is_moraic_nasal(self) -> bool {
        self.romaji() == "N"
    }

    /// っ (the geminate).
    pub fn is_geminate(self) -> bool {
        self.romaji() == "q"
    }
}

impl fmt::Display for Syllable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.romaji())
    }
}

/// A string that is not a sequence of syllables.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}`: no syllable at `{rest}` (character {position})")]
pub struct SyllableError {
    /// The whole text.
    pub text: String,
    /// What could not be read, from the failing position on.
    pub rest: String,
    /// 1-based character position of the failure.
    pub position: usize,
}

/// Splits romaji into syllables. Every syllable but `N` and `q` ends in a vowel and no
/// onset is itself a syllable, so the longest match at each position is the only split.
///
/// ```
/// use spcoslam::speech::{parse_romaji, to_kana};
/// let name = parse_romaji("kyuukeijo").unwrap();
/// assert_eq!(name.len(), 5);
/// assert_eq!(to_kana(&name), "きゅうけいじょ");
/// assert!(parse_romaji("kyuxeijo").is_err());
/// ```
pub fn parse_romaji(text: &str) -> Result<Vec<Syllable>, SyllableError> {
    parse_with(text, Syllable::from_romaji, 3)
}

/// Splits kana into syllables (a small ゃゅょぁぃぅぇぉ joins the kana before it).
pub fn parse_kana(text: &str) -> Result<Vec<Syllable>, SyllableError> {
    parse_with(text, Syllable::from_kana, 2)
}

/// Splits `text` written in romaji or in kana (decided by its first character).
pub fn parse_syllables(text: &str) -> Result<Vec<Syllable>, SyllableError> {
    if text.chars().next().is_some_and(|c| c.is_ascii()) {
        parse_romaji(text)
    } else {
        parse_kana(text)
    }
}

fn parse_with(
    text: &str,
    lookup: impl Fn(&str) -> Option<Syllable>,
    longest: usize,
) -> Result<Vec<Syllable>, SyllableError> {
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let found = (1..=longest.min(chars.len() - i)).rev().find_map(|n| {
            let start = chars[i].0;
            let end = chars.get(i + n).map_or(text.len(), |c| c.0);
            lookup(&text[start..end]).map(|s| (s, n))
        });
        match found {
            Some((s, n)) => {
                out.push(s);
                i += n;
            }
            None => {
                return Err(SyllableError {
                    text: text.to_string(),
                    rest: text[chars[i].0..].to_string(),
                    position: i + 1,
                })
            }
        }
    }
    Ok(out)
}

/// The symbol ids (table indices) of syllables: how the lexicon spells words.
pub fn syllable_ids(syllables: &[Syllable]) -> Vec<u32> {
    syllables.iter().map(|s| u32::from(s.0)).collect()
}

/// The romaji of a word spelled in symbol ids (see [`syllable_ids`]).
pub fn ids_to_romaji(ids: &[u32]) -> String {
    let s: Vec<Syllable> = ids.iter().map(|&c| Syllable(c as u8)).collect();
    to_romaji(&s)
}

/// Romaji of a syllable sequence, joined.
pub fn to_romaji(syllables: &[Syllable]) -> String {
    syllables.iter().map(|s| s.romaji()).collect()
}

/// Kana of a syllable sequence, joined.
pub fn to_kana(syllables: &[Syllable]) -> String {
    syllables.iter().map(|s| s.kana()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_syllable_round_trips_through_romaji_and_kana() {
        for s in Syllable::all() {
            assert_eq!(parse_romaji(s.romaji()).unwrap(), vec![s]);
            assert_eq!(parse_kana(s.kana()).unwrap(), vec![s]);
        }
        let names = [
            "kyouiNkeNkyuushitsu",
            "ikidomari",
            "kyuukeijo",
            "jiqkeNshitsu",
        ];
        for n in names {
            let s = parse_romaji(n).unwrap();
            assert_eq!(to_romaji(&s), n);
            assert_eq!(parse_kana(&to_kana(&s)).unwrap(), s);
        }
        assert_eq!(
            to_kana(&parse_romaji("kyuukeijo").unwrap()),
            "きゅうけいじょ"
        );
    }

    #[test]
    fn spellings_are_unique() {
        for a in Syllable::all() {
            for b in Syllable::all().filter(|&b| b != a) {
                assert_ne!(a.romaji(), b.romaji());
                assert_ne!(a.kana(), b.kana());
            }
        }
    }

    #[test]
    fn unknown_text_is_located() {
        let e = parse_romaji("kyuxeijo").unwrap_err();
        assert_eq!((e.rest.as_str(), e.position), ("xeijo", 4));
        assert!(parse_romaji("kyuukeij").is_err());
        assert_eq!(parse_kana("きゅX").unwrap_err().position, 3);
    }

    #[test]
    fn features_split_onset_and_vowel() {
        let kyu = Syllable::from_romaji("kyu").unwrap();
        assert_eq!((kyu.onset(), kyu.vowel()), ("ky", Some('u')));
        let n = Syllable::from_romaji("N").unwrap();
        assert_eq!((n.onset(), n.vowel()), ("N", None));
    }
}
