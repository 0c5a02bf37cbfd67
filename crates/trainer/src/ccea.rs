//! The cooperative coevolutionary algorithm as the authors ran it
//! (`coevolve.py`, mmocic.md §10): one population per vehicle, teams by
//! sampling without replacement, team + individual elites, team
//! tournaments, size-k tournaments on the shaped fitness, Gaussian mutation.
//!
//! Randomness: one generator per generation, seeded from the generation's
//! seed (the authors reseed Python's global `random` every generation), and
//! consumed in the authors' order: initial genomes (generation 0) or
//! selection + mutation (later generations), then team formation. We use
//! ChaCha8 rather than Python's Mersenne Twister, so draws differ from the
//! authors' but the procedure and the seed schedule are theirs.

use crate::config::TrainConfig;
use crate::fitness::RolloutFitness;
use rand::seq::index;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// A genome: flat weights in CSV order.
pub type Genome = Vec<f64>;

/// The generator of one generation.
pub fn generation_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Seed of generation `g` of trial `trial` (`c + g [+ trial]`).
pub fn generation_seed(cfg: &TrainConfig, trial: usize, g: usize) -> u64 {
    let mut s = cfg.config_seed.wrapping_add(g as u64);
    if cfg.increment_seed_every_trial {
        s = s.wrapping_add(trial as u64);
    }
    s
}

/// Rollout seeds of a generation: the R seeds following the generation seed
/// (common to all teams; consecutive generations share R − 1 of them).
pub fn rollout_seeds(generation_seed: u64, rollouts: usize) -> Vec<u64> {
    (1..=rollouts as u64).map(|i| generation_seed.wrapping_add(i)).collect()
}

/// `n` genomes of `len` genes i.i.d. U(−1, 1) for each of `k` populations.
pub fn random_populations(rng: &mut impl Rng, k: usize, n: usize, len: usize) -> Vec<Vec<Genome>> {
    (0..k)
        .map(|_| (0..n).map(|_| (0..len).map(|_| 2.0 * rng.gen::<f64>() - 1.0).collect()).collect())
        .collect()
}

/// Warm-started populations: population k is `seeds[k]` unmutated followed by
/// `n − 1` copies of it, each mutated as in variation (gene-wise probability `p`,
/// N(0, `std`²)), drawn population by population from `rng`.
pub fn seeded_populations(
    rng: &mut impl Rng,
    seeds: &[Genome],
    n: usize,
    p: f64,
    std: f64,
) -> Vec<Vec<Genome>> {
    seeds
        .iter()
        .map(|seed| {
            (0..n)
                .map(|i| {
                    let mut g = seed.clone();
                    if i > 0 {
                        mutate(rng, &mut g, p, std);
                    }
                    g
                })
                .collect()
        })
        .collect()
}

/// A team: one member (index into its population) per vehicle.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Team {
    /// The authors' team id: the number of individuals still unassigned
    /// when the team was formed (P for the first team, 1 for the last).
    pub team_id: usize,
    /// `members[k]` = index of the member in population k.
    pub members: Vec<usize>,
}

/// Forms `n` teams from `k` populations of size `n`: team t takes from each
/// population, independently, a uniformly random individual not used yet
/// (the remaining ones keep their order, as the authors' list slicing).
pub fn form_teams(rng: &mut impl Rng, k: usize, n: usize) -> Vec<Team> {
    let mut remaining: Vec<Vec<usize>> = vec![(0..n).collect(); k];
    let mut teams = Vec::with_capacity(n);
    for t in 0..n {
        let members = remaining
            .iter_mut()
            .map(|pool| {
                let i = rng.gen_range(0..pool.len());
                pool.remove(i)
            })
            .collect();
        teams.push(Team { team_id: n - t, members });
    }
    teams
}

/// A team and its rollouts' fitness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TeamSummary {
    /// The team.
    pub team: Team,
    /// One entry per rollout, in rollout order.
    pub rollouts: Vec<RolloutFitness>,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

impl TeamSummary {
    /// Mean G over the rollouts.
    pub fn mean_team(&self) -> f64 {
        mean(self.rollouts.iter().map(|r| r.team))
    }

    /// Mean shaped fitness of member k over the rollouts.
    pub fn mean_shaped(&self, k: usize) -> f64 {
        mean(self.rollouts.iter().map(|r| r.shaped.get(k).copied().unwrap_or(0.0)))
    }
}

/// Shaped fitness of every individual: `out[k][i]` for individual i of
/// population k (0 for an individual in no team).
pub fn individual_shaped(summaries: &[TeamSummary], k: usize, n: usize) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; n]; k];
    for s in summaries {
        for (a, &m) in s.team.members.iter().enumerate() {
            if a < k && m < n {
                out[a][m] = s.mean_shaped(a);
            }
        }
    }
    out
}

/// Indices sorted by `key` descending; equal keys keep their order.
fn ranked(keys: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..keys.len()).collect();
    idx.sort_by(|&a, &b| keys[b].total_cmp(&keys[a]));
    idx
}

