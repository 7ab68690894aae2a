//! [`Robots`]: a set of robot slots given on a command line.

use std::collections::BTreeSet;

/// A set of robot slots, as the command lines take it: `all`, `none` or a
/// list like `0,3,7`: whose topics `bag_recorder --robots` records, and
/// whose observers `physics_node`/`controller_node --await-observers`
/// wait for before a window.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Robots {
    /// Every slot of every roster.
    All,
    /// These slots.
    Slots(BTreeSet<usize>),
}

impl Robots {
    /// Whether slot `k` is in the set.
    pub fn covers(&self, k: usize) -> bool {
        match self {
            Self::All => true,
            Self::Slots(s) => s.contains(&k),
        }
    }

    /// Whether the set is empty (`none`).
    pub fn is_none(&self) -> bool {
        matches!(self, Self::Slots(s) if s.is_empty())
    }
}

impl std::str::FromStr for Robots {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "all" => Ok(Self::All),
            "none" | "" => Ok(Self::Slots(BTreeSet::new())),
            list => list
                .split(',')
                .map(|p| {
                    p.trim().parse::<usize>().map_err(|_| {
                        format!("robots: {p:?} is not a slot number; allowed: all, none, or slots like 0,3,7")
                    })
                })
                .collect::<Result<BTreeSet<_>, _>>()
                .map(Self::Slots),
        }
    }
}

impl std::fmt::Display for Robots {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::All => write!(f, "all"),
            Self::Slots(s) if s.is_empty() => write!(f, "none"),
            Self::Slots(s) => {
                let list: Vec<String> = s.iter().map(usize::to_string).collect();
                write!(f, "{}", list.join(","))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_all_none_and_lists_and_prints_them_back() {
        for text in ["all", "none", "0,3,7"] {
            let r: Robots = text.parse().unwrap();
            assert_eq!(r.to_string(), text);
        }
        let r: Robots = "3, 0".parse().unwrap();
        assert!(r.covers(0) && r.covers(3) && !r.covers(1));
        assert!(Robots::All.covers(99) && !Robots::All.is_none());
        assert!("none".parse::<Robots>().unwrap().is_none());
        let e = "0,x".parse::<Robots>().unwrap_err();
        assert!(e.contains("\"x\"") && e.contains("all, none"), "{e}");
    }
}
