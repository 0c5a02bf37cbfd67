# Training the committed team8 further in full missions (issue 14 item 2): a copy of train.yaml here with
# `rollout_model: mission`, i.e. the in-process MOOS mission of train-pav90 (the authors'
# 150 x 90 m training region, 8 rescue vehicles, 40 swimmers, 300 s): our helm with the
# neural-network behavior, COLREGs on as the authors ran (`colregs: true`), the op region,
# uSimMarineV22 with its PID, node reports, contacts and the rescue manager. Generation 0 is
# warm-started from the committed team (`seed_networks: .` = this directory's
# neural_network_abe<k>.csv, resolved against this file's directory): each population holds
# the team's network unmutated plus mutated copies. 10 generations x 1,000 missions.
# `config_seed: 100` so its rollouts are not the dynamic-model run's.
#
# Run and resume, from the repository root (the same command both times):
#
#     mmocic train missions/nets/team8/train-mission.yaml --out missions/nets/team8/mission-run --resume
#
# A generation of 1,000 full missions takes 10-80 minutes on two cores. The run keeps only its
# newest checkpoint (`delete_previous_checkpoint: true`), and while a generation runs every
# finished mission is in `mission-run/trial_0/journal.csv`: a run killed mid-generation (the
# end of a session) loses only the missions that were running, and `--resume` (also from a
# fresh clone of a commit of the run directory) ends with the same bytes as an uninterrupted
# run. Raise num_generations and resume to go on. The training curve (best team, population
# mean, FollowCOM on the same configurations):
#
#     mmocic train missions/nets/team8/train-mission.yaml --out missions/nets/team8/mission-run --curve
num_processes: 2
num_generations: 9
config_seed: 100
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
swimmer_spawner.random.num: 40
swimmer_spawner.random.distribution: uniform
swimmer_spawner.random.polygon: "60,10:-75.5402,-54.2561:-36.9866,-135.58:98.5536,-71.3241"
vehicle_spawner: fixed
vehicle_spawner.fixed.vehicle_poses:
  - {x: 13.0, y: -20.0, heading: 181.0}
  - {x: 15.0, y: -22.0, heading: 181.0}
  - {x: 11.0, y: -18.0, heading: 181.0}
  - {x: 17.0, y: -24.0, heading: 181.0}
  - {x: 9.0, y: -16.0, heading: 181.0}
  - {x: 19.0, y: -26.0, heading: 181.0}
  - {x: 7.0, y: -14.0, heading: 181.0}
  - {x: 21.0, y: -28.0, heading: 181.0}
max_db_uptime: 300
rollout_model: mission
scenario: train-pav90
colregs: true
seed_networks: .
