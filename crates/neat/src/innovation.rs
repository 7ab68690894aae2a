//! Historical markings: one innovation tracker per run.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

use crate::error::TrackerError;
use crate::genome::{FIRST_HIDDEN_ID, Genome};

/// What splitting one connection yields, the same for every genome of a
/// run that splits that connection.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SplitRecord {
    /// Innovation of the connection that was split.
    #[serde(rename = "inn")]
    pub split: u64,
    /// Id of the new hidden node.
    pub node: u32,
    /// Innovation of the connection source -> new node.
    #[serde(rename = "in_inn")]
    pub in_innovation: u64,
    /// Innovation of the connection new node -> target.
    #[serde(rename = "out_inn")]
    pub out_innovation: u64,
}

/// Hands out innovation numbers and hidden node ids so that the same
/// structural mutation within a run always gets the same numbers (NEAT's
/// historical markings): a connection (source, target) always gets the same
/// innovation, and splitting connection `k` always yields the same node id
/// and the same two innovations.
///
/// Records live for the whole run (no per-generation reset), in `BTreeMap`s
/// so that serialization and iteration are deterministic. Serializes to
/// JSON for checkpoints: `{"next_inn":..,"next_node":..,"conns":[{"src",
/// "dst","inn"}],"splits":[{"inn","node","in_inn","out_inn"}]}`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "TrackerRepr", into = "TrackerRepr")]
pub struct InnovationTracker {
    next_innovation: u64,
    next_node: u32,
    connections: BTreeMap<(u32, u32), u64>,
    splits: BTreeMap<u64, SplitRecord>,
}

impl Default for InnovationTracker {
    fn default() -> Self {
        InnovationTracker::new()
    }
}

impl InnovationTracker {
    /// A fresh tracker: innovations from 0, hidden node ids from
    /// [`FIRST_HIDDEN_ID`].
    pub fn new() -> InnovationTracker {
        InnovationTracker {
            next_innovation: 0,
            next_node: FIRST_HIDDEN_ID,
            connections: BTreeMap::new(),
            splits: BTreeMap::new(),
        }
    }

    /// The innovation of connection `source -> target`, allocated on first
    /// use.
    pub fn connection(&mut self, source: u32, target: u32) -> u64 {
        if let Some(&inn) = self.connections.get(&(source, target)) {
            return inn;
        }
        let inn = self.allocate_innovation();
        self.connections.insert((source, target), inn);
        inn
    }

    /// The innovation of `source -> target` if it was ever allocated.
    pub fn peek_connection(&self, source: u32, target: u32) -> Option<u64> {
        self.connections.get(&(source, target)).copied()
    }

    /// The outcome of splitting connection `innovation` (which joins
    /// `source` to `target`), allocated on first use. The two new
    /// connections are also recorded as (source, node) and (node, target)
    /// pairs, so a later add-connection of the same pair reuses them.
    pub fn split(&mut self, innovation: u64, source: u32, target: u32) -> SplitRecord {
        if let Some(&record) = self.splits.get(&innovation) {
            return record;
        }
        let node = self.next_node;
        self.next_node += 1;
        let in_innovation = self.connection(source, node);
        let out_innovation = self.connection(node, target);
        let record = SplitRecord {
            split: innovation,
            node,
            in_innovation,
            out_innovation,
        };
        self.splits.insert(innovation, record);
        record
    }

    /// The outcome of splitting `innovation` if that split ever happened.
    pub fn peek_split(&self, innovation: u64) -> Option<SplitRecord> {
        self.splits.get(&innovation).copied()
    }

    /// Registers a genome that did not come from this tracker (loaded from
    /// a file, say): its (source, target) pairs are recorded where not yet
    /// known, and the counters move past its largest innovation and node
    /// id, so later mutations cannot collide with its genes.
    pub fn observe(&mut self, genome: &Genome) {
        for c in genome.conns() {
            self.connections
                .entry((c.source, c.target))
                .or_insert(c.innovation);
            self.next_innovation = self.next_innovation.max(c.innovation.saturating_add(1));
        }
        if let Some(last) = genome.nodes().last() {
            self.next_node = self.next_node.max(last.id.saturating_add(1));
        }
    }

    /// The innovation the next new structure will get.
    pub fn next_innovation(&self) -> u64 {
        self.next_innovation
    }

    /// The id the next new hidden node will get.
    pub fn next_node_id(&self) -> u32 {
        self.next_node
    }

