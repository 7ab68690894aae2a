//! The CPPN genome: node and connection genes, validation and JSON.

use serde::{Deserialize, Serialize};

use crate::activation::Activation;
use crate::error::GenomeError;

/// Number of CPPN inputs: x1, y1, x2, y2 and the bias.
pub const NUM_INPUTS: u32 = 5;
/// Node id of the bias input (its value is always 1.0).
pub const BIAS_ID: u32 = 4;
/// Node id of the single output (the substrate weight).
pub const OUTPUT_ID: u32 = 5;
/// The first id a hidden node can have.
pub const FIRST_HIDDEN_ID: u32 = 6;
/// Activation of the output node.
///
/// Identity, so the CPPN output (the substrate weight) is unbounded and the
/// pruning threshold acts on the raw weighted sum; a bounded output function
/// (tanh, sigmoid) would cap every substrate weight at 1.
pub const OUTPUT_ACTIVATION: Activation = Activation::Identity;

/// Which layer of the CPPN a node is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layer {
    /// One of the five inputs (ids 0..=4).
    Input,
    /// A hidden node (id >= 6).
    Hidden,
    /// The output (id 5).
    Output,
}

impl Layer {
    /// The JSON name of the layer.
    pub fn name(self) -> &'static str {
        match self {
            Layer::Input => "input",
            Layer::Hidden => "hidden",
            Layer::Output => "output",
        }
    }

    /// Parses a JSON name; `None` when the name is unknown.
    pub fn from_name(name: &str) -> Option<Layer> {
        [Layer::Input, Layer::Hidden, Layer::Output]
            .into_iter()
            .find(|l| l.name() == name)
    }

    /// The layer the fixed layout requires for node `id`.
    pub fn required_for(id: u32) -> Layer {
        match id {
            0..NUM_INPUTS => Layer::Input,
            OUTPUT_ID => Layer::Output,
            _ => Layer::Hidden,
        }
    }
}

/// A node gene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NodeGene {
    /// Node id: 0..=3 the coordinates x1, y1, x2, y2, 4 the bias, 5 the
    /// output, >= 6 hidden.
    pub id: u32,
    /// Activation function. Inputs ignore it (their value is the input).
    #[serde(rename = "act")]
    pub activation: Activation,
    /// Layer of the node.
    pub layer: Layer,
}

/// A connection gene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ConnGene {
    /// Source node id.
    #[serde(rename = "src")]
    pub source: u32,
    /// Target node id.
    #[serde(rename = "dst")]
    pub target: u32,
    /// Weight (always finite in a valid genome).
    #[serde(rename = "w")]
    pub weight: f64,
    /// Whether the connection takes part in evaluation.
    #[serde(rename = "on")]
    pub enabled: bool,
    /// Historical marking (NEAT innovation number).
    #[serde(rename = "inn")]
    pub innovation: u64,
}

/// A valid CPPN genome.
///
/// Invariants, checked by every constructor and kept by every operator:
/// nodes 0..=4 are inputs and 5 the output, all other nodes hidden; node
/// ids and innovations unique; every connection joins existing nodes, never
/// ends in an input nor starts at the output; at most one gene per
/// (source, target) pair; weights finite; the graph of **all** connection
/// genes, enabled or not, is acyclic (so re-enabling a gene can never make
/// a cycle). Nodes are kept sorted by id, connections by innovation, so the
/// JSON form is canonical.
///
/// JSON: `{"nodes":[{"id":0,"act":"identity","layer":"input"},...],
/// "conns":[{"src":0,"dst":5,"w":0.5,"on":true,"inn":0},...]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawGenome")]
pub struct Genome {
    pub(crate) nodes: Vec<NodeGene>,
    pub(crate) conns: Vec<ConnGene>,
}

impl Genome {
    /// Builds a genome from genes in any order, validating it.
    pub fn new(mut nodes: Vec<NodeGene>, mut conns: Vec<ConnGene>) -> Result<Genome, GenomeError> {
        nodes.sort_by_key(|n| n.id);
        conns.sort_by_key(|c| c.innovation);
        let genome = Genome { nodes, conns };
        genome.validate()?;
        Ok(genome)
    }

