# The in-hand shift as the paper declares it (Sec. V-E): the pinched cube towards the little finger, with the
# paper's six actuators (the thumb's four and the little finger's two), its target the ring finger's four
# strain dimensions, and its memory keyed on the thumb's T2 and T3 bend sensors and the ring and thumb strains.
# Learnt at 4.5 cm, palm up. Where it differs from the paper: our thumb's T2 and T3 are the scaffold's swing and
# roll bend sensors (`thumb.bend.2`, `thumb.bend.3`); the paper gives no threshold (ours, 0.04: docs/results.md says why).
# `sequences/shift.yaml` is this project's variant: two target dimensions and four actuators (docs/results.md).
sequence: shift_paper
scene:
  task: cube
  cube_width_m: 0.045
  grasp: pinch
control:
  rate_hz: 5
  max_jacobians: 5
skills:
  shift:
    type: funnel
    demo: {translate_m: 0.01, axis: x, over_s: 2.0}
    target_dims: [ring.strain.proximal, ring.strain.distal, ring.strain.twist, ring.strain.lateral]
    actuators: [thumb.tip, thumb.scaffold.1, thumb.scaffold.2, thumb.scaffold.3, little.proximal, little.distal]
    key_dims: [thumb.bend.2, thumb.bend.3, 'ring.strain.*', 'thumb.strain.*']
    threshold: 0.04
    probe_amplitude: 0.02
    max_step: 0.03
    patience: 2
    broyden: true
    target_mode: change
    entry: {contact: [thumb, ring]}
    max_ticks: 300
    memory: memories/shift_paper.npz
tree: shift
