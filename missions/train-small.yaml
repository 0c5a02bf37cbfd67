# A small training run that finishes in seconds: 4 vehicles (train-pav90's poses), the
# kinematic rollout model, 4 teams x 1 rollout, generations 0..=1.
scenario: train-pav90
rollout_model: kinematic
num_generations: 1
population_size: 4
num_rollouts_per_team: 1
n_team_elites: 1
n_individual_elites: 1
n_tourn_teams: 0
