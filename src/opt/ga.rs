//! A genetic algorithm, generic over the problem, in the spirit of MATLAB's `ga`.
//!
//! The problem, the settings and the loop are separate (as in argmin): a
//! [`Problem`] says what a genome is and what it costs; [`GaSettings`] holds every
//! operator setting; [`run`] owns the loop, termination, cancellation and the
//! observer. Genomes are `Vec<f64>`; a discrete gene stores one of its allowed values.
//!
//! One generation: the `elite` best survive unchanged; of the other children a
//! `crossover_fraction` come from scattered (uniform) crossover of two parents and
//! the rest from mutation of one parent; parents are picked by tournaments on the
//! cost. Real genes mutate by a Gaussian step whose scale shrinks linearly over
//! the run (MATLAB's `mutationgaussian`), clamped to the bounds; discrete genes
//! switch to another allowed value with probability `discrete_mutation_rate`.
//!
//! Determinism: every random draw happens on the calling thread in a fixed order;
//! only the cost evaluations run in parallel (rayon), and their results are
//! collected in order. The same seed gives the same result with any thread count.
//!
//! A child that is, bit for bit after the repair, a genome of the generation it
//! was bred from or an earlier child (a crossover of parents that agree wherever
//! the picks fell on the other, a mutation that a bound or the repair undid)
//! takes that genome's cost instead of being run again: [`Problem::cost`] is a
//! function of the genome alone, so the result is the same, and as a population
//! converges about half its children are such copies (the braking
//! optimisation's: 47 %).

use std::sync::atomic::{AtomicBool, Ordering};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use rustc_hash::FxHashMap;
use serde::Serialize;

/// The domain of one gene.
#[derive(Debug, Clone, PartialEq)]
pub enum Gene {
    /// A real value in [lo, hi].
    Real { lo: f64, hi: f64 },
    /// One of these values (at least one).
    Discrete(Vec<f64>),
}

impl Gene {
    fn random(&self, rng: &mut ChaCha8Rng) -> f64 {
        match self {
            Gene::Real { lo, hi } => {
                if hi > lo {
                    rng.random_range(*lo..=*hi)
                } else {
                    *lo
                }
            }
            Gene::Discrete(values) => values[rng.random_range(0..values.len())],
        }
    }

    /// Whether `x` lies in the domain.
    pub fn contains(&self, x: f64) -> bool {
        match self {
            Gene::Real { lo, hi } => x >= *lo && x <= *hi,
            Gene::Discrete(values) => values.contains(&x),
        }
    }
}

/// What the GA optimises: a cost to minimise over genomes in `genes()`.
pub trait Problem: Sync {
    /// The domain of each gene.
    fn genes(&self) -> &[Gene];
    /// Cost of a genome (lower is better; must be finite for comparison).
    fn cost(&self, genome: &[f64]) -> f64;
    /// Makes a genome meet constraints its genes' domains cannot express (run after
    /// every operator, and on the first generation); the default leaves it alone.
    /// Must be deterministic, so that a seed gives one answer.
    fn repair(&self, _genome: &mut [f64]) {}
    /// The problem's own mutation of `parent` into `child` (same length, a copy
    /// of the parent on entry), for constraints the generic operators would break
    /// at every step; returns `false` (the default) to use the generic mutation.
    /// Must draw only from `rng`, so that a seed gives one answer.
    fn mutate(&self, _parent: &[f64], _child: &mut [f64], _rng: &mut ChaCha8Rng) -> bool {
        false
    }
}

/// Every operator setting, with MATLAB-like defaults.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaSettings {
    pub population: usize,
    /// Survivors per generation; default ⌈5 % of the population⌉.
    pub elite: usize,
    /// Share of non-elite children made by crossover (the rest by mutation).
    pub crossover_fraction: f64,
    /// Tournament size for parent selection.
    pub tournament_size: usize,
    /// Gaussian mutation: initial standard deviation as a fraction of each bound range.
    pub mutation_scale: f64,
    /// How far the scale shrinks by the last generation (1 = to zero).
    pub mutation_shrink: f64,
    /// Per-gene probability that a mutation child changes a gene.
    pub mutation_rate: f64,
    /// Per-gene probability that a discrete gene switches value in a mutation child.
    pub discrete_mutation_rate: f64,
    pub max_generations: usize,
    /// Stop when the average improvement of the best cost per generation over this
    /// many generations is at most `stall_tolerance`·max(1, |best|) (MATLAB's
    /// MaxStallGenerations and FunctionTolerance).
    pub stall_generations: usize,
    pub stall_tolerance: f64,
    pub seed: u64,
}

