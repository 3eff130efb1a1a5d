//! Phonetic distance between syllables, the basis of the acoustic channel's confusions:
//! voicing (k/g, t/d, s/z, p/b), place (p/t/k, m/n), manner, palatalisation (ky/k) of
//! the onset, and vowel closeness (i/e, u/o).

use super::Syllable;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    None,
    Labial,
    Alveolar,
    Postalveolar,
    Palatal,
    Velar,
    Glottal,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Manner {
    None,
    Stop,
    Fricative,
    Affricate,
    Nasal,
    Liquid,
    Glide,
}

/// Features of an onset: place, manner, voicing, palatalisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Onset {
    place: Place,
    manner: Manner,
    voiced: bool,
    palatal: bool,
}

fn onset(romaji_onset: &str) -> Onset {
    use Manner::*;
    use Place::*;
    let (base, palatal) = match romaji_onset.strip_suffix('y') {
        Some(b) if !b.is_empty() => (b, true),
        _ => (romaji_onset, false),
    };
    let (place, manner, voiced) = match base {
        "" => (Place::None, Manner::None, true),
        "k" => (Velar, Stop, false),
        "g" => (Velar, Stop, true),
        "s" => (Alveolar, Fricative, false),
        "z" => (Alveolar, Fricative, true),
        "sh" => (Postalveolar, Fricative, false),
        "j" => (Postalveolar, Affricate, true),
        "ch" => (Postalveolar, Affricate, false),
        "ts" => (Alveolar, Affricate, false),
        "t" => (Alveolar, Stop, false),
        "d" => (Alveolar, Stop, true),
        "n" => (Alveolar, Nasal, true),
        "m" => (Labial, Nasal, true),
        "h" => (Glottal, Fricative, false),
        "f" => (Labial, Fricative, false),
        "b" => (Labial, Stop, true),
        "p" => (Labial, Stop, false),
        "r" => (Alveolar, Liquid, true),
        "y" => (Palatal, Glide, true),
        "w" => (Labial, Glide, true),
        _ => (Place::None, Manner::None, true),
    };
    let palatal = palatal || matches!(base, "sh" | "j" | "ch");
    Onset {
        place,
        manner,
        voiced,
        palatal,
    }
}

fn place_distance(a: Place, b: Place) -> f64 {
    use Place::*;
    match (a, b) {
        _ if a == b => 0.0,
        (Alveolar, Postalveolar) | (Postalveolar, Alveolar) => 0.5,
        (Postalveolar, Palatal) | (Palatal, Postalveolar) => 0.5,
        _ => 1.0,
    }
}

fn manner_distance(a: Manner, b: Manner) -> f64 {
    use Manner::*;
    match (a, b) {
        _ if a == b => 0.0,
        (Stop, Affricate) | (Affricate, Stop) | (Fricative, Affricate) | (Affricate, Fricative) => {
            0.5
        }
        (Liquid, Glide) | (Glide, Liquid) => 0.5,
        _ => 1.0,
    }
}

fn vowel_distance(a: char, b: char) -> f64 {
    match (a, b) {
        _ if a == b => 0.0,
        ('i', 'e') | ('e', 'i') | ('u', 'o') | ('o', 'u') => 1.0,
        _ => 2.0,
    }
}

/// Distance between two syllables (0 iff equal): onset features plus vowel; ん is close
/// to the nasal syllables, っ far from everything.
pub fn distance(a: Syllable, b: Syllable) -> f64 {
    if a == b {
        return 0.0;
    }
    let special = |s: Syllable| s.is_moraic_nasal() || s.is_geminate();
    if special(a) || special(b) {
        let other = if special(a) { b } else { a };
        let nasal = other.onset() == "n" || other.onset() == "m";
        return match (a.is_moraic_nasal() || b.is_moraic_nasal(), nasal) {
            (true, true) => 1.5,
            _ => 3.5,
        };
    }
    let (oa, ob) = (onset(a.onset()), onset(b.onset()));
    let consonant = if oa.manner == Manner::None || ob.manner == Manner::None {
        if oa == ob {
            0.0
        } else {
            2.0
        }
    } else {
        f64::from(u8::from(oa.voiced != ob.voiced))
            + place_distance(oa.place, ob.place)
            + manner_distance(oa.manner, ob.manner)
            + 0.5 * f64::from(u8::from(oa.palatal != ob.palatal))
    };
    let vowel = match (a.vowel(), b.vowel()) {
        (Some(x), Some(y)) => vowel_distance(x, y),
        _ => 2.0,
    };
    consonant + vowel
}

/// Whether a syllable is easily lost: ん, っ, and u/i after a voiceless onset
/// (devoiced vowels: `ku`, `shi`, `tsu`, ...).
pub fn is_fragile(s: Syllable) -> bool {
    if s.is_moraic_nasal() || s.is_geminate() {
        return true;
    }
    let o = onset(s.onset());
    matches!(s.vowel(), Some('u' | 'i')) && o.manner != Manner::None && !o.voiced
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::speech::parse_romaji;

    fn d(a: &str, b: &str) -> f64 {
        distance(parse_romaji(a).unwrap()[0], parse_romaji(b).unwrap()[0])
    }

    #[test]
    fn distances_follow_phonetic_closeness() {
        assert_eq!(d("ka", "ka"), 0.0);
        assert_eq!(d("ka", "ga"), 1.0); // voicing
        assert_eq!(d("ta", "ka"), 1.0); // place
        assert_eq!(d("kya", "ka"), 0.5); // palatalisation
        assert_eq!(d("ki", "ke"), 1.0); // close vowels
        assert!(d("ka", "ga") < d("ka", "mi"));
        assert!(d("N", "no") < d("N", "ka"));
        for a in Syllable::all() {
            for b in Syllable::all() {
                assert_eq!(distance(a, b), distance(b, a));
                assert_eq!(distance(a, b) == 0.0, a == b);
            }
        }
    }

    #[test]
    fn devoiced_vowels_are_fragile() {
        for (s, want) in [
            ("ku", true),
            ("shi", true),
            ("tsu", true),
            ("gu", false),
            ("ka", false),
            ("N", true),
            ("q", true),
            ("u", false),
        ] {
            assert_eq!(is_fragile(parse_romaji(s).unwrap()[0]), want, "{s}");
        }
    }
}
