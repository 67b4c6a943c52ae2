//! Bounded differential evolution (DE/current-to-pbest/1/bin with self-adapted `F` and `CR`, as JADE), a
//! global method for problems with many parameters, where a multi-start simplex no longer covers the box.
//!
//! - The population starts on a seeded Latin hypercube (plus any given points).
//! - Each generation's trials are evaluated in parallel with rayon. Each trial's random numbers are drawn
//!   before the evaluations, so results do not depend on the thread count.
//! - A trial outside the box is moved to the midpoint between its parent and the bound.
//! - The run stops when the population's objective values agree to `ftol` (relative), or after
//!   `max_generations`.
//!
//! Deterministic for a seed. The objective is any `Fn(&[f64]) -> f64 + Sync`; NaN counts as `+inf`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use linkage_core::{Control, Progress};

use crate::error::OptError;

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DeStop {
    /// The population's values agree to `ftol`.
    Converged,
    /// `max_generations` reached.
    MaxGenerations,
    /// The caller's [`Control`] said stop.
    Interrupted,
}

/// The best point of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeResult {
    /// The best point found.
    pub x: Vec<f64>,
    /// Its objective value.
    pub f: f64,
    /// Objective evaluations spent.
    pub evaluations: usize,
    /// Generations run.
    pub generations: usize,
    /// Why it stopped.
    pub stop: DeStop,
}

/// A configured differential evolution run (validating builder).
#[derive(Debug, Clone)]
pub struct DifferentialEvolution {
    bounds: Vec<(f64, f64)>,
    population: usize,
    max_generations: usize,
    ftol: f64,
    seed: u64,
    initial: Vec<Vec<f64>>,
}

impl DifferentialEvolution {
    /// A run over the box `bounds` with the defaults: population `max(20, 8 n)`, 300 generations,
    /// `ftol = 1e-8`, seed 1.
    pub fn new(bounds: Vec<(f64, f64)>) -> Result<Self, OptError> {
        if bounds.is_empty() {
            return Err(OptError::EmptyBounds);
        }
        for (index, &(lower, upper)) in bounds.iter().enumerate() {
            if !(lower.is_finite() && upper.is_finite() && lower < upper && (upper - lower).is_finite()) {
                return Err(OptError::InvalidBound { index, lower, upper });
            }
        }
        let n = bounds.len();
        Ok(Self { bounds, population: (8 * n).max(20), max_generations: 300, ftol: 1e-8, seed: 1, initial: Vec::new() })
    }

    /// Population size, at least 5.
    pub fn with_population(mut self, size: usize) -> Result<Self, OptError> {
        if size < 5 {
            return Err(OptError::InvalidOption { name: "population", value: size as f64, reason: "must be >= 5" });
        }
        self.population = size;
        Ok(self)
    }

    /// Largest number of generations, at least 1.
    pub fn with_max_generations(mut self, g: usize) -> Result<Self, OptError> {
        if g < 1 {
            return Err(OptError::InvalidOption { name: "max_generations", value: g as f64, reason: "must be >= 1" });
        }
        self.max_generations = g;
        Ok(self)
    }

    /// Relative spread of the population's values below which the run stops, in `(0, 1)`.
    pub fn with_ftol(mut self, ftol: f64) -> Result<Self, OptError> {
        if !(ftol > 0.0 && ftol < 1.0) {
            return Err(OptError::InvalidOption { name: "ftol", value: ftol, reason: "must be in (0, 1)" });
        }
        self.ftol = ftol;
        Ok(self)
    }

    /// The random seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Points to put in the first population (for example the current design), projected onto the box.
    pub fn with_initial(mut self, points: Vec<Vec<f64>>) -> Result<Self, OptError> {
        for p in &points {
            if p.len() != self.bounds.len() {
                return Err(OptError::DimensionMismatch { expected: self.bounds.len(), got: p.len() });
            }
            if let Some(index) = p.iter().position(|v| !v.is_finite()) {
                return Err(OptError::NonFiniteStart { index, value: p[index] });
            }
        }
        self.initial = points;
        Ok(self)
    }

    /// Minimise `f`. After each generation `control` hears `Progress::with_best(generation, max_generations,
    /// best)` and is asked whether to stop; a stop ends the run with [`DeStop::Interrupted`] and the best point
    /// so far (a generation is never cut short, so the run so far is the same as without the stop).
    pub fn minimize<F>(&self, f: F, control: &dyn Control) -> Result<DeResult, OptError>
    where
        F: Fn(&[f64]) -> f64 + Sync,
    {
        self.minimize_bounded(|x, _| f(x), control)
    }