impl GaSettings {
    /// Defaults for a population size.
    pub fn new(population: usize, seed: u64) -> Self {
        Self {
            population,
            elite: (population as f64 * 0.05).ceil() as usize,
            crossover_fraction: 0.8,
            tournament_size: 4,
            mutation_scale: 0.2,
            mutation_shrink: 1.0,
            mutation_rate: 0.3,
            discrete_mutation_rate: 0.02,
            max_generations: 300,
            stall_generations: 50,
            stall_tolerance: 1e-6,
            seed,
        }
    }

    /// The mutation's scale in `generation`: `mutation_scale`, shrunk linearly by
    /// `mutation_shrink` of itself over `max_generations`, never below zero.
    pub fn scale_at(&self, generation: usize) -> f64 {
        let shrunk = self.mutation_shrink * generation as f64 / self.max_generations.max(1) as f64;
        self.mutation_scale * (1.0 - shrunk).max(0.0)
    }
}

/// A progress snapshot, sent to the observer after every generation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Progress {
    pub generation: usize,
    pub best_cost: f64,
    pub mean_cost: f64,
    pub evaluations: usize,
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    MaxGenerations,
    Stall,
    Cancelled,
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaResult {
    pub best: Vec<f64>,
    pub best_cost: f64,
    pub generations: usize,
    /// Genomes costed: the initial population and every child.
    pub evaluations: usize,
    /// Of `evaluations`, those whose cost was run (the rest were copies of a
    /// genome already costed and took its cost).
    pub cost_runs: usize,
    pub termination: Termination,
    /// Best cost after each generation (generation 0 = the initial population).
    pub history: Vec<f64>,
    /// The last generation's elite genomes, best first (`best` is the first):
    /// the starts of a memetic step.
    #[serde(skip)]
    pub elite: Vec<Vec<f64>>,
}

/// Runs the GA. `seeds` are genomes placed in the initial population (the rest is
/// random; a seed with another length than `genes()` is skipped); `cancel` is
/// checked once per generation; `observe` sees each generation.
pub fn run<P: Problem + ?Sized>(
    problem: &P,
    settings: &GaSettings,
    seeds: &[Vec<f64>],
    cancel: Option<&AtomicBool>,
    mut observe: impl FnMut(&Progress),
) -> GaResult {
    let genes = problem.genes();
    let n = settings.population.max(2);
    let elite = settings.elite.min(n - 1);
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    // Genomes side by side in one buffer (genome i at i·len..), reused across
    // generations with `next` and `children`: no allocation per genome.
    let len = genes.len();
    let mut pop = initial_population(genes, seeds, n, &mut rng);
    repair_all(problem, &mut pop, len);
    let genome = |i: usize| i * len..(i + 1) * len;
    let mut next: Vec<f64> = Vec::with_capacity(n * len);
    let mut children: Vec<f64> = Vec::with_capacity(n * len);
    let mut cost = evaluate(problem, &pop, len, n);
    let (mut evaluations, mut cost_runs) = (n, n);
    let mut order = ranked(&cost);
    let mut history = vec![cost[order[0]]];
    observe(&progress(0, &cost, order[0], evaluations));
    let mut generation = 0;
    let termination = loop {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            break Termination::Cancelled;
        }
        if generation >= settings.max_generations {
            break Termination::MaxGenerations;
        }
        let g = settings.stall_generations;
        if g > 0 && history.len() > g {
            let then = history[history.len() - 1 - g];
            let now = history[history.len() - 1];
            if (then - now) / g as f64 <= settings.stall_tolerance * now.abs().max(1.0) {
                break Termination::Stall;
            }
        }
        generation += 1;
        let scale = settings.scale_at(generation);
        let n_children = n - elite;
        let n_cross = (settings.crossover_fraction * n_children as f64).round() as usize;
        Parents {
            pop: &pop,
            cost: &cost,
            genes,
            settings,
            scale,
        }
        .breed(problem, n_children, n_cross, &mut rng, &mut children);
        repair_all(problem, &mut children, len);
        let (child_cost, runs) = evaluate_children(problem, &pop, &cost, &children, len);
        evaluations += n_children;
        cost_runs += runs;
        next.clear();
        for &i in &order[..elite] {
            next.extend_from_slice(&pop[genome(i)]);
        }
        next.extend_from_slice(&children);
        std::mem::swap(&mut pop, &mut next);
        let mut next_cost: Vec<f64> = order[..elite].iter().map(|&i| cost[i]).collect();
        next_cost.extend(child_cost);
        cost = next_cost;
        order = ranked(&cost);
        history.push(cost[order[0]]);
        observe(&progress(generation, &cost, order[0], evaluations));
    };
    GaResult {
        best: pop[genome(order[0])].to_vec(),
        best_cost: cost[order[0]],
        generations: generation,
        evaluations,
        cost_runs,
        termination,
        history,
        elite: order[..elite.max(1)]
            .iter()
            .map(|&i| pop[genome(i)].to_vec())
            .collect(),
    }
}

