//! One generation of docs/method.md section 7 as named phases. [`Engine::step`] is
//! the orchestrator: it calls the phases in the method's order, and each
//! phase takes what it reads and returns what it makes, so the order of the
//! random draws (one stream per kind, [`crate::Streams`]) is the order of
//! the calls below.

use config::{ContestScore, PairingMethod, Relocation};
use neat::Genome;
use rand::Rng;
use world::Vec2;

use crate::death::{Mortal, density, select_deaths};
use crate::engine::{
    Engine, EngineError, EvalPurpose, Evaluate, GenerationReport, Individual, MatingWindow,
    Outcome, WindowSpec, checked, zero_diverged,
};
use crate::pairing::{Pair, pair_proximity, pair_random, pair_zones};
use crate::reference::ReferenceBodies;
use crate::regulation::{
    cap_zone_matings, contest_losers, foraging_gain, homeostat, offspring_count, walked,
};
use crate::stats::zone_occupancy;
use crate::zones::{ZoneArea, relocate_zone_in};

/// What the mating window leaves for the phases after it, indexed like the
/// population that entered it.
struct Walked {
    /// Where the body each individual drove started, m.
    starts: Vec<Vec2>,
    /// Where it ended (wrapped): what pairing and density read, m.
    ends: Vec<Vec2>,
    /// Share of the robots inside a zone at the window's end.
    occupancy: f64,
    /// Every body's samples, the idle ones of the reference loop included.
    trajectories: Vec<(u64, Vec<Vec2>)>,
    /// Times the physics was reset during the window.
    arena_resets: u32,
}

/// Foraging's part (regulation): what each individual walked and earned,
/// and who may pair.
struct Forage {
    /// Metres walked in the window; zeros unless foraging or a contest
    /// reads them.
    metres: Vec<f64>,
    /// Energy foraged; zeros without foraging.
    gains: Vec<f64>,
    /// Population indices that take part in pairing, in order.
    eligible: Vec<usize>,
}

/// Reproduction's result.
struct Litter {
    /// Newborns, fitness still unset.
    births: Vec<Individual>,
    /// Which of the population mated.
    is_parent: Vec<bool>,
    /// Matings per individual of the population.
    matings_of: Vec<usize>,
}

impl Engine {
    /// Run one generation: mating window, parent selection, zone
    /// relocation, reproduction (with fitness at birth), energy, then
    /// termination by explosion (parents plus offspring >= `population.max`:
    /// the run stops before death selection), death selection, and
    /// termination by extinction (fewer than `population.min` left) or by
    /// the generation count.
    pub fn step(
        &mut self,
        eval: &mut impl Evaluate,
        window: &mut impl MatingWindow,
    ) -> Result<GenerationReport, EngineError> {
        if let Some(o) = self.state.outcome {
            return Err(EngineError::Finished(o));
        }
        let generation = self.state.generation + 1;
        let walked = self.mating_window(generation, window)?;
        if self.config.compat.last_generation_window_only && generation >= self.config.generations {
            return Ok(self.window_only(generation, walked));
        }
        let forage = self.foraging(&walked);
        let pairs = self.parent_selection(&walked.ends, &forage.eligible);
        let moved_zones = self.relocate_zones(generation, &pairs);
        let mut litter = self.reproduction(generation, &walked.ends, &pairs);
        let diverged = self.evaluate_newborns(eval, &mut litter.births)?;
        self.energy_and_ageing(&litter.matings_of, &forage.gains);

        let n = self.state.population.len();
        let mut everyone = std::mem::take(&mut self.state.population);
        everyone.extend(litter.births.iter().cloned());
        let matings = pairs
            .iter()
            .map(|p| (everyone[p.a].id, everyone[p.b].id, p.distance, p.zone))
            .collect();
        self.state.generation = generation;

        // Explosion (docs/method.md section 7.7): parents plus offspring, before death
        // selection, reach N_max; the run stops here, nobody dies.
        let (deaths, outcome) = if everyone.len() >= self.config.population.max {
            self.state.population = everyone;
            (Vec::new(), Some(Outcome::Exploded))
        } else {
            let deaths = self.death_selection(everyone, n, &litter.is_parent, &forage.metres);
            self.homeostasis();
            (deaths, self.termination(generation))
        };
        self.state.outcome = outcome;

        let mut stats = self.stats(
            generation,
            litter.births.len(),
            deaths.len(),
            &pairs,
            &walked.ends,
        );
        stats.zone_occupancy = walked.occupancy;
        stats.diverged = diverged.len();
        stats.arena_resets = walked.arena_resets as usize;
        Ok(GenerationReport {
            stats,
            births: litter.births,
            deaths,
            matings,
            trajectories: walked.trajectories,
            zones: self.state.zones.clone(),
            moved_zones,
            diverged,
            outcome,
        })
    }