    /// The six fixed nodes: inputs 0..=4 (identity) and the output.
    pub fn io_nodes() -> Vec<NodeGene> {
        (0..=OUTPUT_ID)
            .map(|id| NodeGene {
                id,
                activation: if id == OUTPUT_ID {
                    OUTPUT_ACTIVATION
                } else {
                    Activation::Identity
                },
                layer: Layer::required_for(id),
            })
            .collect()
    }

    /// Node genes, sorted by id.
    pub fn nodes(&self) -> &[NodeGene] {
        &self.nodes
    }

    /// Connection genes, sorted by innovation.
    pub fn conns(&self) -> &[ConnGene] {
        &self.conns
    }

    /// The node with this id, if any.
    pub fn node(&self, id: u32) -> Option<&NodeGene> {
        self.nodes
            .binary_search_by_key(&id, |n| n.id)
            .ok()
            .map(|i| &self.nodes[i])
    }

    /// The connection with this innovation, if any.
    pub fn conn(&self, innovation: u64) -> Option<&ConnGene> {
        self.conns
            .binary_search_by_key(&innovation, |c| c.innovation)
            .ok()
            .map(|i| &self.conns[i])
    }

    /// Number of hidden nodes.
    pub fn num_hidden(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| n.layer == Layer::Hidden)
            .count()
    }

    /// Number of enabled connections.
    pub fn num_enabled(&self) -> usize {
        self.conns.iter().filter(|c| c.enabled).count()
    }

    /// Whether a gene joins `source` to `target` (enabled or not).
    pub fn has_pair(&self, source: u32, target: u32) -> bool {
        self.conns
            .iter()
            .any(|c| c.source == source && c.target == target)
    }

    /// Checks every invariant listed on [`Genome`]; the first violation
    /// found (nodes first, then connections in innovation order, then
    /// cycles) is returned.
    pub fn validate(&self) -> Result<(), GenomeError> {
        validate_sorted(&self.nodes, &self.conns)
    }

    /// Canonical compact JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self)
            .expect("invariant: a Genome is plain structs with string keys and finite floats, which serde_json always serializes")
    }

    /// Parses and validates a genome from JSON. Never panics; every problem
    /// is a [`GenomeError`] variant.
    pub fn from_json(text: &str) -> Result<Genome, GenomeError> {
        let raw: RawGenome = serde_json::from_str(text).map_err(GenomeError::Json)?;
        Genome::try_from(raw)
    }
}

fn validate_sorted(nodes: &[NodeGene], conns: &[ConnGene]) -> Result<(), GenomeError> {
    for pair in nodes.windows(2) {
        if pair[0].id == pair[1].id {
            return Err(GenomeError::DuplicateNode { id: pair[0].id });
        }
    }
    for n in nodes {
        let expected = Layer::required_for(n.id);
        if n.layer != expected {
            return Err(GenomeError::WrongLayer {
                id: n.id,
                expected,
                found: n.layer,
            });
        }
    }
    let layer_of = |id: u32| {
        nodes
            .binary_search_by_key(&id, |n| n.id)
            .ok()
            .map(|i| nodes[i].layer)
    };
    for id in 0..=OUTPUT_ID {
        if layer_of(id).is_none() {
            return Err(GenomeError::MissingIoNode {
                id,
                expected: Layer::required_for(id),
            });
        }
    }
    for pair in conns.windows(2) {
        if pair[0].innovation == pair[1].innovation {
            return Err(GenomeError::DuplicateInnovation {
                innovation: pair[0].innovation,
            });
        }
    }
    let mut pairs = std::collections::BTreeMap::new();
    for c in conns {
        if !c.weight.is_finite() {
            return Err(GenomeError::NonFiniteWeight {
                innovation: c.innovation,
                weight: c.weight,
            });
        }
        for node in [c.source, c.target] {
            if layer_of(node).is_none() {
                return Err(GenomeError::DanglingConnection {
                    innovation: c.innovation,
                    node,
                });
            }
        }
        if layer_of(c.target) == Some(Layer::Input) {
            return Err(GenomeError::ConnectionIntoInput {
                innovation: c.innovation,
                node: c.target,
            });
        }
        if layer_of(c.source) == Some(Layer::Output) {
            return Err(GenomeError::ConnectionFromOutput {
                innovation: c.innovation,
                node: c.source,
            });
        }
        if let Some(first) = pairs.insert((c.source, c.target), c.innovation) {
            return Err(GenomeError::DuplicateConnection {
                src: c.source,
                dst: c.target,
                first,
                second: c.innovation,
            });
        }
    }
    if let Some(node) = find_cycle(nodes, conns) {
        return Err(GenomeError::Cycle { node });
    }
    Ok(())
}

