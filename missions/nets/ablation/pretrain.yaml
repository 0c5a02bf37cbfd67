# Phase 1 of the ablation team (issue 14; mmocic.md §13): the paper's ablation team was trained
# for 100,000 missions with a time-bonus fitness and COLREGs off. Phase 1 pre-trains from scratch
# in the trainer's `dynamic` model (the mission's uSimMarineV22 + PID driven by the networks at
# the helm's 4 Hz; no helm, no COLREGs, no op region): 90 generations after generation 0, i.e.
# 91 x 1000 = 91,000 missions. Phase 2 (train.yaml here) finishes in full missions.
#
# Region and start poses are those of the ablation test, paper-12v (pav60, 100 x 60 m, the
# rescue vehicles' start poses along its first edge): the paper names a "tight region" for the
# test and does not say where the team was trained (mmocic.md §13).
#
#     mmocic train missions/nets/ablation/pretrain.yaml --out missions/nets/ablation/pretrain
num_processes: 2
num_generations: 90
config_seed: 0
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
rollout_model: dynamic