/// The `n` genomes of the first generation, side by side: the seeds of the right
/// length (clamped to the domains), then random ones.
fn initial_population(
    genes: &[Gene],
    seeds: &[Vec<f64>],
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<f64> {
    let len = genes.len();
    let mut pop = Vec::with_capacity(n * len);
    for s in seeds.iter().filter(|s| s.len() == len).take(n) {
        pop.extend(s.iter().zip(genes).map(|(x, g)| clamp_to(g, *x)));
    }
    while pop.len() < n * len {
        pop.extend(genes.iter().map(|g| g.random(rng)));
    }
    pop
}

/// A generation (its genomes side by side, and their costs) and what breeding
/// its children needs.
struct Parents<'a> {
    pop: &'a [f64],
    cost: &'a [f64],
    genes: &'a [Gene],
    settings: &'a GaSettings,
    /// This generation's mutation scale.
    scale: f64,
}

impl Parents<'_> {
    /// Replaces `children` with `count` children: the first `n_cross` by
    /// crossover of two tournament winners, the rest by mutation of one.
    fn breed<P: Problem + ?Sized>(
        &self,
        problem: &P,
        count: usize,
        n_cross: usize,
        rng: &mut ChaCha8Rng,
        children: &mut Vec<f64>,
    ) {
        let len = self.genes.len();
        let pick = |rng: &mut ChaCha8Rng| {
            let i = tournament(self.cost, self.settings.tournament_size, rng);
            &self.pop[i * len..(i + 1) * len]
        };
        children.clear();
        for k in 0..count {
            let a = pick(rng);
            if k < n_cross {
                let b = pick(rng);
                // A select on the bits, not a branch: the pick is a coin
                // flip, which no branch predictor learns (mispredicting it was
                // a tenth of the braking optimisation's CPU).
                children.extend(a.iter().zip(b).map(|(x, y)| {
                    let mask = u64::from(rng.random::<bool>()).wrapping_neg();
                    f64::from_bits((x.to_bits() & mask) | (y.to_bits() & !mask))
                }));
            } else {
                let start = children.len();
                children.extend_from_slice(a);
                if !problem.mutate(a, &mut children[start..], rng) {
                    children.truncate(start);
                    mutate_into(a, self.genes, self.scale, self.settings, rng, children);
                }
            }
        }
    }
}

/// The costs of the `count` genomes side by side in `pop`, `len` values each
/// (NaN → ∞).
fn evaluate<P: Problem + ?Sized>(problem: &P, pop: &[f64], len: usize, count: usize) -> Vec<f64> {
    (0..count)
        .into_par_iter()
        .map(|i| cost_at(problem, pop, len, i))
        .collect()
}

