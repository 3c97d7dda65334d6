# Shift in the palm grasp (the first design, not reproduced: docs/experiments.md). Sec. V-E of the paper:
# the cube translates towards the little finger.
# The target is the ring finger's four strains at the end of a demonstration in which the operator
# moves the cube 1 cm along +x with the actuation held; the thumb (tip and scaffold) and the little
# finger replicate the operator's push, as in the paper.
sequence: shift_palm
scene:
  task: cube
  # the palm grasp was studied on hand v2.3; on v3 the thumb lies over the cube's top face and the middle
  # finger touches it at its root with 0.42 N, which its strains do not sense
  hand: v2.3
  cube_width_m: 0.045
  palm_inclination_deg: 0
control:
  rate_hz: 5
  max_jacobians: 5
skills:
  shift:
    type: funnel
    demo: {translate_m: 0.01, axis: x, over_s: 2.0}
    target_dims: [ring.strain.*]
    actuators: [thumb.tip, thumb.scaffold.1, thumb.scaffold.2, thumb.scaffold.3, little.proximal, little.distal]
    threshold: 0.008
    entry: {contact: [thumb, ring]}
    max_ticks: 300
    memory: memories/shift_palm.npz
tree: shift
