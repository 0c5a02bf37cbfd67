# Held-out check (issue 14): phase 2b's team (run-colregs generation 8's best, the end of the run, trained with COLREGs on) on 50 fresh train-pav60 configurations,
# seeds 1001-1050 (config_seed 1000; training used 1-119), COLREGs at weight 0 (colregs: false), as in training.
# One team (population_size 1), generation 0 only: its 50 rollouts are the measurement.
#
#     mmocic train missions/nets/ablation/validation/p4.yaml --out missions/nets/ablation/validation/p4
#     mmocic train missions/nets/ablation/validation/p4.yaml --out missions/nets/ablation/validation/p4 --curve
num_processes: 2
num_generations: 0
config_seed: 1000
increment_seed_every_trial: false
delete_previous_checkpoint: true
rescue_observation_radius: 100
neural_network_structure: [16, 10, 5, 2]
sense_vehicles: true
num_vehicle_sectors: 8
neural_network_action_bounds: [[0.0, 1.0], [-180.0, 180.0]]
population_size: 1
num_rollouts_per_team: 50
n_team_elites: 1
n_individual_elites: 0
n_tourn_teams: 0
tournament_size: 3
mut_indpb: 0.2
mut_std: 1.0
rewards.same: difference
time_bonus: true
colregs: false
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
scenario: ../train-pav60.moos
seed_networks: ../run-colregs/trial_0/gen_8