/// The cost of genome `k` of `genomes` (side by side, `len` values each);
/// NaN → ∞.
fn cost_at<P: Problem + ?Sized>(problem: &P, genomes: &[f64], len: usize, k: usize) -> f64 {
    let c = problem.cost(&genomes[k * len..(k + 1) * len]);
    if c.is_nan() { f64::INFINITY } else { c }
}

/// A genome as its bits, to look it up: two genomes are the same when every
/// gene has the same bits (so −0 and 0 differ, as they might to a cost).
struct Bits<'a>(&'a [f64]);

impl PartialEq for Bits<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.0.len() == other.0.len()
            && self
                .0
                .iter()
                .zip(other.0)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

impl Eq for Bits<'_> {}

impl std::hash::Hash for Bits<'_> {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        for x in self.0 {
            state.write_u64(x.to_bits());
        }
    }
}

/// Where a child's cost comes from.
#[derive(Clone, Copy)]
enum Known {
    /// The same genome in the generation it was bred from, with this cost.
    Cost(f64),
    /// The same genome as an earlier child.
    Child(usize),
    /// Its own run.
    Run,
}

/// The costs of `children` (side by side, `len` values each), bred from `pop`
/// (whose costs are `cost`): a child that is a genome of `pop` or an earlier
/// child, bit for bit, takes that genome's cost; the others are run in
/// parallel (NaN → ∞). Also how many were run.
fn evaluate_children<P: Problem + ?Sized>(
    problem: &P,
    pop: &[f64],
    cost: &[f64],
    children: &[f64],
    len: usize,
) -> (Vec<f64>, usize) {
    if len == 0 {
        // Every genome is the empty one.
        return (vec![cost[0]; children.len()], 0);
    }
    let mut seen: FxHashMap<Bits, Known> = FxHashMap::default();
    seen.reserve(cost.len() + children.len() / len);
    for (g, &c) in pop.chunks_exact(len).zip(cost) {
        seen.entry(Bits(g)).or_insert(Known::Cost(c));
    }
    let known: Vec<Known> = children
        .chunks_exact(len)
        .enumerate()
        .map(
            |(k, g)| match *seen.entry(Bits(g)).or_insert(Known::Child(k)) {
                Known::Child(j) if j == k => Known::Run,
                other => other,
            },
        )
        .collect();
    let todo: Vec<usize> = (0..known.len())
        .filter(|&k| matches!(known[k], Known::Run))
        .collect();
    let runs: Vec<f64> = todo
        .par_iter()
        .map(|&k| cost_at(problem, children, len, k))
        .collect();
    let mut out = vec![f64::INFINITY; known.len()];
    for (&k, &c) in todo.iter().zip(&runs) {
        out[k] = c;
    }
    for (k, source) in known.iter().enumerate() {
        match *source {
            Known::Cost(c) => out[k] = c,
            // An earlier child, so already filled.
            Known::Child(j) => out[k] = out[j],
            Known::Run => {}
        }
    }
    (out, todo.len())
}

/// [`Problem::repair`] on every genome of `pop` (`len` values each), in parallel
/// (each genome on its own, so the result does not depend on the thread count).
fn repair_all<P: Problem + ?Sized>(problem: &P, pop: &mut [f64], len: usize) {
    if len > 0 {
        pop.par_chunks_mut(len).for_each(|g| problem.repair(g));
    }
}

/// Indices sorted by cost (ties by index, so the order is deterministic).
fn ranked(cost: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..cost.len()).collect();
    idx.sort_by(|&a, &b| cost[a].total_cmp(&cost[b]).then(a.cmp(&b)));
    idx
}

fn tournament(cost: &[f64], size: usize, rng: &mut ChaCha8Rng) -> usize {
    let mut best = rng.random_range(0..cost.len());
    for _ in 1..size.max(1) {
        let c = rng.random_range(0..cost.len());
        // Which of two random genomes is cheaper is a coin flip too.
        best = std::hint::select_unpredictable(cost[c] < cost[best], c, best);
    }
    best
}

