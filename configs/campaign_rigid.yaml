# A passive landing campaign on the rigid rung: release dispersions of a hovering spacecraft, the
# regolith unknown within its plausible range (flexland_env/campaign/schema.py documents every field).
#   python -m flexland_env.campaign run configs/campaign_rigid.yaml --out runs/rigid [--workers 2]
#   python -m flexland_env.campaign report runs/rigid
name: rigid_passive
model: {probe: rigid, edge_length: 0.15, surface: spherical_harmonics}
engine: auto                  # the batched rigid landers (flexland_env.dynamics.steppers.landers.Landers)
scene:                        # the env's scene settings (configs/env_default.yaml)
  integrator: {safety: 0.7}   # the rigid rung's contact step at 0.7 of its limit (docs/ENV.md)
  simulation: {rest_speed: 0.003, rest_duration: 5.0}   # at rest: < 3 mm/s in contact for 5 s
controller: passive             # or: policy ppo50 (a committed policy flies each landing in the env)
landings: 10000
seed: 0
sampling: random
time_limit: 300.0             # s of simulated time per landing
sample_interval: 0.5          # s between the samples the rest test reads (the env's control interval)
batch: 25                     # landings per task and per chunk file
outcomes: {success_radius: 2.0}   # success: settled upright within 2 m of the site
parameters:
  site.angle: {uniform: [0.0, 30.0]}          # deg from the scene's site (the +z pole on the default body)
  site.azimuth: {uniform: [0.0, 360.0]}       # deg
  release.height: {uniform: [0.2, 0.6]}       # m above the site
  release.x: {normal: [0.0, 0.3]}             # m, release dispersion along the site's tangents
  release.y: {normal: [0.0, 0.3]}
  release.vx: {normal: [0.0, 0.02]}           # m/s, the separation's lateral dispersion
  release.vy: {normal: [0.0, 0.02]}
  release.vz: {uniform: [-0.1, 0.0]}          # m/s, a spring push-off towards the surface
  attitude.tilt: {uniform: [0.0, 10.0]}       # deg
  attitude.tilt_axis: {uniform: [0.0, 360.0]} # deg
  attitude.yaw: {uniform: [0.0, 360.0]}       # deg
  rate.x: {uniform: [-0.01, 0.01]}            # rad/s
  rate.y: {uniform: [-0.01, 0.01]}
  rate.z: {uniform: [-0.01, 0.01]}
  scene.contact.restitution: {uniform: [0.1, 0.6]}              # MASCOT's and Philae's bounces: 0.1-0.6
  scene.contact.friction: {normal: [0.6, 0.1], within: [0.3, 0.9]}
  scene.contact.regolith_young_modulus: {log_uniform: [1.0e7, 1.0e8]}   # Pa: loose granular regolith, 10-100 MPa
                                # at low confinement (flexland_env/contact.py); Bennu's is weaker still
