# The config that trained missions/nets/team8 (mmocic train missions/nets/team8/train.yaml).
# 8 vehicles, 40 swimmers uniform in pav90, 300 s, pop 50 x 20 rollouts, 16 generations
# (16,000 missions), difference rewards, rollout_model dynamic (see README.md here).
num_processes: 2
num_generations: 15
config_seed: 0
increment_seed_every_trial: false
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
rollout_model: dynamic
