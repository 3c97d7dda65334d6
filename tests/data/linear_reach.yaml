# One funnel on an analytic plant: the experiments' machinery without physics.
sequence: linear_reach
scene:
  task: linear
  sensors: [ring.strain.a, ring.strain.b, ring.strain.twist]
  actuators: [p, q, r]
  jacobian: [[1.0, 0.2, 0.3], [0.3, 1.0, 0.2], [0.5, 0.5, 1.0]]
  start: [0.1, 0.1, 0.1]
control: {rate_hz: 5, max_ticks: 300}
skills:
  reach:
    type: funnel
    target: {ring.strain.a: 0.5, ring.strain.b: 0.5}
    target_dims: [ring.strain.a, ring.strain.b]
    actuators: [p, q, r]
    threshold: 0.02
tree: reach