    /// `compat.last_generation_window_only`: the last generation ends with
    /// its mating window (the authors' code: no parent selection,
    /// reproduction, energy change or death).
    fn window_only(&mut self, generation: u32, walked: Walked) -> GenerationReport {
        self.state.generation = generation;
        self.state.outcome = Some(Outcome::Completed);
        let mut stats = self.stats(generation, 0, 0, &[], &walked.ends);
        stats.zone_occupancy = walked.occupancy;
        stats.arena_resets = walked.arena_resets as usize;
        GenerationReport {
            stats,
            births: Vec::new(),
            deaths: Vec::new(),
            matings: Vec::new(),
            trajectories: walked.trajectories,
            zones: self.state.zones.clone(),
            moved_zones: Vec::new(),
            diverged: Vec::new(),
            outcome: self.state.outcome,
        }
    }

    /// The mating window (docs/method.md section 7.2): each individual in its own body, or
    /// under `compat.reference_loop` (after its first generation) the
    /// bodies of the population before the last death selection. Each
    /// individual goes on from its own body's end.
    fn mating_window(
        &mut self,
        generation: u32,
        window: &mut impl MatingWindow,
    ) -> Result<Walked, EngineError> {
        let torus = self.torus;
        let n = self.state.population.len();
        let bodies = match self.state.reference_bodies.take() {
            Some(b) if self.config.compat.reference_loop => {
                if !b.fits(&self.state.population) {
                    return Err(EngineError::Checkpoint(format!(
                        "the reference loop's {} bodies do not fit the {n} survivors",
                        b.len()
                    )));
                }
                b
            }
            _ => ReferenceBodies::identity(&self.state.population),
        };
        let mut robots = bodies.window_robots(&self.state.population, &self.idle_genome);
        if self.config.compat.window_yaw_zero {
            for r in &mut robots {
                r.yaw = 0.0;
            }
        }
        let ids: Vec<u64> = robots.iter().map(|r| r.id).collect();
        let starts: Vec<Vec2> = robots.iter().take(n).map(|r| r.position).collect();
        let outcome = window.run(&WindowSpec {
            generation,
            robots,
            zones: &self.state.zones,
        })?;
        let m = ids.len();
        if outcome.positions.len() != m || outcome.yaws.len() != m {
            return Err(EngineError::PortLength {
                port: "mating window",
                expected: m,
                got: outcome.positions.len().min(outcome.yaws.len()),
            });
        }
        for (ind, &own) in self.state.population.iter_mut().zip(&bodies.own) {
            ind.position = torus.wrap(outcome.positions[own]);
            ind.yaw = outcome.yaws[own];
        }
        // What pairing reads: the end of the body each individual drove.
        let ends: Vec<Vec2> = outcome.positions[..n]
            .iter()
            .map(|&p| torus.wrap(p))
            .collect();
        let occupancy = zone_occupancy(&torus, &ends, &self.state.zones, self.config.zones.radius);
        Ok(Walked {
            starts,
            ends,
            occupancy,
            trajectories: ids.into_iter().zip(outcome.trajectories).collect(),
            arena_resets: outcome.arena_resets,
        })
    }