    /// As [`DifferentialEvolution::minimize`], for an objective that may stop early: `f(x, bound)` returns
    /// the value at `x` when it is at most `bound`, and otherwise any value above `bound`. A trial is only
    /// compared with its parent, so it is evaluated against the parent's value: the run is step for step that
    /// of `minimize` on the full objective, with less work wherever a trial loses.
    pub fn minimize_bounded<F>(&self, f: F, control: &dyn Control) -> Result<DeResult, OptError>
    where
        F: Fn(&[f64], f64) -> f64 + Sync,
    {
        let n = self.bounds.len();
        let np = self.population;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let eval = |x: &[f64], bound: f64| {
            let v = f(x, bound);
            if v.is_nan() {
                f64::INFINITY
            } else {
                v
            }
        };
        // Latin hypercube: each coordinate's strata shuffled.
        let mut pop: Vec<Vec<f64>> = vec![vec![0.0; n]; np];
        for (d, &(lo, hi)) in self.bounds.iter().enumerate() {
            let mut strata: Vec<usize> = (0..np).collect();
            for i in (1..np).rev() {
                strata.swap(i, rng.random_range(0..=i));
            }
            for (i, x) in pop.iter_mut().enumerate() {
                x[d] = lo + (hi - lo) * (strata[i] as f64 + rng.random::<f64>()) / np as f64;
            }
        }
        for (i, p) in self.initial.iter().take(np).enumerate() {
            pop[i] = p.iter().zip(&self.bounds).map(|(v, &(lo, hi))| v.clamp(lo, hi)).collect();
        }
        let mut fit: Vec<f64> = pop.par_iter().map(|x| eval(x, f64::INFINITY)).collect();
        let mut evaluations = np;
        let (mut mu_f, mut mu_cr) = (0.5f64, 0.5f64);
        let mut archive: Vec<Vec<f64>> = Vec::new();
        let mut stop = DeStop::MaxGenerations;
        let mut generations = 0;
        for g in 0..self.max_generations {
            generations = g + 1;
            let mut order: Vec<usize> = (0..np).collect();
            order.sort_by(|&a, &b| fit[a].total_cmp(&fit[b]));
            let p_best = ((0.1 * np as f64).ceil() as usize).max(2);
            // Every trial's random choices, drawn here in order (the evaluations below may run in any order).
            let trials: Vec<(Vec<f64>, f64, f64)> = (0..np)
                .map(|i| {
                    let fi = loop {
                        // Cauchy around mu_f, truncated to (0, 1].
                        let c = mu_f + 0.1 * (std::f64::consts::PI * (rng.random::<f64>() - 0.5)).tan();
                        if c > 0.0 {
                            break c.min(1.0);
                        }
                    };
                    let u1: f64 = rng.random();
                    let u2: f64 = rng.random();
                    let normal = (-2.0 * u1.max(1e-300).ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                    let cri = (mu_cr + 0.1 * normal).clamp(0.0, 1.0);
                    let best = order[rng.random_range(0..p_best)];
                    let r1 = loop {
                        let r = rng.random_range(0..np);
                        if r != i {
                            break r;
                        }
                    };
                    let union = np + archive.len();
                    let r2 = loop {
                        let r = rng.random_range(0..union);
                        if r != i && r != r1 {
                            break r;
                        }
                    };
                    let x2 = if r2 < np { &pop[r2] } else { &archive[r2 - np] };
                    let jrand = rng.random_range(0..n);
                    let trial: Vec<f64> = (0..n)
                        .map(|d| {
                            let (lo, hi) = self.bounds[d];
                            let v = pop[i][d] + fi * (pop[best][d] - pop[i][d]) + fi * (pop[r1][d] - x2[d]);
                            let cross = d == jrand || rng.random::<f64>() < cri;
                            let v = if cross { v } else { pop[i][d] };
                            if v < lo {
                                0.5 * (lo + pop[i][d])
                            } else if v > hi {
                                0.5 * (hi + pop[i][d])
                            } else {
                                v
                            }
                        })
                        .collect();
                    (trial, fi, cri)
                })
                .collect();
            let values: Vec<f64> = trials.par_iter().zip(&fit).map(|((t, _, _), &parent)| eval(t, parent)).collect();
            evaluations += np;
            let (mut good_f, mut good_cr) = (Vec::new(), Vec::new());
            for (i, ((trial, fi, cri), v)) in trials.into_iter().zip(values).enumerate() {
                if v <= fit[i] {
                    if v < fit[i] {
                        archive.push(std::mem::replace(&mut pop[i], trial));
                        good_f.push(fi);
                        good_cr.push(cri);
                    } else {
                        pop[i] = trial;
                    }
                    fit[i] = v;
                }
            }
            while archive.len() > np {
                let k = rng.random_range(0..archive.len());
                archive.swap_remove(k);
            }
            if !good_f.is_empty() {
                let lehmer = good_f.iter().map(|f| f * f).sum::<f64>() / good_f.iter().sum::<f64>();
                mu_f = 0.9 * mu_f + 0.1 * lehmer;
                mu_cr = 0.9 * mu_cr + 0.1 * good_cr.iter().sum::<f64>() / good_cr.len() as f64;
            }
            let (lo, hi) = fit.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            control.progress(Progress::with_best(generations, self.max_generations, lo));
            if control.should_stop() {
                stop = DeStop::Interrupted;
                break;
            }
            if hi.is_finite() && hi - lo <= self.ftol * lo.abs().max(1e-12) {
                stop = DeStop::Converged;
                break;
            }
        }
        let best = (0..np).min_by(|&a, &b| fit[a].total_cmp(&fit[b])).expect("population is not empty");
        if !fit[best].is_finite() {
            return Err(OptError::NoFiniteValue { evaluations });
        }
        Ok(DeResult { x: pop[best].clone(), f: fit[best], evaluations, generations, stop })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rastrigin(x: &[f64]) -> f64 {
        10.0 * x.len() as f64 + x.iter().map(|v| v * v - 10.0 * (2.0 * std::f64::consts::PI * v).cos()).sum::<f64>()
    }

    /// The global minimum of a multimodal function in 8 dimensions (Rastrigin: 10^8 local minima in the box),
    /// and of a shifted, badly scaled quadratic with its optimum on a bound.
    #[test]
    fn finds_global_minima() {
        let de = DifferentialEvolution::new(vec![(-5.12, 5.12); 8]).unwrap().with_max_generations(1500).unwrap();
        let r = de.minimize(rastrigin, &()).unwrap();
        assert!(r.f < 1e-6, "{r:?}");
        let bounds: Vec<(f64, f64)> = (0..10).map(|i| (0.0, 10.0 * (i + 1) as f64)).collect();
        let quad = |x: &[f64]| {
            x.iter().enumerate().map(|(i, v)| 10f64.powi(i as i32 % 4) * (v - 3.0 * i as f64).powi(2)).sum::<f64>()
                + x[0]
        };
        let r = DifferentialEvolution::new(bounds).unwrap().minimize(quad, &()).unwrap();
        assert!(r.x[0] < 1e-6 && (r.x[5] - 15.0).abs() < 1e-3, "{:?}", r.x);
    }

    /// The same seed gives the same bits on 1 thread and on 3; the progress callback can stop a run, which
    /// then reports its best point.
    #[test]
    fn deterministic_across_threads_and_interruptible() {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                DifferentialEvolution::new(vec![(-5.12, 5.12); 6]).unwrap().with_seed(7).minimize(rastrigin, &())
            })
            .unwrap()
        };
        assert_eq!(run(1), run(3));
        let seen = std::sync::Mutex::new(Vec::new());
        let control = linkage_core::FnControl::new(
            || seen.lock().unwrap().len() >= 3,
            |p: Progress| seen.lock().unwrap().push((p.done, p.total, p.best.is_some())),
        );
        let r = DifferentialEvolution::new(vec![(-5.12, 5.12); 6]).unwrap().minimize(rastrigin, &control).unwrap();
        assert_eq!((r.stop, r.generations), (DeStop::Interrupted, 3));
        assert_eq!(*seen.lock().unwrap(), vec![(1, 300, true), (2, 300, true), (3, 300, true)]);
        assert!(r.f.is_finite());
    }

    /// An objective that gives up above its bound (returning some larger value) leads the run through the
    /// same steps as the full objective, to the same bits.
    #[test]
    fn bounded_objective_runs_the_same_steps() {
        let de = DifferentialEvolution::new(vec![(-5.12, 5.12); 6]).unwrap().with_seed(3).with_max_generations(200);
        let de = de.unwrap();
        let full = de.minimize(rastrigin, &()).unwrap();
        let gave_up = std::sync::atomic::AtomicUsize::new(0);
        let bounded = de
            .minimize_bounded(
                |x, bound| {
                    let v = rastrigin(x);
                    if v > bound {
                        gave_up.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        bound + 1.0 + x[0].abs()
                    } else {
                        v
                    }
                },
                &(),
            )
            .unwrap();
        assert_eq!(full, bounded);
        assert!(gave_up.into_inner() > full.evaluations / 4);
    }

    #[test]
    fn bad_options_are_errors() {
        assert!(DifferentialEvolution::new(vec![]).is_err());
        assert!(DifferentialEvolution::new(vec![(1.0, 0.0)]).is_err());
        assert!(DifferentialEvolution::new(vec![(0.0, 1.0)]).unwrap().with_population(2).is_err());
        assert!(DifferentialEvolution::new(vec![(0.0, 1.0)]).unwrap().with_ftol(0.0).is_err());
        let nan = DifferentialEvolution::new(vec![(0.0, 1.0)]).unwrap().with_max_generations(2).unwrap();
        assert!(matches!(nan.minimize(|_| f64::NAN, &()), Err(OptError::NoFiniteValue { .. })));
    }
}