/// A node on a directed cycle of `conns` (all genes), if there is one.
/// Iterative depth-first search in id order, so the answer is deterministic.
/// Assumes every connection endpoint is in `nodes`.
fn find_cycle(nodes: &[NodeGene], conns: &[ConnGene]) -> Option<u32> {
    let index = |id: u32| nodes.binary_search_by_key(&id, |n| n.id).ok();
    let mut adjacency: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
    for c in conns {
        if let (Some(s), Some(t)) = (index(c.source), index(c.target)) {
            adjacency[s].push(t);
        }
    }
    // 0 = unvisited, 1 = on the current path, 2 = finished.
    let mut state = vec![0u8; nodes.len()];
    for start in 0..nodes.len() {
        if state[start] != 0 {
            continue;
        }
        let mut stack = vec![(start, 0usize)];
        state[start] = 1;
        while let Some(&mut (node, ref mut next)) = stack.last_mut() {
            if let Some(&child) = adjacency[node].get(*next) {
                *next += 1;
                match state[child] {
                    0 => {
                        state[child] = 1;
                        stack.push((child, 0));
                    }
                    1 => return Some(nodes[child].id),
                    _ => {}
                }
            } else {
                state[node] = 2;
                stack.pop();
            }
        }
    }
    None
}

/// The most genes (nodes and connections) a genome read from JSON may
/// hold: far more than evolution grows in these runs (tens), few enough
/// that a genome from a peer cannot make decoding slow.
pub const MAX_GENES: usize = 4096;