    /// Foraging (regulation): energy for the metres walked, and only robots
    /// with enough energy take part in pairing. Without foraging everyone
    /// is eligible: the pool is the population, in order, and the pairing
    /// is the paper's.
    fn foraging(&self, window: &Walked) -> Forage {
        let reg = &self.config.regulation;
        let n = window.ends.len();
        let metres: Vec<f64> = if reg.foraging.enabled || reg.contest.enabled {
            window
                .ends
                .iter()
                .zip(&window.starts)
                .zip(&window.trajectories)
                .map(|((&end, &start), (_, samples))| walked(&self.torus, start, samples, end))
                .collect()
        } else {
            vec![0.0; n]
        };
        let gains: Vec<f64> = if reg.foraging.enabled {
            metres
                .iter()
                .map(|&m| foraging_gain(&reg.foraging, m))
                .collect()
        } else {
            vec![0.0; n]
        };
        let eligible = (0..n)
            .filter(|&i| {
                !reg.foraging.enabled
                    || self.state.population[i].energy + gains[i] >= reg.foraging.mating_threshold
            })
            .collect();
        Forage {
            metres,
            gains,
            eligible,
        }
    }

    /// Parent selection (docs/method.md section 7.3) on the window's end positions of the
    /// eligible pool, then the zone carrying capacity (regulation). The
    /// pairs are in population indices.
    fn parent_selection(&mut self, ends: &[Vec2], eligible: &[usize]) -> Vec<Pair> {
        let cfg = &self.config;
        let torus = &self.torus;
        let pool: Vec<Vec2> = eligible.iter().map(|&i| ends[i]).collect();
        let rng = &mut self.state.streams.pairing;
        let pairs = match cfg.pairing.method {
            PairingMethod::Proximity => {
                let all: Vec<usize> = (0..pool.len()).collect();
                pair_proximity(
                    torus,
                    &pool,
                    &all,
                    cfg.pairing.radius,
                    &mut vec![false; pool.len()],
                    rng,
                )
            }
            PairingMethod::Random => pair_random(torus, &pool, rng),
            PairingMethod::Zones => pair_zones(
                torus,
                &pool,
                &self.state.zones,
                cfg.zones.radius,
                cfg.pairing.radius,
                rng,
            ),
        };
        let pairs = pairs
            .into_iter()
            .map(|p| Pair {
                a: eligible[p.a],
                b: eligible[p.b],
                ..p
            })
            .collect();
        cap_zone_matings(
            torus,
            pairs,
            ends,
            &self.state.zones,
            cfg.zones.radius,
            cfg.regulation.zone_capacity,
        )
    }

    /// Zone relocation (docs/method.md section 7.3): event-driven zones move right after a
    /// mating in them; interval zones all move every `interval`
    /// generations. Under `compat.reassign_on_relocation` everyone assigned
    /// to a zone that was to move draws a new one. Returns the indices of
    /// the zones that moved.
    fn relocate_zones(&mut self, generation: u32, pairs: &[Pair]) -> Vec<usize> {
        let zones = &self.config.zones;
        let mut due: Vec<usize> = match zones.relocation {
            Relocation::Static => Vec::new(),
            Relocation::Event => pairs.iter().filter_map(|p| p.zone).collect(),
            Relocation::Interval => {
                if generation.is_multiple_of(zones.interval.max(1)) {
                    (0..self.state.zones.len()).collect()
                } else {
                    Vec::new()
                }
            }
        };
        due.sort_unstable();
        due.dedup();
        let area = ZoneArea::of(&self.torus, zones);
        let rng = &mut self.state.streams.zones;
        let moved = due
            .iter()
            .copied()
            .filter(|&k| relocate_zone_in(&area, &mut self.state.zones, k, zones.min_distance, rng))
            .collect();
        // The authors' code reassigns after every relocation it tried, the
        // ones that found no place included.
        if self.config.compat.reassign_on_relocation && !due.is_empty() {
            let count = self.state.zones.len();
            for ind in &mut self.state.population {
                if ind.zone.is_some_and(|z| due.binary_search(&z).is_ok()) {
                    ind.zone = Some(rng.random_range(0..count));
                }
            }
        }
        moved
    }

