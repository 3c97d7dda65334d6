# The baseline for table_sliding.yaml: the same press, then the same sideways trajectory with the
# deformation feedback switched off (arm.z stays where press left it).
sequence: table_sliding_open_loop
scene: {task: table, object: mid}
control: {rate_hz: 5, max_ticks: 400}
skills:
  press:
    type: funnel
    demo: {translate_m: -0.035, axis: z, over_s: 1.5}
    target_dims: [ring.strain.proximal, ring.strain.distal]  # what pressing bends; one actuator reaches two
    actuators: [arm.z]
    threshold: 0.04  # as table_sliding.yaml's press
    probe_amplitude: -0.05  # as table_sliding.yaml's press
    max_jacobians: 2
    patience: 2  # the arm reaches a new target within one period, the fingers a little later
    memory: memories/table_open_loop.press.npz
  sideways:
    type: open_loop
    steps: [{set: {arm.x: 0.954545}, over_s: 20.0}]  # as table_sliding.yaml
tree:
  sequence:
    - press
    - {parallel: [sideways], policy: success_on_one, name: slide}