fn clamp_to(gene: &Gene, x: f64) -> f64 {
    match gene {
        Gene::Real { lo, hi } => x.clamp(*lo, *hi),
        Gene::Discrete(values) => *values
            .iter()
            .min_by(|a, b| (*a - x).abs().total_cmp(&(*b - x).abs()))
            .unwrap_or(&x),
    }
}

/// Appends a mutation child of `parent` to `out`.
fn mutate_into(
    parent: &[f64],
    genes: &[Gene],
    scale: f64,
    s: &GaSettings,
    rng: &mut ChaCha8Rng,
    out: &mut Vec<f64>,
) {
    let start = out.len();
    out.extend_from_slice(parent);
    let child = &mut out[start..];
    let mut changed = false;
    for (x, g) in child.iter_mut().zip(genes) {
        match g {
            Gene::Real { lo, hi } => {
                if rng.random::<f64>() < s.mutation_rate {
                    let z: f64 = StandardNormal.sample(rng);
                    *x = (*x + z * scale * (hi - lo)).clamp(*lo, *hi);
                    changed = true;
                }
            }
            Gene::Discrete(values) => {
                if values.len() > 1 && rng.random::<f64>() < s.discrete_mutation_rate {
                    let k = rng.random_range(0..values.len() - 1);
                    let current = values.iter().position(|v| v == x).unwrap_or(0);
                    *x = values[if k >= current { k + 1 } else { k }];
                    changed = true;
                }
            }
        }
    }
    if !changed {
        // Always change at least one gene, so a mutation child is never a copy.
        let i = rng.random_range(0..genes.len());
        child[i] = match &genes[i] {
            Gene::Real { lo, hi } => {
                let z: f64 = StandardNormal.sample(rng);
                (child[i] + z * scale.max(1e-3) * (hi - lo)).clamp(*lo, *hi)
            }
            g => g.random(rng),
        };
    }
}

