# team4's recipe trained from scratch in full missions (issue 14 item 2): the same settings as
# ../team4/train.yaml (4 vehicles, 20 swimmers uniform in pav90, 300 s, population 50 x 20
# rollouts, difference rewards), but `rollout_model: mission` from generation 0, with no seed
# networks: the in-process MOOS mission of train-pav90 with our helm, the neural-network
# behavior, COLREGs on as the authors ran (`colregs: true`), the op region, uSimMarineV22,
# node reports, contacts and the rescue manager. 30 generations x 1,000 missions = 30,000
# missions, the paper's budget for its 4-vehicle team. `config_seed: 200` so its rollouts are
# neither the dynamic-model run's (0) nor the warm-started full-mission run's (100).
#
# Run and resume, from the repository root (the same command both times):
#
#     mmocic train missions/nets/team4-scratch/train.yaml --out missions/nets/team4-scratch/run --resume
#
# The run keeps only its newest checkpoint (`delete_previous_checkpoint: true`); while a
# generation runs every finished mission is in `run/trial_0/journal.csv`, so a run killed
# mid-generation loses only the missions that were running, and `--resume` (also from a fresh
# clone of a commit of the run directory) ends with the same bytes as an uninterrupted run.
# The training curve (best team, population mean, FollowCOM on the same configurations):
#
#     mmocic train missions/nets/team4-scratch/train.yaml --out missions/nets/team4-scratch/run --curve
num_processes: 2
num_generations: 29
config_seed: 200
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
swimmer_spawner: random
swimmer_spawner.random.num: 20
swimmer_spawner.random.distribution: uniform
swimmer_spawner.random.polygon: "60,10:-75.5402,-54.2561:-36.9866,-135.58:98.5536,-71.3241"
vehicle_spawner: fixed
vehicle_spawner.fixed.vehicle_poses:
  - {x: 13.0, y: -20.0, heading: 181.0}
  - {x: 15.0, y: -22.0, heading: 181.0}
  - {x: 11.0, y: -18.0, heading: 181.0}
  - {x: 17.0, y: -24.0, heading: 181.0}
max_db_uptime: 300
rollout_model: mission
scenario: train-pav90
colregs: true
