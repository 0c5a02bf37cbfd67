# Phase 2b of the ablation team (issue 14), an experiment beside phase 2 (train.yaml): the same
# 9 generations x 1,000 full missions in train-pav60.moos, warm-started from the same phase-1 team
# and with the same rollout configurations (config_seed 91), but with COLREGs ON (`colregs: true`:
# rescue.bhv's AvdColregsV22 at its weight, among the four rescue vehicles) instead of at weight 0.
#
# Why: on 50 fresh configurations (seeds 1001-1050, the trainer's own fitness), phase 2's team
# beats phase 1's by 0.120 +- 0.038 in G with COLREGs at weight 0, but loses 0.127 +- 0.036 as soon
# as COLREGs is on, where phase 1's team loses nothing (README.md here, "Why phase 2 got worse").
# Full missions with COLREGs off taught the team close-quarters moves that COLREGs then breaks.
# This run tests whether training with COLREGs on keeps phase 2's gain at test time. It is a
# deviation from the paper's recipe (COLREGs off in training), named as such in README.md.
#
#     mmocic train missions/nets/ablation/train-colregs.yaml --out missions/nets/ablation/run-colregs --resume
#     mmocic train missions/nets/ablation/train-colregs.yaml --out missions/nets/ablation/run-colregs --curve
num_processes: 2
num_generations: 8
config_seed: 91
increment_seed_every_trial: false
delete_previous_checkpoint: true
rescue_observation_radius: 100
neural_network_structure: [16, 10, 5, 2]
sense_vehicles: true
num_vehicle_sectors: 8
neural_network_action_bounds: [[0.0, 1.0], [-180.0, 180.0]]
population_size: 50
num_rollouts_per_team: 20
n_team_elites: 3
n_individual_elites: 3
n_tourn_teams: 0
tournament_size: 3
mut_indpb: 0.2
mut_std: 1.0
rewards.same: difference
time_bonus: true
colregs: true
swimmer_spawner: random
swimmer_spawner.random.num: 20
swimmer_spawner.random.distribution: uniform
swimmer_spawner.random.polygon: "60,10:-30.3602,-32.8374:-4.6578,-87.0535:85.7024,-44.2161"
vehicle_spawner: fixed
vehicle_spawner.fixed.vehicle_poses:
  - {x: 56.72, y: 2.91, heading: 154.64}
  - {x: 49.49, y: -0.52, heading: 154.64}
  - {x: 42.26, y: -3.94, heading: 154.64}
  - {x: 35.03, y: -7.37, heading: 154.64}
max_db_uptime: 300
rollout_model: mission
scenario: train-pav60.moos
seed_networks: pretrain/trial_0/best
