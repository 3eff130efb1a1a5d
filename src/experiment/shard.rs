//! A share of a sweep's trials, so that several machines (or processes) can run one
//! sweep between them and `merge` their directories.

use std::fmt;
use std::str::FromStr;

/// Shard `index` of `count` (1-based): the trials j with j mod count = index − 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
}

/// Why a shard cannot be.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}`: {why}")]
pub struct ShardError {
    text: String,
    why: &'static str,
}

impl Shard {
    /// The whole sweep: shard 1 of 1.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`, if 1 ≤ index ≤ count.
    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if index == 0 || index > count {
            return Err(ShardError {
                text: format!("{index}/{count}"),
                why: "need 1 ≤ i ≤ n",
            });
        }
        Ok(Self { index, count })
    }

    /// Whether trial `j` (0-based) is this shard's.
    pub fn holds(&self, j: usize) -> bool {
        j % self.count == self.index - 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    /// `i/n`, e.g. `3/10`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let refused = |why| ShardError {
            text: s.to_string(),
            why,
        };
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| refused("a shard is i/n, e.g. 3/10"))?;
        let i = i
            .trim()
            .parse()
            .map_err(|_| refused("the shard index is not a number"))?;
        let n = n
            .trim()
            .parse()
            .map_err(|_| refused("the shard count is not a number"))?;
        Shard::new(i, n).map_err(|e| refused(e.why))
    }
}

#[cfg(test)]
mod tests {
    use super::Shard;

    #[test]
    fn shards_partition_the_trials() {
        let shards: Vec<Shard> = (1..=3).map(|i| format!("{i}/3").parse().unwrap()).collect();
        for j in 0..20 {
            let owners = shards.iter().filter(|s| s.holds(j)).count();
            assert_eq!(owners, 1, "trial {j}");
        }
        assert!(Shard::WHOLE.holds(7));
        assert_eq!(shards[1].to_string(), "2/3");
    }

    #[test]
    fn malformed_shards_are_refused_with_the_text_and_the_reason() {
        for (text, why) in [
            ("3", "a shard is i/n"),
            ("x/3", "index is not a number"),
            ("1/y", "count is not a number"),
            ("0/3", "need 1 ≤ i ≤ n"),
            ("4/3", "need 1 ≤ i ≤ n"),
            ("1/0", "need 1 ≤ i ≤ n"),
        ] {
            let e = text.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains(text) && e.contains(why), "{text}: {e}");
        }
    }
}
