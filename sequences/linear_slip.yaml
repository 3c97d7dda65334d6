# An analytic plant whose grasp slips mid-skill: s = J·a for the first 3 s, then the plant answers the actuation
# through another Jacobian (30° away), continuously. The paper names the weakness this shows: a probed Jacobian
# goes stale when the actuators start to slip. `funnels experiment estimators sequences/linear_slip.yaml` compares
# the paper's probes with probes refined online (docs/results.md).
sequence: linear_slip
scene:
  task: linear
  sensors: [ring.strain.a, ring.strain.b, ring.strain.c]
  actuators: [p, q, r]
  jacobian: [[1.0, 0.3, 0.0], [0.2, 1.0, 0.4], [0.0, 0.3, 0.8]]
  start: [0.2, 0.2, 0.2]
  slip:
    after_s: 3.0
    jacobian: [[0.4, 0.9, 0.0], [-0.6, 0.5, 0.3], [0.2, 0.0, 1.0]]
control: {rate_hz: 5, max_jacobians: 5, max_ticks: 600}
skills:
  reach:
    type: funnel
    target: {ring.strain.a: 0.75, ring.strain.b: 0.84, ring.strain.c: 0.59}
    target_dims: ['ring.strain.*']
    actuators: [p, q, r]
    threshold: 0.004
    probe_amplitude: 0.02
    max_step: 0.02
    max_ticks: 300
tree: reach