    /// Reproduction (docs/method.md section 7.4): each pair's offspring (a fixed number, or
    /// under density-dependent fecundity a density-dependent one), varied
    /// from the parents and spawned near them in turn.
    fn reproduction(&mut self, generation: u32, ends: &[Vec2], pairs: &[Pair]) -> Litter {
        let cfg = &self.config;
        let torus = &self.torus;
        let n = self.state.population.len();
        let mut litter = Litter {
            births: Vec::new(),
            is_parent: vec![false; n],
            matings_of: vec![0; n],
        };
        let streams = &mut self.state.streams;
        for p in pairs {
            litter.is_parent[p.a] = true;
            litter.is_parent[p.b] = true;
            litter.matings_of[p.a] += 1;
            litter.matings_of[p.b] += 1;
            let (a, b) = (&self.state.population[p.a], &self.state.population[p.b]);
            let fecundity = &cfg.regulation.fecundity;
            let offspring = if fecundity.enabled {
                let sigma = cfg.death.density.sigma;
                let rho =
                    0.5 * (density(torus, ends, p.a, sigma) + density(torus, ends, p.b, sigma));
                let u = streams.offspring.random::<f64>();
                offspring_count(fecundity, cfg.reproduction.offspring_per_pair, rho, u)
            } else {
                cfg.reproduction.offspring_per_pair
            };
            for k in 0..offspring {
                let genome = neat::vary(
                    &a.genome,
                    a.fitness,
                    &b.genome,
                    b.fitness,
                    &cfg.variation,
                    &mut self.state.tracker,
                    &mut streams.variation,
                );
                let near = if k % 2 == 0 { a.position } else { b.position };
                let spawn = &mut streams.offspring;
                // Drawn either way, so the offspring stream stays aligned.
                let u = spawn.random::<f64>();
                let r = if cfg.reproduction.spawn_at_radius {
                    cfg.reproduction.spawn_radius
                } else {
                    cfg.reproduction.spawn_radius * u.sqrt()
                };
                let theta = spawn.random_range(0.0..std::f64::consts::TAU);
                let position = torus.wrap([near[0] + r * theta.cos(), near[1] + r * theta.sin()]);
                let yaw = spawn.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                let zone = (!self.state.zones.is_empty())
                    .then(|| streams.zones.random_range(0..self.state.zones.len()));
                litter.births.push(Individual {
                    id: self.state.next_id,
                    genome,
                    fitness: f64::NAN,
                    birth_generation: generation,
                    parents: Some([a.id, b.id]),
                    age: 0,
                    energy: cfg.energy.initial,
                    position,
                    yaw,
                    zone,
                });
                self.state.next_id += 1;
            }
        }
        litter
    }

    /// Fitness at birth, once (docs/method.md section 7.4); a diverged evaluation scores 0.
    /// Returns the ids of the newborns that diverged.
    fn evaluate_newborns(
        &self,
        eval: &mut impl Evaluate,
        births: &mut [Individual],
    ) -> Result<Vec<u64>, EngineError> {
        if births.is_empty() {
            return Ok(Vec::new());
        }
        let refs: Vec<&Genome> = births.iter().map(|b| &b.genome).collect();
        let mut fitness = checked(
            eval.evaluate(&refs, EvalPurpose::Birth)?,
            births.len(),
            "evaluate",
        )?;
        let diverged = zero_diverged(&mut fitness)
            .into_iter()
            .map(|i| births[i].id)
            .collect();
        for (b, f) in births.iter_mut().zip(fitness) {
            b.fitness = f;
        }
        Ok(diverged)
    }

