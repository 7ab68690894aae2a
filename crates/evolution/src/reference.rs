//! `compat.reference_loop`: the authors' published generation order, as an
//! opt-in ablation (docs/reproduction.md), never the method.
//!
//! Their loop builds the mating window's arena from the population before
//! death selection (last generation's survivors, then its newborns, in list
//! order, each body at that individual's position) and only then selects
//! who dies. The survivors then drive the bodies by their place in the
//! survivor list: survivor k drives body k, whichever individual that body
//! was spawned for, and the bodies past the last survivor stand idle. After
//! the window, pairing reads body k's end position for survivor k, while
//! the position (and yaw) a survivor carries on, which its offspring spawn
//! near and its next body starts from, is read from its own body.
//!
//! The engine keeps this by carrying, from one generation to the next,
//! the [`ReferenceBodies`] of the population before its death selection.

use neat::Genome;
use serde::{Deserialize, Serialize};
use world::Vec2;

use crate::engine::{Individual, WindowRobot};

/// The next window's bodies under `compat.reference_loop`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceBodies {
    /// Start position of each body, m, in the list order of the population
    /// before death selection.
    pub positions: Vec<Vec2>,
    /// Start yaw of each body, rad.
    pub yaws: Vec<f64>,
    /// The id of the individual each body was spawned for.
    pub ids: Vec<u64>,
    /// For each survivor, in population order, the index of its own body.
    pub own: Vec<usize>,
}

impl ReferenceBodies {
    /// One body per individual, each its own: the method's window, and the
    /// reference loop's first (which follows no death selection).
    pub fn identity(population: &[Individual]) -> Self {
        Self {
            positions: population.iter().map(|i| i.position).collect(),
            yaws: population.iter().map(|i| i.yaw).collect(),
            ids: population.iter().map(|i| i.id).collect(),
            own: (0..population.len()).collect(),
        }
    }

    /// The bodies of the population before death selection (`everyone`, in
    /// list order) and where each survivor's own body is (`dead[i]`: index
    /// i of `everyone` dies).
    pub fn before_death(everyone: &[Individual], dead: &[bool]) -> Self {
        Self {
            positions: everyone.iter().map(|i| i.position).collect(),
            yaws: everyone.iter().map(|i| i.yaw).collect(),
            ids: everyone.iter().map(|i| i.id).collect(),
            own: (0..everyone.len()).filter(|&i| !dead[i]).collect(),
        }
    }

    /// Bodies in the window.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Whether these bodies fit `population` (the survivors they were
    /// recorded with).
    pub fn fits(&self, population: &[Individual]) -> bool {
        let n = self.len();
        self.yaws.len() == n
            && self.ids.len() == n
            && self.own.len() == population.len()
            && population.len() <= n
            && self
                .own
                .iter()
                .zip(population)
                .all(|(&b, ind)| b < n && self.ids[b] == ind.id)
    }

    /// The window's robots: body k at its start pose, driven by survivor k
    /// (its genome, id and assigned zone); the bodies past the survivors
    /// are idle, named by the ids of those who died, in list order, and
    /// run `idle` (a genome whose controller holds every joint at 0 rad).
    pub fn window_robots<'a>(
        &self,
        population: &'a [Individual],
        idle: &'a Genome,
    ) -> Vec<WindowRobot<'a>> {
        let mut owned = vec![false; self.len()];
        for &b in &self.own {
            owned[b] = true;
        }
        let mut dead = self
            .ids
            .iter()
            .zip(owned)
            .filter(|(_, owned)| !owned)
            .map(|(&id, _)| id);
        (0..self.len())
            .map(|k| match population.get(k) {
                Some(ind) => WindowRobot {
                    id: ind.id,
                    genome: &ind.genome,
                    position: self.positions[k],
                    yaw: self.yaws[k],
                    zone: ind.zone,
                },
                None => WindowRobot {
                    id: dead.next().unwrap_or(self.ids[k]),
                    genome: idle,
                    position: self.positions[k],
                    yaw: self.yaws[k],
                    zone: None,
                },
            })
            .collect()
    }
}

/// The genome of an idle body: no connection, so its CPPN gives every
/// substrate weight 0 and the controller's targets are all 0 rad (the
/// authors' idle bodies keep MuJoCo's initial control of 0, which their
/// position servos hold as 0 rad).
pub fn idle_genome() -> Genome {
    Genome::new(Genome::io_nodes(), Vec::new())
        .expect("invariant: the six fixed nodes without connections are a valid genome")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ind(id: u64, x: f64) -> Individual {
        Individual {
            id,
            genome: idle_genome(),
            fitness: 0.0,
            birth_generation: 0,
            parents: None,
            age: 0,
            energy: 0.0,
            position: [x, 0.0],
            yaw: 0.0,
            zone: Some(id as usize),
        }
    }

    #[test]
    fn survivors_drive_bodies_by_list_place_and_the_dead_ones_stand_idle() {
        // Before death: ids 10, 11, 12, 13; 11 dies. Survivors 10, 12, 13
        // own bodies 0, 2, 3 but drive bodies 0, 1, 2; body 3 is idle and
        // named after the dead 11.
        let everyone = [ind(10, 0.0), ind(11, 1.0), ind(12, 2.0), ind(13, 3.0)];
        let b = ReferenceBodies::before_death(&everyone, &[false, true, false, false]);
        assert_eq!(b.own, vec![0, 2, 3]);
        let survivors = [
            everyone[0].clone(),
            everyone[2].clone(),
            everyone[3].clone(),
        ];
        assert!(b.fits(&survivors));
        assert!(!b.fits(&everyone));
        let idle = idle_genome();
        let robots = b.window_robots(&survivors, &idle);
        let rows: Vec<(u64, f64, Option<usize>)> = robots
            .iter()
            .map(|r| (r.id, r.position[0], r.zone))
            .collect();
        assert_eq!(
            rows,
            vec![
                (10, 0.0, Some(10)),
                (12, 1.0, Some(12)),
                (13, 2.0, Some(13)),
                (11, 3.0, None)
            ]
        );
        assert!(std::ptr::eq(robots[3].genome, &idle));
        assert!(std::ptr::eq(robots[1].genome, &survivors[1].genome));
    }

    #[test]
    fn the_idle_genome_has_no_connection() {
        let g = idle_genome();
        assert!(g.conns().is_empty());
        assert_eq!(g.nodes().len(), Genome::io_nodes().len());
    }
}
