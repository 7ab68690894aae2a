//! Validation of an [`ExperimentConfig`]: every value and the settings that
//! depend on each other, section by section. An error names the key, the
//! value and what is allowed.

use crate::experiment::{
    Bias, DEFAULT_SPAWN_HEIGHT, DeathMethod, ExperimentConfig, INITIAL_SPACING, MAX_ROBOTS,
    PairingMethod, Relocation, ZonePlacement,
};
use crate::load::ConfigError;
use crate::regulation::ContestScore;

fn check(
    ok: bool,
    key: &str,
    allowed: &str,
    value: impl std::fmt::Display,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        })
    }
}

fn positive(key: &str, v: f64) -> Result<(), ConfigError> {
    check(v.is_finite() && v > 0.0, key, "a finite number > 0", v)
}

fn non_negative(key: &str, v: f64) -> Result<(), ConfigError> {
    check(v.is_finite() && v >= 0.0, key, "a finite number >= 0", v)
}

fn probability(key: &str, v: f64) -> Result<(), ConfigError> {
    check((0.0..=1.0).contains(&v), key, "a probability in [0, 1]", v)
}

impl ExperimentConfig {
    /// Check every value and the settings that depend on each other. The
    /// error names the key, the value and what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            self.generations >= 1,
            "generations",
            "an integer >= 1",
            self.generations,
        )?;
        positive("world.width", self.world.width)?;
        positive("world.height", self.world.height)?;
        self.validate_population()?;
        self.validate_window()?;
        self.validate_networks()?;
        self.validate_zones()?;
        self.validate_reproduction_and_energy()?;
        self.validate_death()?;
        self.validate_regulation()?;
        self.validate_incubation()?;
        if let Some(h) = self.compat.spawn_height {
            check(
                (DEFAULT_SPAWN_HEIGHT..=10.0).contains(&h),
                "compat.spawn_height",
                &format!("a height in [{DEFAULT_SPAWN_HEIGHT}, 10] m"),
                h,
            )?;
        }
        check(
            self.threads <= 256,
            "threads",
            "an integer in [0, 256] (0 = every core)",
            self.threads,
        )?;
        Ok(())
    }

    /// The population bounds, and room for the initial robots.
    fn validate_population(&self) -> Result<(), ConfigError> {
        let p = &self.population;
        check(
            (1..=MAX_ROBOTS).contains(&p.initial),
            "population.initial",
            &format!("an integer in [1, {MAX_ROBOTS}]"),
            p.initial,
        )?;
        check(
            p.max <= MAX_ROBOTS && p.max >= p.initial,
            "population.max",
            &format!(
                "an integer in [population.initial = {}, {MAX_ROBOTS}]",
                p.initial
            ),
            p.max,
        )?;
        check(
            (1..=p.initial).contains(&p.min),
            "population.min",
            &format!("an integer in [1, population.initial = {}]", p.initial),
            p.min,
        )?;
        // The initial robots stand at least INITIAL_SPACING apart: their
        // exclusion discs must cover at most a third of the world, where
        // random sequential placement finds room quickly.
        let area = self.world.width * self.world.height;
        let spacing_area =
            p.initial as f64 * std::f64::consts::PI * (INITIAL_SPACING / 2.0).powi(2);
        check(
            spacing_area <= area / 3.0,
            "population.initial",
            &format!(
                "at most {} robots for a {} m x {} m world (they are placed at least {INITIAL_SPACING} m apart)",
                (area / 3.0 / (std::f64::consts::PI * (INITIAL_SPACING / 2.0).powi(2))).floor(),
                self.world.width,
                self.world.height
            ),
            p.initial,
        )?;
        Ok(())
    }

    /// The mating window and the arena slots' drivers.
    fn validate_window(&self) -> Result<(), ConfigError> {
        // The window first: the evaluation's length defaults to its.
        let w = &self.window;
        positive("window.duration_s", w.duration_s)?;
        check(
            w.decimation >= 1,
            "window.decimation",
            "an integer >= 1",
            w.decimation,
        )?;
        check(
            w.actuation_delay_steps <= 1,
            "window.actuation_delay_steps",
            "0 (a command drives the physics step it was computed for) or 1 (it drives from the next physics step on)",
            w.actuation_delay_steps,
        )?;
        positive("window.trajectory_interval_s", w.trajectory_interval_s)?;
        let sl = &self.slots;
        for (key, list) in [
            ("slots.external", &sl.external),
            ("slots.open_loop", &sl.open_loop),
        ] {
            for (i, &k) in list.iter().enumerate() {
                check(
                    k < MAX_ROBOTS,
                    key,
                    &format!("a list of slot indices in [0, {MAX_ROBOTS})"),
                    k,
                )?;
                check(!list[..i].contains(&k), key, "a list without repeats", k)?;
            }
        }
        if let Some(k) = sl.external.iter().find(|k| sl.open_loop.contains(k)) {
            check(
                false,
                "slots.open_loop",
                "free of the slots in slots.external (a slot has one driver)",
                k,
            )?;
        }
        if !sl.open_loop.is_empty() {
            sl.gait
                .validate()
                .map_err(|e| ConfigError::Section("slots.gait".into(), e.to_string()))?;
        }
        Ok(())
    }

    /// The isolated evaluation, the substrate and variation.
    fn validate_networks(&self) -> Result<(), ConfigError> {
        self.evaluation
            .validate()
            .map_err(|e| ConfigError::Section("evaluation".into(), e.to_string()))?;
        // The joint count first: the substrate's layout allocates per
        // joint, so a huge value must be refused before it is laid out.
        check(
            self.substrate.n_joints == arena_joints(),
            "substrate.n_joints",
            "8 (the gecko has 8 actuated hinges)",
            self.substrate.n_joints,
        )?;
        self.substrate
            .validate()
            .map_err(|e| ConfigError::Section("substrate".into(), e.to_string()))?;
        self.variation
            .validate()
            .map_err(|e| ConfigError::Section("variation".into(), e.to_string()))?;

        Ok(())
    }

    /// Pairing and the mating zones.
    fn validate_zones(&self) -> Result<(), ConfigError> {
        let w = &self.window;
        let area = self.world.width * self.world.height;
        positive("pairing.radius", self.pairing.radius)?;
        let z = &self.zones;
        positive("zones.radius", z.radius)?;
        non_negative("zones.min_distance", z.min_distance)?;
        check(
            z.count <= 1000,
            "zones.count",
            "an integer in [0, 1000]",
            z.count,
        )?;
        let half_diag = 0.5 * self.world.width.hypot(self.world.height);
        check(
            z.min_distance <= half_diag,
            "zones.min_distance",
            &format!("at most half the world diagonal, {half_diag:.2} m"),
            z.min_distance,
        )?;
        // Each zone excludes a disc of radius min_distance / 2 from the
        // others: they must fit in the world with room to spare.
        let needed = z.count as f64 * std::f64::consts::PI * (z.min_distance / 2.0).powi(2);
        check(
            needed <= 0.5 * area,
            "zones.min_distance",
            &format!(
                "small enough for {} zones to fit (their exclusion discs cover at most half the world)",
                z.count
            ),
            z.min_distance,
        )?;
        non_negative("zones.margin", z.margin)?;
        if z.placement == ZonePlacement::Box {
            let inset = z.margin + z.radius;
            let side = (self.world.width - 2.0 * inset).min(self.world.height - 2.0 * inset);
            check(
                side > 0.0,
                "zones.margin",
                &format!(
                    "small enough that zones.placement: box keeps room: margin + zones.radius below half the world's smaller side ({} m)",
                    0.5 * self.world.width.min(self.world.height)
                ),
                z.margin,
            )?;
        }
        if z.relocation == Relocation::Interval {
            check(
                z.interval >= 1,
                "zones.interval",
                "an integer >= 1",
                z.interval,
            )?;
        }
        let needs_zones = self.pairing.method == PairingMethod::Zones
            || matches!(w.bias, Bias::NearestZone | Bias::AssignedZone);
        check(
            !needs_zones || z.count >= 1,
            "zones.count",
            "an integer >= 1 when pairing.method is zones or window.bias is nearest_zone/assigned_zone",
            z.count,
        )?;

        Ok(())
    }

    /// Reproduction and energy.
    fn validate_reproduction_and_energy(&self) -> Result<(), ConfigError> {
        let r = &self.reproduction;
        check(
            r.offspring_per_pair >= 1 && r.offspring_per_pair <= 16,
            "reproduction.offspring_per_pair",
            "an integer in [1, 16]",
            r.offspring_per_pair,
        )?;
        non_negative("reproduction.spawn_radius", r.spawn_radius)?;

        let e = &self.energy;
        positive("energy.initial", e.initial)?;
        non_negative("energy.depletion", e.depletion)?;
        check(
            e.mating_cost.is_finite(),
            "energy.mating_cost",
            "a finite number",
            e.mating_cost,
        )?;

        Ok(())
    }

    /// Death selection.
    fn validate_death(&self) -> Result<(), ConfigError> {
        let e = &self.energy;
        let d = &self.death;
        check(
            d.keep.is_none() || matches!(d.method, DeathMethod::Fitness | DeathMethod::Age),
            "death.keep",
            "absent unless death.method is fitness or age (the only rules that keep a count)",
            d.keep.map_or_else(String::new, |k| k.to_string()),
        )?;
        match d.method {
            DeathMethod::ProbabilisticAge => positive("death.age_max", d.age_max)?,
            DeathMethod::Fitness | DeathMethod::Age => {
                if let Some(keep) = d.keep {
                    check(
                        keep >= 1 && keep < self.population.max,
                        "death.keep",
                        &format!(
                            "an integer in [1, population.max - 1 = {}]",
                            self.population.max.saturating_sub(1)
                        ),
                        keep,
                    )?;
                }
            }
            DeathMethod::Energy => check(
                e.enabled,
                "energy.enabled",
                "true when death.method is energy",
                e.enabled,
            )?,
            DeathMethod::Density => {
                positive("death.density.sigma", d.density.sigma)?;
                probability("death.density.p_base", d.density.p_base)?;
                probability("death.density.p_max", d.density.p_max)?;
                positive("death.density.rho_c", d.density.rho_c)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// The regulation operators.
    fn validate_regulation(&self) -> Result<(), ConfigError> {
        let p = &self.population;
        let e = &self.energy;
        let d = &self.death;
        let g = &self.regulation;
        let f = &g.foraging;
        if f.enabled {
            check(
                e.enabled,
                "energy.enabled",
                "true when regulation.foraging.enabled is true",
                e.enabled,
            )?;
            non_negative("regulation.foraging.gain_per_m", f.gain_per_m)?;
            non_negative("regulation.foraging.max_gain", f.max_gain)?;
            check(
                f.mating_threshold.is_finite(),
                "regulation.foraging.mating_threshold",
                "a finite number",
                f.mating_threshold,
            )?;
        }
        if g.fecundity.enabled {
            positive("regulation.fecundity.capacity", g.fecundity.capacity)?;
            positive("death.density.sigma", d.density.sigma)?;
        }
        if g.contest.enabled {
            positive("regulation.contest.capacity", g.contest.capacity)?;
            positive("death.density.sigma", d.density.sigma)?;
            if g.contest.by == ContestScore::Energy {
                check(
                    e.enabled,
                    "energy.enabled",
                    "true when regulation.contest.by is energy",
                    e.enabled,
                )?;
            }
        }
        let h = &g.homeostasis;
        if h.enabled {
            check(
                e.enabled,
                "energy.enabled",
                "true when regulation.homeostasis.enabled is true",
                e.enabled,
            )?;
            check(
                (1..=p.max).contains(&h.target),
                "regulation.homeostasis.target",
                &format!("an integer in [1, population.max = {}]", p.max),
                h.target,
            )?;
            non_negative("regulation.homeostasis.kp", h.kp)?;
            non_negative("regulation.homeostasis.ki", h.ki)?;
            check(
                h.min_cost.is_finite(),
                "regulation.homeostasis.min_cost",
                "a finite number",
                h.min_cost,
            )?;
            check(
                h.max_cost.is_finite() && h.max_cost >= h.min_cost,
                "regulation.homeostasis.max_cost",
                &format!("a finite number >= min_cost = {}", h.min_cost),
                h.max_cost,
            )?;
        }
        Ok(())
    }

    /// The incubation EA.
    fn validate_incubation(&self) -> Result<(), ConfigError> {
        let p = &self.population;
        let i = &self.incubation;
        if i.enabled {
            check(
                i.generations >= 1,
                "incubation.generations",
                "an integer >= 1",
                i.generations,
            )?;
            check(
                (1..=p.initial).contains(&i.tournament),
                "incubation.tournament",
                &format!("an integer in [1, population.initial = {}]", p.initial),
                i.tournament,
            )?;
            check(
                i.elitism < p.initial,
                "incubation.elitism",
                &format!("an integer in [0, population.initial = {})", p.initial),
                i.elitism,
            )?;
        }
        Ok(())
    }
}

fn arena_joints() -> usize {
    8
}