    /// Energy and ageing (docs/method.md section 7.5) of those who lived through the window:
    /// the paper's bookkeeping first, bit for bit, then what foraging
    /// brought.
    fn energy_and_ageing(&mut self, matings_of: &[usize], gains: &[f64]) {
        let cfg = &self.config;
        let mating_cost = self
            .state
            .regulation
            .mating_cost
            .unwrap_or(cfg.energy.mating_cost);
        for (i, ind) in self.state.population.iter_mut().enumerate() {
            ind.age += 1;
            if cfg.energy.enabled {
                ind.energy -= cfg.energy.depletion + mating_cost * matings_of[i] as f64;
                if cfg.regulation.foraging.enabled {
                    ind.energy += gains[i];
                }
            }
        }
    }

    /// Death selection (docs/method.md section 7.6) over the old population (the first `n`
    /// of `everyone`) and the newborns, then the contest among the
    /// survivors (regulation). Keeps the survivors as the population (and,
    /// under `compat.reference_loop`, everyone's bodies for the next
    /// window); returns the ids of the dead.
    fn death_selection(
        &mut self,
        everyone: Vec<Individual>,
        n: usize,
        is_parent: &[bool],
        metres: &[f64],
    ) -> Vec<u64> {
        let cfg = &self.config;
        let mortals: Vec<Mortal> = everyone
            .iter()
            .enumerate()
            .map(|(i, ind)| Mortal {
                id: ind.id,
                fitness: ind.fitness,
                age: ind.age,
                energy: ind.energy,
                position: ind.position,
                parent: i < n && is_parent[i],
            })
            .collect();
        let mut dead = select_deaths(
            &cfg.death,
            &self.torus,
            &mortals,
            cfg.death.kept(cfg.population.initial),
            &mut self.state.streams.death,
        );
        let mut dead_mask = vec![false; everyone.len()];
        for &d in &dead {
            dead_mask[d] = true;
        }
        let contest = &cfg.regulation.contest;
        if contest.enabled {
            // Newborns (index n on) did not walk.
            let living: Vec<usize> = (0..everyone.len()).filter(|&i| !dead_mask[i]).collect();
            let score = |i: usize| match contest.by {
                ContestScore::Walked => (i < n).then(|| metres[i]),
                ContestScore::Energy => Some(everyone[i].energy),
                ContestScore::Fitness => Some(everyone[i].fitness),
            };
            let losers = contest_losers(
                contest,
                &self.torus,
                &living
                    .iter()
                    .map(|&i| everyone[i].position)
                    .collect::<Vec<_>>(),
                &living.iter().map(|&i| score(i)).collect::<Vec<_>>(),
                &living.iter().map(|&i| everyone[i].id).collect::<Vec<_>>(),
                cfg.death.density.sigma,
            );
            for k in losers {
                dead_mask[living[k]] = true;
            }
            dead = (0..everyone.len()).filter(|&i| dead_mask[i]).collect();
        }
        let deaths = dead.iter().map(|&d| everyone[d].id).collect();
        if cfg.compat.reference_loop {
            self.state.reference_bodies =
                Some(ReferenceBodies::before_death(&everyone, &dead_mask));
        }
        self.state.population = everyone
            .into_iter()
            .zip(dead_mask)
            .filter(|(_, d)| !d)
            .map(|(i, _)| i)
            .collect();
        deaths
    }

    /// The homeostat (regulation): the next mating cost from the
    /// population size after death selection.
    fn homeostasis(&mut self) {
        let reg = &self.config.regulation;
        if reg.homeostasis.enabled {
            homeostat(
                &reg.homeostasis,
                self.config.energy.mating_cost,
                self.state.population.len(),
                &mut self.state.regulation,
            );
        }
    }

    /// Termination after death selection (docs/method.md section 7.7): extinction (fewer
    /// than N_min left) or the last generation.
    fn termination(&self, generation: u32) -> Option<Outcome> {
        if self.state.population.len() < self.config.population.min {
            Some(Outcome::Extinct)
        } else if generation >= self.config.generations {
            Some(Outcome::Completed)
        } else {
            None
        }
    }
}
