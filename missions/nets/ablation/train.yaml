# Phase 2 of the ablation team (issue 14; mmocic.md §13): the paper's ablation team was trained
# for 100,000 missions with a time-bonus fitness and COLREGs off. Phase 1 (pretrain.yaml here,
# 91,000 missions in the `dynamic` model) pre-trained it from scratch; phase 2 finishes it in full
# in-process missions (our helm with the NN behavior and the op region, COLREGs at weight 0, the
# simulator and PID, node reports, contacts and the rescue manager): generation 0 holds phase 1's
# best team unmutated plus mutated copies, and 9 generations x 1000 missions bring the total to
# 100,000. The mission is train-pav60.moos here: paper-12v's region and rescue start poses.
#
#     mmocic train missions/nets/ablation/train.yaml --out missions/nets/ablation/run [--resume]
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
scenario: train-pav60.moos
seed_networks: pretrain/trial_0/best