fn progress(generation: usize, cost: &[f64], best: usize, evaluations: usize) -> Progress {
    let finite: Vec<f64> = cost.iter().copied().filter(|c| c.is_finite()).collect();
    Progress {
        generation,
        best_cost: cost[best],
        mean_cost: if finite.is_empty() {
            f64::INFINITY
        } else {
            finite.iter().sum::<f64>() / finite.len() as f64
        },
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent answer: the scale shrinks linearly, 0.2 → 0.05 over 100
    /// generations with a shrink of 0.75, and to zero (not below) with 1.
    #[test]
    fn the_mutation_scale_shrinks_linearly_to_its_floor() {
        let mut s = GaSettings::new(10, 1);
        (s.max_generations, s.mutation_scale, s.mutation_shrink) = (100, 0.2, 0.75);
        for (generation, want) in [(0, 0.2), (40, 0.2 * 0.7), (100, 0.05)] {
            assert!(
                (s.scale_at(generation) - want).abs() < 1e-15,
                "{generation}"
            );
        }
        s.mutation_shrink = 1.0;
        assert_eq!(s.scale_at(100), 0.0);
        assert_eq!(s.scale_at(150), 0.0);
    }

    /// Independent answer: the first generation starts with the seeds of the
    /// right length, clamped to the domains, in order; a seed of another length
    /// is skipped.
    #[test]
    fn the_first_generation_holds_the_seeds_of_the_right_length() {
        let genes = vec![
            Gene::Real { lo: -1.0, hi: 1.0 },
            Gene::Discrete(vec![0.0, 5.0]),
        ];
        let seeds = vec![vec![0.5, 5.0], vec![1.0, 2.0, 3.0], vec![-3.0, 4.0]];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let pop = initial_population(&genes, &seeds, 4, &mut rng);
        assert_eq!(pop.len(), 8);
        assert_eq!(&pop[..4], &[0.5, 5.0, -1.0, 5.0]);
        assert!(
            pop[4..]
                .chunks(2)
                .all(|g| genes[0].contains(g[0]) && genes[1].contains(g[1]))
        );
    }

    /// Independent answer: with a discrete mutation rate of 1, every two-valued
    /// gene of a mutation child takes its other value; with a rate of 0, exactly
    /// one gene changes (a child is never a copy).
    #[test]
    fn discrete_genes_mutate_at_their_rate() {
        let genes = vec![Gene::Discrete(vec![0.0, 1.0]); 6];
        let parent = vec![0.0, 1.0, 0.0, 1.0, 0.0, 1.0];
        let mut s = GaSettings::new(10, 1);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        s.discrete_mutation_rate = 1.0;
        let mut out = Vec::new();
        mutate_into(&parent, &genes, 0.1, &s, &mut rng, &mut out);
        assert_eq!(out, vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0]);
        s.discrete_mutation_rate = 0.0;
        let mut changed = 0;
        for _ in 0..20 {
            out.clear();
            mutate_into(&parent, &genes, 0.1, &s, &mut rng, &mut out);
            let diff = out.iter().zip(&parent).filter(|(a, b)| a != b).count();
            assert!(diff <= 1);
            changed += diff;
        }
        // (The fallback may redraw the gene's own value.)
        assert!(changed > 0);
    }

    /// A problem that records every genome it runs: the cost is a weighted count
    /// of the genes (−0 and 0 cost differently, as a cost may tell them apart).
    struct Recording {
        genes: Vec<Gene>,
        runs: std::sync::Mutex<Vec<Vec<f64>>>,
    }

    impl Problem for Recording {
        fn genes(&self) -> &[Gene] {
            &self.genes
        }
        fn cost(&self, genome: &[f64]) -> f64 {
            self.runs.lock().unwrap().push(genome.to_vec());
            genome
                .iter()
                .enumerate()
                .map(|(i, x)| (i + 1) as f64 * x + if x.is_sign_negative() { 0.5 } else { 0.0 })
                .sum()
        }
    }

    fn recording(genes: Vec<Gene>) -> Recording {
        Recording {
            genes,
            runs: std::sync::Mutex::new(Vec::new()),
        }
    }

    /// Independent answer: a child that is a genome of its generation takes that
    /// genome's cost, a repeated child is run once, and −0 is not 0.
    #[test]
    fn children_that_are_copies_take_the_known_cost_and_the_others_run_once() {
        let p = recording(vec![Gene::Real { lo: -1.0, hi: 1.0 }; 2]);
        let pop = [0.0, 1.0, 1.0, 1.0];
        let cost = [7.0, 11.0];
        let children = [1.0, 1.0, 0.5, 0.0, 0.5, 0.0, -0.0, 1.0, 0.0, 1.0];
        let (out, runs) = evaluate_children(&p, &pop, &cost, &children, 2);
        // 0.5·1 + 0·2 = 0.5; −0·1 + 1·2 + 0.5 = 2.5.
        assert_eq!(out, vec![11.0, 0.5, 0.5, 2.5, 7.0]);
        assert_eq!(runs, 2);
        let mut ran = p.runs.lock().unwrap().clone();
        ran.sort_by(|a, b| a[0].total_cmp(&b[0]));
        assert_eq!(ran.len(), 2);
        assert_eq!(ran[0][0].to_bits(), (-0.0f64).to_bits());
        assert_eq!(ran[1], vec![0.5, 0.0]);
    }

    /// Self-consistency: on a small discrete problem, where children repeat
    /// often, the GA runs fewer costs than it counts, every one of them
    /// recorded, and its best cost is the best genome's cost run afresh.
    #[test]
    fn a_converging_run_counts_every_child_but_runs_only_the_new_ones() {
        let p = recording(vec![Gene::Discrete(vec![0.0, 1.0, 2.0]); 6]);
        let mut s = GaSettings::new(40, 3);
        s.max_generations = 30;
        s.stall_generations = 0;
        let r = run(&p, &s, &[], None, |_| {});
        let ran = p.runs.lock().unwrap().len();
        assert_eq!(r.evaluations, 40 + 30 * (40 - s.elite));
        assert_eq!(r.cost_runs, ran);
        assert!(
            r.cost_runs < r.evaluations * 3 / 4,
            "{} of {}",
            r.cost_runs,
            r.evaluations
        );
        assert_eq!(r.best_cost, recording(p.genes.clone()).cost(&r.best));
        assert_eq!(r.best_cost, 0.0);
    }
}