/// The JSON shape before validation; activation and layer as plain
/// strings so an unknown name becomes a typed error naming the node.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGenome {
    nodes: Vec<RawNode>,
    conns: Vec<RawConn>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNode {
    id: u32,
    act: String,
    layer: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConn {
    src: u32,
    dst: u32,
    w: f64,
    on: bool,
    inn: u64,
}

impl TryFrom<RawGenome> for Genome {
    type Error = GenomeError;

    fn try_from(raw: RawGenome) -> Result<Genome, GenomeError> {
        let genes = raw.nodes.len() + raw.conns.len();
        if genes > MAX_GENES {
            return Err(GenomeError::TooManyGenes { genes });
        }
        let mut nodes = Vec::with_capacity(raw.nodes.len());
        for n in raw.nodes {
            let activation =
                Activation::from_name(&n.act).ok_or_else(|| GenomeError::UnknownActivation {
                    node: n.id,
                    name: n.act.clone(),
                })?;
            let layer = Layer::from_name(&n.layer).ok_or_else(|| GenomeError::UnknownLayer {
                node: n.id,
                name: n.layer.clone(),
            })?;
            nodes.push(NodeGene {
                id: n.id,
                activation,
                layer,
            });
        }
        let conns = raw
            .conns
            .into_iter()
            .map(|c| ConnGene {
                source: c.src,
                target: c.dst,
                weight: c.w,
                enabled: c.on,
                innovation: c.inn,
            })
            .collect();
        Genome::new(nodes, conns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn conn(source: u32, target: u32, weight: f64, innovation: u64) -> ConnGene {
        ConnGene {
            source,
            target,
            weight,
            enabled: true,
            innovation,
        }
    }

    fn hidden(id: u32, activation: Activation) -> NodeGene {
        NodeGene {
            id,
            activation,
            layer: Layer::Hidden,
        }
    }

    fn with_hidden(extra: Vec<NodeGene>) -> Vec<NodeGene> {
        let mut nodes = Genome::io_nodes();
        nodes.extend(extra);
        nodes
    }

    fn sample() -> Genome {
        Genome::new(
            with_hidden(vec![hidden(6, Activation::Sin)]),
            vec![
                conn(0, 5, 0.5, 0),
                conn(4, 5, -1.25, 4),
                conn(0, 6, 1.0, 7),
                conn(6, 5, 0.1 + 0.2, 8),
            ],
        )
        .unwrap()
    }

    #[test]
    fn json_round_trip_is_exact_and_canonical() {
        let g = sample();
        let json = g.to_json();
        assert!(json.starts_with(r#"{"nodes":[{"id":0,"act":"identity","layer":"input"}"#));
        assert!(json.contains(r#"{"src":0,"dst":6,"w":1.0,"on":true,"inn":7}"#));
        let back = Genome::from_json(&json).unwrap();
        assert_eq!(back, g);
        assert_eq!(back.to_json(), json);
        // serde's Deserialize validates the same way.
        let via_serde: Genome = serde_json::from_str(&json).unwrap();
        assert_eq!(via_serde, g);
        // Gene order in the file does not matter.
        let mut shuffled = g.clone();
        shuffled.nodes.reverse();
        shuffled.conns.reverse();
        let text = serde_json::to_string(&shuffled).unwrap();
        assert_eq!(Genome::from_json(&text).unwrap(), g);
    }

    fn err(nodes: Vec<NodeGene>, conns: Vec<ConnGene>) -> GenomeError {
        Genome::new(nodes, conns).unwrap_err()
    }

    #[test]
    fn duplicate_node_is_rejected() {
        let e = err(
            with_hidden(vec![hidden(7, Activation::Abs), hidden(7, Activation::Sin)]),
            vec![],
        );
        assert!(matches!(e, GenomeError::DuplicateNode { id: 7 }), "{e}");
    }

    #[test]
    fn missing_io_node_is_rejected() {
        let mut nodes = Genome::io_nodes();
        nodes.retain(|n| n.id != 3);
        let e = err(nodes, vec![]);
        assert!(
            matches!(
                e,
                GenomeError::MissingIoNode {
                    id: 3,
                    expected: Layer::Input
                }
            ),
            "{e}"
        );
        let mut nodes = Genome::io_nodes();
        nodes.retain(|n| n.id != OUTPUT_ID);
        let e = err(nodes, vec![]);
        assert!(matches!(e, GenomeError::MissingIoNode { id: 5, .. }), "{e}");
    }

    #[test]
    fn wrong_layer_is_rejected() {
        let mut nodes = Genome::io_nodes();
        nodes[2].layer = Layer::Hidden;
        let e = err(nodes, vec![]);
        assert!(
            matches!(
                e,
                GenomeError::WrongLayer {
                    id: 2,
                    expected: Layer::Input,
                    found: Layer::Hidden
                }
            ),
            "{e}"
        );
        let mut extra = hidden(9, Activation::Sin);
        extra.layer = Layer::Output;
        let e = err(with_hidden(vec![extra]), vec![]);
        assert!(
            matches!(
                e,
                GenomeError::WrongLayer {
                    id: 9,
                    expected: Layer::Hidden,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn duplicate_innovation_is_rejected() {
        let e = err(
            Genome::io_nodes(),
            vec![conn(0, 5, 1.0, 3), conn(1, 5, 1.0, 3)],
        );
        assert!(
            matches!(e, GenomeError::DuplicateInnovation { innovation: 3 }),
            "{e}"
        );
    }

    #[test]
    fn duplicate_pair_is_rejected() {
        let e = err(
            Genome::io_nodes(),
            vec![conn(0, 5, 1.0, 1), conn(0, 5, 2.0, 2)],
        );
        assert!(
            matches!(
                e,
                GenomeError::DuplicateConnection {
                    src: 0,
                    dst: 5,
                    first: 1,
                    second: 2
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn non_finite_weight_is_rejected() {
        for w in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = err(Genome::io_nodes(), vec![conn(0, 5, w, 11)]);
            assert!(
                matches!(e, GenomeError::NonFiniteWeight { innovation: 11, .. }),
                "{e}"
            );
        }
    }

    #[test]
    fn dangling_connection_is_rejected() {
        let e = err(Genome::io_nodes(), vec![conn(0, 42, 1.0, 2)]);
        assert!(
            matches!(
                e,
                GenomeError::DanglingConnection {
                    innovation: 2,
                    node: 42
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn connection_into_input_or_from_output_is_rejected() {
        let e = err(Genome::io_nodes(), vec![conn(0, 1, 1.0, 2)]);
        assert!(
            matches!(
                e,
                GenomeError::ConnectionIntoInput {
                    innovation: 2,
                    node: 1
                }
            ),
            "{e}"
        );
        let e = err(
            with_hidden(vec![hidden(6, Activation::Sin)]),
            vec![conn(5, 6, 1.0, 4)],
        );
        assert!(
            matches!(
                e,
                GenomeError::ConnectionFromOutput {
                    innovation: 4,
                    node: 5
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn cycles_are_rejected_even_through_disabled_genes() {
        let nodes = with_hidden(vec![
            hidden(6, Activation::Sin),
            hidden(7, Activation::Tanh),
        ]);
        let mut back = conn(7, 6, 1.0, 3);
        back.enabled = false;
        let e = err(
            nodes.clone(),
            vec![
                conn(0, 6, 1.0, 1),
                conn(6, 7, 1.0, 2),
                back,
                conn(7, 5, 1.0, 4),
            ],
        );
        assert!(matches!(e, GenomeError::Cycle { node: 6 | 7 }), "{e}");
        let e = err(nodes, vec![conn(6, 6, 1.0, 1)]);
        assert!(matches!(e, GenomeError::Cycle { node: 6 }), "{e}");
    }

    #[test]
    fn json_specific_errors() {
        let json = sample().to_json();
        let conn = r#"{"dst":5,"inn":0,"on":true,"src":0,"w":0.5}"#;
        let many = format!(
            r#"{{"nodes":[],"conns":[{}]}}"#,
            vec![conn; MAX_GENES + 1].join(",")
        );
        let e = Genome::from_json(&many).unwrap_err();
        assert!(
            matches!(e, GenomeError::TooManyGenes { genes } if genes == MAX_GENES + 1),
            "{e}"
        );
        let bad_act = json.replacen(r#""act":"sin""#, r#""act":"step""#, 1);
        let e = Genome::from_json(&bad_act).unwrap_err();
        assert!(
            matches!(&e, GenomeError::UnknownActivation { node: 6, name } if name == "step"),
            "{e}"
        );
        let bad_layer = json.replacen(r#""layer":"hidden""#, r#""layer":"middle""#, 1);
        let e = Genome::from_json(&bad_layer).unwrap_err();
        assert!(
            matches!(&e, GenomeError::UnknownLayer { node: 6, name } if name == "middle"),
            "{e}"
        );
        for text in [
            "",
            "null",
            "{",
            r#"{"nodes":[]}"#,
            r#"{"nodes":[],"conns":[],"extra":1}"#,
            &json.replacen(r#""w":0.5"#, r#""w":1e999"#, 1),
            &json.replacen(r#""w":0.5"#, r#""w":"0.5""#, 1),
            &json.replacen(r#""id":6"#, r#""id":-6"#, 1),
        ] {
            let e = Genome::from_json(text).unwrap_err();
            assert!(matches!(e, GenomeError::Json(_)), "{text}: {e}");
        }
        // The serde path reports the same problems as a serde error.
        assert!(serde_json::from_str::<Genome>(&bad_act).is_err());
    }

    #[test]
    fn accessors() {
        let g = sample();
        assert_eq!(g.num_hidden(), 1);
        assert_eq!(g.num_enabled(), 4);
        assert!(g.has_pair(0, 6));
        assert!(!g.has_pair(6, 0));
        assert_eq!(g.node(6).map(|n| n.activation), Some(Activation::Sin));
        assert_eq!(g.conn(8).map(|c| c.target), Some(5));
        assert!(g.conn(5).is_none());
    }
}