/// Teams ranked by mean G, best first (stable).
pub fn rank_teams(summaries: &[TeamSummary]) -> Vec<usize> {
    let g: Vec<f64> = summaries.iter().map(TeamSummary::mean_team).collect();
    ranked(&g)
}

/// Adds N(0, std²) to each gene independently with probability `p`.
pub fn mutate(rng: &mut impl Rng, genome: &mut [f64], p: f64, std: f64) {
    for w in genome.iter_mut() {
        if rng.gen::<f64>() < p {
            let z: f64 = StandardNormal.sample(rng);
            *w += std * z;
        }
    }
}

/// Size-`size` tournament (drawn without replacement) on `fitness`: the
/// first drawn competitor with the maximal fitness wins.
pub fn tournament(rng: &mut impl Rng, fitness: &[f64], size: usize) -> usize {
    let n = fitness.len();
    let picks = index::sample(rng, n, size.min(n));
    let mut best = picks.index(0);
    for i in picks.iter().skip(1) {
        if fitness[i] > fitness[best] {
            best = i;
        }
    }
    best
}

/// Selection and variation for every population (§10.4). `pops[k]` are the
/// genomes evaluated in `summaries`; returns the next populations.
pub fn select_and_mutate(
    rng: &mut impl Rng,
    cfg: &TrainConfig,
    pops: &[Vec<Genome>],
    summaries: &[TeamSummary],
) -> Vec<Vec<Genome>> {
    let k = pops.len();
    let n = cfg.population_size;
    let mut offspring: Vec<Vec<Genome>> = vec![Vec::with_capacity(n); k];

    // 1. Team elites (unmutated).
    for &t in rank_teams(summaries).iter().take(cfg.n_team_elites) {
        for (a, &m) in summaries[t].team.members.iter().enumerate() {
            offspring[a].push(pops[a][m].clone());
        }
    }
    // 2. Individual elites by shaped fitness (unmutated; may repeat step 1).
    let shaped = individual_shaped(summaries, k, pops.first().map_or(0, Vec::len));
    for a in 0..k {
        for &i in ranked(&shaped[a]).iter().take(cfg.n_individual_elites) {
            offspring[a].push(pops[a][i].clone());
        }
    }
    // 3. Team tournaments: the better of two distinct random teams (ties to
    //    the first drawn) contributes mutated copies of its members.
    // Deviation: in coevolve.py this path raises a TypeError (it iterates a
    // Team object), so the authors' runs could only use n_tourn_teams = 0;
    // here it works as its code evidently intended.
    if summaries.len() >= 2 {
        for _ in 0..cfg.n_tourn_teams {
            let pick = index::sample(rng, summaries.len(), 2);
            let (t1, t2) = (pick.index(0), pick.index(1));
            let w = if summaries[t1].mean_team() >= summaries[t2].mean_team() { t1 } else { t2 };
            for (a, &m) in summaries[w].team.members.iter().enumerate() {
                let mut g = pops[a][m].clone();
                mutate(rng, &mut g, cfg.mut_indpb, cfg.mut_std);
                offspring[a].push(g);
            }
        }
    }
    // 4. Fill with tournaments on the shaped fitness.
    for a in 0..k {
        let remaining = n.saturating_sub(offspring[a].len());
        for _ in 0..remaining {
            let w = tournament(rng, &shaped[a], cfg.tournament_size);
            let mut g = pops[a][w].clone();
            mutate(rng, &mut g, cfg.mut_indpb, cfg.mut_std);
            offspring[a].push(g);
        }
    }
    offspring
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(id: usize, members: Vec<usize>, g: &[f64], shaped: &[Vec<f64>]) -> TeamSummary {
        TeamSummary {
            team: Team { team_id: id, members },
            rollouts: g
                .iter()
                .zip(shaped)
                .map(|(&team, s)| RolloutFitness { team, shaped: s.clone() })
                .collect(),
        }
    }

    #[test]
    fn teams_use_every_individual_once() {
        let mut rng = generation_rng(3);
        let teams = form_teams(&mut rng, 3, 10);
        assert_eq!(teams.len(), 10);
        for a in 0..3 {
            let mut m: Vec<usize> = teams.iter().map(|t| t.members[a]).collect();
            m.sort_unstable();
            assert_eq!(m, (0..10).collect::<Vec<_>>());
        }
        assert_eq!(teams[0].team_id, 10);
        assert_eq!(teams[9].team_id, 1);
        // Populations are sampled independently: not all identical columns.
        assert!(teams.iter().any(|t| t.members[0] != t.members[1]));
    }

    #[test]
    fn seed_schedule_slides() {
        let cfg =
            TrainConfig { config_seed: 10, increment_seed_every_trial: true, ..Default::default() };
        assert_eq!(generation_seed(&cfg, 2, 3), 15);
        assert_eq!(rollout_seeds(13, 3), vec![14, 15, 16]);
        assert_eq!(rollout_seeds(14, 3), vec![15, 16, 17]);
    }

    #[test]
    fn mutation_rate_and_scale() {
        let mut rng = generation_rng(1);
        let mut g = vec![0.0; 100_000];
        mutate(&mut rng, &mut g, 0.2, 1.0);
        let changed: Vec<f64> = g.iter().copied().filter(|&w| w != 0.0).collect();
        let frac = changed.len() as f64 / g.len() as f64;
        assert!((frac - 0.2).abs() < 0.01, "{frac}");
        let var = changed.iter().map(|w| w * w).sum::<f64>() / changed.len() as f64;
        assert!((var - 1.0).abs() < 0.05, "{var}");
        let mut h = vec![0.5; 50];
        mutate(&mut rng, &mut h, 0.0, 1.0);
        assert!(h.iter().all(|&w| w == 0.5));
    }

    #[test]
    fn tournament_picks_best_of_drawn() {
        let mut rng = generation_rng(5);
        let f = [0.1, 0.9, 0.3, 0.2];
        // Size = population: always the global best.
        for _ in 0..20 {
            assert_eq!(tournament(&mut rng, &f, 4), 1);
        }
        // Size 1: uniform pick.
        let mut seen = [0; 4];
        for _ in 0..400 {
            seen[tournament(&mut rng, &f, 1)] += 1;
        }
        assert!(seen.iter().all(|&c| c > 50), "{seen:?}");
        // Ties go to the first drawn: with equal fitness, every index wins.
        let eq = [1.0; 4];
        let mut seen = [0; 4];
        for _ in 0..400 {
            seen[tournament(&mut rng, &eq, 3)] += 1;
        }
        assert!(seen.iter().all(|&c| c > 0));
    }

    #[test]
    fn selection_keeps_elites_unmutated_and_fills_population() {
        // Two populations of 4; genomes encode (population, index).
        let pops: Vec<Vec<Genome>> =
            (0..2).map(|a| (0..4).map(|i| vec![(10 * a + i) as f64; 3]).collect()).collect();
        // Team 2 (members 3, 0) has the best mean G; in population 0 individual
        // 1 has the best shaped fitness, in population 1 individual 2.
        let summaries = vec![
            summary(4, vec![0, 1], &[0.2, 0.2], &[vec![0.0, 0.1], vec![0.0, 0.1]]),
            summary(3, vec![1, 2], &[0.5, 0.3], &[vec![0.4, 0.4], vec![0.4, 0.4]]),
            summary(2, vec![3, 0], &[0.9, 0.9], &[vec![0.2, 0.0], vec![0.2, 0.0]]),
            summary(1, vec![2, 3], &[0.1, 0.0], &[vec![0.0, 0.0], vec![0.0, 0.0]]),
        ];
        let cfg = TrainConfig {
            population_size: 4,
            n_team_elites: 1,
            n_individual_elites: 1,
            n_tourn_teams: 0,
            tournament_size: 4,
            mut_indpb: 0.0,
            ..Default::default()
        };
        let mut rng = generation_rng(0);
        let next = select_and_mutate(&mut rng, &cfg, &pops, &summaries);
        assert_eq!(next[0].len(), 4);
        assert_eq!(next[1].len(), 4);
        // Team elite first: team 2's members.
        assert_eq!(next[0][0], vec![3.0; 3]);
        assert_eq!(next[1][0], vec![10.0; 3]);
        // Individual elites: pop 0 index 1 (D 0.4), pop 1 index 2 (D 0.4).
        assert_eq!(next[0][1], vec![1.0; 3]);
        assert_eq!(next[1][1], vec![12.0; 3]);
        // Tournament of the whole population (no mutation): the best by D.
        assert_eq!(next[0][2], vec![1.0; 3]);
        assert_eq!(next[1][3], vec![12.0; 3]);

        // With mutation every tournament offspring differs, elites do not.
        let cfg = TrainConfig { mut_indpb: 1.0, ..cfg };
        let next = select_and_mutate(&mut rng, &cfg, &pops, &summaries);
        assert_eq!(next[0][0], vec![3.0; 3]);
        assert_eq!(next[0][1], vec![1.0; 3]);
        assert_ne!(next[0][2], vec![1.0; 3]);
    }

    #[test]
    fn team_tournament_adds_mutated_copies_of_the_winner() {
        let pops: Vec<Vec<Genome>> =
            (0..2).map(|a| (0..2).map(|i| vec![(10 * a + i) as f64; 2]).collect()).collect();
        let summaries = vec![
            summary(2, vec![0, 1], &[1.0], &[vec![0.0, 0.0]]),
            summary(1, vec![1, 0], &[0.0], &[vec![0.0, 0.0]]),
        ];
        let cfg = TrainConfig {
            population_size: 2,
            n_team_elites: 0,
            n_individual_elites: 0,
            n_tourn_teams: 2,
            mut_indpb: 0.0,
            ..Default::default()
        };
        let mut rng = generation_rng(9);
        let next = select_and_mutate(&mut rng, &cfg, &pops, &summaries);
        assert_eq!(next[0], vec![vec![0.0; 2], vec![0.0; 2]]);
        assert_eq!(next[1], vec![vec![11.0; 2], vec![11.0; 2]]);
    }
}
