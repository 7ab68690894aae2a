//! A genome compiled into an evaluation plan.

use std::collections::BTreeMap;

use crate::activation::Activation;
use crate::genome::{BIAS_ID, Genome, NUM_INPUTS, OUTPUT_ID};

/// One non-input node of the plan: its value slot, activation and the range
/// of its incoming edges in [`Cppn::edges`].
#[derive(Clone, Debug, PartialEq)]
struct Step {
    slot: usize,
    activation: Activation,
    edges_start: usize,
    edges_end: usize,
}

/// A compiled CPPN: the nodes that feed the output, in topological order,
/// with their enabled incoming connections. Evaluation allocates nothing
/// and is deterministic (fixed summation order: connections by innovation).
///
/// Input slots 0..=3 hold (x1, y1, x2, y2), slot 4 the bias 1.0. Each node's
/// value is `activation(sum of weight * source value)`; a node without
/// enabled inputs is `activation(0)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cppn {
    steps: Vec<Step>,
    edges: Vec<(usize, f64)>,
    values: Vec<f64>,
    output_slot: usize,
}

impl Genome {
    /// Compiles the genome. Disabled connections and nodes with no enabled
    /// path to the output are left out.
    pub fn compile(&self) -> Cppn {
        // Nodes with an enabled path to the output, found backwards.
        let mut needed = std::collections::BTreeSet::from([OUTPUT_ID]);
        let mut stack = vec![OUTPUT_ID];
        while let Some(n) = stack.pop() {
            for c in self.conns().iter().filter(|c| c.enabled && c.target == n) {
                if needed.insert(c.source) {
                    stack.push(c.source);
                }
            }
        }
        // Kahn's algorithm over the needed non-input nodes, smallest id
        // first among the ready ones, so the plan is deterministic.
        let mut indegree: BTreeMap<u32, usize> = needed
            .iter()
            .filter(|&&id| id >= NUM_INPUTS)
            .map(|&id| (id, 0))
            .collect();
        for c in self.conns().iter().filter(|c| c.enabled) {
            if c.source >= NUM_INPUTS
                && needed.contains(&c.source)
                && let Some(d) = indegree.get_mut(&c.target)
            {
                *d += 1;
            }
        }
        let mut ready: std::collections::BTreeSet<u32> = indegree
            .iter()
            .filter(|&(_, &d)| d == 0)
            .map(|(&id, _)| id)
            .collect();
        let mut order = Vec::with_capacity(indegree.len());
        while let Some(id) = ready.pop_first() {
            order.push(id);
            for c in self.conns().iter().filter(|c| c.enabled && c.source == id) {
                if let Some(d) = indegree.get_mut(&c.target) {
                    *d -= 1;
                    if *d == 0 {
                        ready.insert(c.target);
                    }
                }
            }
        }
        debug_assert_eq!(order.len(), indegree.len(), "a valid genome is acyclic");

        let mut slot_of: BTreeMap<u32, usize> =
            (0..NUM_INPUTS).map(|id| (id, id as usize)).collect();
        for (i, &id) in order.iter().enumerate() {
            slot_of.insert(id, NUM_INPUTS as usize + i);
        }
        let mut steps = Vec::with_capacity(order.len());
        let mut edges = Vec::new();
        for &id in &order {
            let edges_start = edges.len();
            for c in self.conns().iter().filter(|c| c.enabled && c.target == id) {
                if let Some(&slot) = slot_of.get(&c.source) {
                    edges.push((slot, c.weight));
                }
            }
            let activation = self.node(id).map_or(Activation::Identity, |n| n.activation);
            steps.push(Step {
                slot: slot_of[&id],
                activation,
                edges_start,
                edges_end: edges.len(),
            });
        }
        Cppn {
            steps,
            edges,
            values: vec![0.0; NUM_INPUTS as usize + order.len()],
            output_slot: slot_of[&OUTPUT_ID],
        }
    }
}

impl Cppn {
    /// The CPPN output for a source neuron at (x1, y1) and a target neuron
    /// at (x2, y2). Finite for finite coordinates unless a weighted sum
    /// overflows `f64` (callers that need a finite weight should check).
    pub fn eval(&mut self, coords: [f64; 4]) -> f64 {
        self.values[..4].copy_from_slice(&coords);
        self.values[BIAS_ID as usize] = 1.0;
        for step in &self.steps {
            let sum: f64 = self.edges[step.edges_start..step.edges_end]
                .iter()
                .map(|&(src, w)| w * self.values[src])
                .sum();
            self.values[step.slot] = step.activation.apply(sum);
        }
        self.values[self.output_slot]
    }

    /// Number of non-input nodes evaluated per query.
    pub fn num_steps(&self) -> usize {
        self.steps.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::genome::{ConnGene, Layer, NodeGene};

    #[test]
    fn evaluates_a_hand_made_network() {
        // out = 2*x1 - 0.5*bias + 3*sin(y2 + x2) + 0*gauss(...)(disabled path)
        let mut nodes = Genome::io_nodes();
        nodes.push(NodeGene {
            id: 6,
            activation: Activation::Sin,
            layer: Layer::Hidden,
        });
        nodes.push(NodeGene {
            id: 7,
            activation: Activation::Gauss,
            layer: Layer::Hidden,
        });
        let c = |source, target, weight, enabled, innovation| ConnGene {
            source,
            target,
            weight,
            enabled,
            innovation,
        };
        let g = Genome::new(
            nodes,
            vec![
                c(0, 5, 2.0, true, 0),
                c(4, 5, -0.5, true, 4),
                c(3, 6, 1.0, true, 6),
                c(2, 6, 1.0, true, 7),
                c(6, 5, 3.0, true, 8),
                c(1, 7, 1.0, true, 9),
                c(7, 5, 10.0, false, 10),
            ],
        )
        .unwrap();
        let mut cppn = g.compile();
        assert_eq!(
            cppn.num_steps(),
            2,
            "node 7 has no enabled path to the output"
        );
        let (x1, y1, x2, y2): (f64, f64, f64, f64) = (0.3, -0.5, -1.0, 0.5);
        let expected = 2.0 * x1 - 0.5 + 3.0 * (y2 + x2).sin();
        let got = cppn.eval([x1, y1, x2, y2]);
        assert!((got - expected).abs() < 1e-12, "{got} vs {expected}");
        assert_eq!(cppn.eval([x1, y1, x2, y2]).to_bits(), got.to_bits());
    }

    #[test]
    fn output_without_inputs_is_zero() {
        let g = Genome::new(Genome::io_nodes(), vec![]).unwrap();
        assert_eq!(g.compile().eval([1.0, 2.0, 3.0, 4.0]), 0.0);
    }
}
