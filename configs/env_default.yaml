# FlexProbeLanding-v0 defaults (the same values as flexland_env/envs/config.py; a test keeps them equal).
# Load another file with gym.make("FlexProbeLanding-v0", config="my_env.yaml"); override fields with
# overrides={"time_limit": 120.0, "scene.probe.edge_length": 0.1}.

scene_file: null            # scene YAML, relative to this file (null: the built-in default scene)
scene:                      # scene fields set over it
  probe: {edge_length: 0.15, model: rigid}                # the rigid rung on the coarse chassis (docs/ENV.md)
  integrator: {safety: 0.7}                               # its contact step: 0.7 of its limit (docs/ENV.md, restitution)
  simulation: {rest_speed: 0.003, rest_duration: 5.0}     # "settled": < 3 mm/s in contact for 5 s
control_interval: 0.5       # s of simulated time per env step
time_limit: 300.0           # s of simulated time per episode (truncation)
escape_altitude: 500.0      # m above the surface: escaped (the landing metrics' ESCAPE_ALTITUDE)
paper_case: false           # true: every reset is the scene's own start (the paper's case)

thrusters:
  max_thrust: 1.0           # N per thruster: the ~1 N class of cold-gas thrusters (4.5 mN .. 10 N)
  total_impulse: 333.0      # N s: 0.5 kg of nitrogen at Isp 68 s (0.5 x 68 x 9.80665)

reward:                     # r = settle_bonus 1[settled] - failure_penalty 1[escaped or overturned]
  settle_bonus: 100.0       #     - drift (rho_t - rho_{t-1}) - speed |v| dt - propellant J
  failure_penalty: 100.0
  drift: 10.0               # per m of horizontal distance from the site
  speed: 1.0                # per (m/s) x s
  propellant: 0.05          # per N s of impulse spent

reset:                      # all uniform, in the local frame of the drawn site
  height: [0.2, 0.6]        # m, chassis centre above the site
  lateral_offset: 1.0       # m, radius of the disk of horizontal start offsets
  descent_speed: [0.0, 0.1]   # m/s towards the surface (a spring push-off: MASCOT left Hayabusa2 at ~5 cm/s)
  lateral_speed: 0.05       # m/s, radius of the disk of horizontal velocities
  tilt: 10.0                # deg, chassis normal from the site normal (any axis, any yaw)
  spin: 0.01                # rad/s, bound of each angular-velocity component
  site_angle: 30.0          # deg, half-angle of the cap of sites around the scene's site
  materials: [silicone_rubber, 2.0e6]   # chassis materials, equally likely (preset or Young's modulus, Pa)