    fn allocate_innovation(&mut self) -> u64 {
        let inn = self.next_innovation;
        self.next_innovation += 1;
        inn
    }
}

#[derive(Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrackerRepr {
    next_inn: u64,
    next_node: u32,
    conns: Vec<PairRepr>,
    splits: Vec<SplitRecord>,
}

#[derive(Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PairRepr {
    src: u32,
    dst: u32,
    inn: u64,
}

impl From<InnovationTracker> for TrackerRepr {
    fn from(t: InnovationTracker) -> TrackerRepr {
        TrackerRepr {
            next_inn: t.next_innovation,
            next_node: t.next_node,
            conns: t
                .connections
                .iter()
                .map(|(&(src, dst), &inn)| PairRepr { src, dst, inn })
                .collect(),
            splits: t.splits.values().copied().collect(),
        }
    }
}

impl TryFrom<TrackerRepr> for InnovationTracker {
    type Error = TrackerError;

    fn try_from(r: TrackerRepr) -> Result<InnovationTracker, TrackerError> {
        let ahead = |innovation: u64| {
            if innovation >= r.next_inn {
                Err(TrackerError::InnovationAhead {
                    innovation,
                    next: r.next_inn,
                })
            } else {
                Ok(())
            }
        };
        let mut connections = BTreeMap::new();
        let mut used = BTreeSet::new();
        for p in &r.conns {
            ahead(p.inn)?;
            if connections.insert((p.src, p.dst), p.inn).is_some() || !used.insert(p.inn) {
                return Err(TrackerError::Duplicate {
                    what: format!("connection {} -> {} (innovation {})", p.src, p.dst, p.inn),
                });
            }
        }
        let mut splits = BTreeMap::new();
        for s in &r.splits {
            for inn in [s.split, s.in_innovation, s.out_innovation] {
                ahead(inn)?;
            }
            if s.node >= r.next_node {
                return Err(TrackerError::NodeAhead {
                    node: s.node,
                    next: r.next_node,
                });
            }
            if splits.insert(s.split, *s).is_some() {
                return Err(TrackerError::Duplicate {
                    what: format!("split of innovation {}", s.split),
                });
            }
        }
        Ok(InnovationTracker {
            next_innovation: r.next_inn,
            next_node: r.next_node,
            connections,
            splits,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_pair_same_innovation() {
        let mut t = InnovationTracker::new();
        let a = t.connection(0, 5);
        let b = t.connection(1, 5);
        assert_ne!(a, b);
        assert_eq!(t.connection(0, 5), a);
        assert_eq!(t.peek_connection(1, 5), Some(b));
        assert_eq!(t.peek_connection(2, 5), None);
    }

    #[test]
    fn same_split_same_node_and_innovations() {
        let mut t = InnovationTracker::new();
        let k = t.connection(0, 5);
        let s1 = t.split(k, 0, 5);
        let s2 = t.split(k, 0, 5);
        assert_eq!(s1, s2);
        assert_eq!(s1.node, FIRST_HIDDEN_ID);
        assert_eq!(t.peek_connection(0, s1.node), Some(s1.in_innovation));
        assert_eq!(t.peek_connection(s1.node, 5), Some(s1.out_innovation));
        // Another split gets another node.
        let k2 = t.connection(1, 5);
        assert_ne!(t.split(k2, 1, 5).node, s1.node);
    }

    #[test]
    fn json_round_trip_and_rejects_inconsistent() {
        let mut t = InnovationTracker::new();
        let k = t.connection(0, 5);
        t.split(k, 0, 5);
        t.connection(3, 5);
        let json = serde_json::to_string(&t).unwrap();
        let back: InnovationTracker = serde_json::from_str(&json).unwrap();
        assert_eq!(back, t);
        let bad = r#"{"next_inn":1,"next_node":6,"conns":[{"src":0,"dst":5,"inn":3}],"splits":[]}"#;
        assert!(serde_json::from_str::<InnovationTracker>(bad).is_err());
        let dup = r#"{"next_inn":4,"next_node":6,"conns":[{"src":0,"dst":5,"inn":1},{"src":0,"dst":5,"inn":2}],"splits":[]}"#;
        assert!(serde_json::from_str::<InnovationTracker>(dup).is_err());
        let node = r#"{"next_inn":4,"next_node":6,"conns":[],"splits":[{"inn":0,"node":6,"in_inn":1,"out_inn":2}]}"#;
        assert!(serde_json::from_str::<InnovationTracker>(node).is_err());
    }
}
