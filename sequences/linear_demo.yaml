# A sequence on an analytic plant (s = J·a): try trees, fallbacks and retries without physics.
sequence: linear_demo
scene:
  task: linear
  sensors: [ring.strain.a, ring.strain.b, thumb.strain.a]
  actuators: [p, q]
  jacobian: [[1.0, 0.2], [0.3, 1.0], [0.5, 0.5]]
  start: [0.1, 0.1]
control: {rate_hz: 5, max_jacobians: 5, max_ticks: 500}
skills:
  reach:
    type: funnel
    target: {ring.strain.a: 0.5, ring.strain.b: 0.6}
    target_dims: [ring.strain.*]
    actuators: [p, q]
    threshold: 0.02
    entry: {contact: [ring]}
  impossible:
    type: funnel
    target: {thumb.strain.a: 3.0}
    target_dims: [thumb.strain.a]
    actuators: [p, q]
    threshold: 0.02
  relax:
    type: open_loop
    steps: [{set: {p: 0.2, q: 0.2}, over_s: 1.0, hold_s: 0.4}]
  reached:
    type: condition
    error_below: {skill: reach, bound: 0.05}
subtrees:
  attempt:
    fallback: [impossible, reach]
tree:
  sequence:
    - attempt
    - reached
    - {timeout: relax, ticks: 20}
