//! Typed errors of genome loading and validation.

use crate::genome::Layer;

/// Why a genome (from JSON or from parts) is not a valid CPPN genome.
///
/// Each variant names the node id or innovation number at fault.
#[derive(Debug, thiserror::Error)]
pub enum GenomeError {
    /// The text is not JSON of the genome's shape (syntax error, missing or
    /// unknown field, wrong type, number out of range).
    #[error("genome JSON does not parse: {0}")]
    Json(#[source] serde_json::Error),
    /// More genes than [`crate::MAX_GENES`].
    #[error("{genes} genes, more than the {} a genome may hold", crate::MAX_GENES)]
    TooManyGenes {
        /// Nodes and connections together.
        genes: usize,
    },
    /// A node names an activation function that does not exist.
    #[error("node {node}: unknown activation {name:?}")]
    UnknownActivation {
        /// Node id.
        node: u32,
        /// The unknown name as written.
        name: String,
    },
    /// A node names a layer other than `input`, `hidden` or `output`.
    #[error("node {node}: unknown layer {name:?} (expected input, hidden or output)")]
    UnknownLayer {
        /// Node id.
        node: u32,
        /// The unknown name as written.
        name: String,
    },
    /// Two node genes share an id.
    #[error("node id {id} appears more than once")]
    DuplicateNode {
        /// The repeated node id.
        id: u32,
    },
    /// A node of the fixed input/output layout (ids 0..=5) is missing.
    #[error("required node {id} ({expected:?}) is missing (ids 0..=4 are inputs, 5 is the output)")]
    MissingIoNode {
        /// The missing node id.
        id: u32,
        /// The layer that id must have.
        expected: Layer,
    },
    /// A node's layer does not fit the fixed layout: ids 0..=4 must be
    /// inputs, id 5 the output, every other id hidden.
    #[error("node {id} is on layer {found:?}, but the layout requires {expected:?}")]
    WrongLayer {
        /// Node id.
        id: u32,
        /// The layer the layout requires.
        expected: Layer,
        /// The layer the gene has.
        found: Layer,
    },
    /// Two connection genes share an innovation number.
    #[error("innovation {innovation} appears more than once")]
    DuplicateInnovation {
        /// The repeated innovation number.
        innovation: u64,
    },
    /// Two connection genes join the same (source, target) pair.
    #[error("connections {first} and {second} both join node {src} to node {dst}")]
    DuplicateConnection {
        /// Source node id.
        src: u32,
        /// Target node id.
        dst: u32,
        /// Innovation of the first gene.
        first: u64,
        /// Innovation of the second gene.
        second: u64,
    },
    /// A connection weight is NaN or infinite.
    #[error("connection {innovation}: weight {weight} is not finite")]
    NonFiniteWeight {
        /// Innovation of the connection.
        innovation: u64,
        /// The offending weight.
        weight: f64,
    },
    /// A connection names a node that is not in the genome.
    #[error("connection {innovation} refers to missing node {node}")]
    DanglingConnection {
        /// Innovation of the connection.
        innovation: u64,
        /// The missing node id.
        node: u32,
    },
    /// A connection ends in an input node.
    #[error("connection {innovation} ends in input node {node}")]
    ConnectionIntoInput {
        /// Innovation of the connection.
        innovation: u64,
        /// The input node id.
        node: u32,
    },
    /// A connection starts at the output node.
    #[error("connection {innovation} starts at output node {node}")]
    ConnectionFromOutput {
        /// Innovation of the connection.
        innovation: u64,
        /// The output node id.
        node: u32,
    },
    /// The connections (enabled or disabled) form a cycle through this node.
    #[error("the connections form a cycle through node {node}")]
    Cycle {
        /// A node on the cycle.
        node: u32,
    },
}

/// Why a [`crate::VariationConfig`] is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VariationConfigError {
    /// A probability is not in [0, 1].
    #[error("variation.{field} = {value}: a probability must be in [0, 1]")]
    Probability {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A standard deviation is negative or not finite.
    #[error("variation.{field} = {value}: a standard deviation must be finite and >= 0")]
    Sigma {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
    },
    /// The weight bound is not a finite number > 0.
    #[error("variation.weight_limit = {0}: must be a finite number > 0")]
    WeightLimit(f64),
}

/// Why a serialized [`crate::InnovationTracker`] is inconsistent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrackerError {
    /// A recorded innovation is not below the tracker's next innovation.
    #[error("recorded innovation {innovation} is not below next_inn {next}")]
    InnovationAhead {
        /// The recorded innovation.
        innovation: u64,
        /// The tracker's next innovation.
        next: u64,
    },
    /// A recorded node id is not below the tracker's next node id.
    #[error("recorded node {node} is not below next_node {next}")]
    NodeAhead {
        /// The recorded node id.
        node: u32,
        /// The tracker's next node id.
        next: u32,
    },
    /// A (source, target) pair or split innovation is recorded twice.
    #[error("structural mutation recorded twice: {what}")]
    Duplicate {
        /// Which record.
        what: String,
    },
}
