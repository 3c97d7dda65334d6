# The paper's cube reconfiguration (Sec. V-F, Fig. 6): clamp → spin → shift → gait, in the pinch grasp
# (the cube held off the palm between the thumb and the middle/ring fingertip pads).
# Each feedback skill's target comes from a demonstration (the operator moves the cube with the
# actuation held); `funnels run` records any missing demonstration before it starts.
#
# Status (docs/experiments.md): spin is not reproduced — it runs out of Jacobians and the sequence
# stops there. Without it, `--set "tree={sequence: [clamp, shift, gait]}"` succeeds: the shift moves
# the cube more than 1 cm towards the little finger and the gait leaves it held by the thumb, middle
# and little fingers, off the ring finger (tested in tests/test_control_on_hand.py).
sequence: cube_reconfiguration
scene:
  task: cube
  cube_width_m: 0.045
  grasp: pinch
control:
  rate_hz: 5
  max_jacobians: 5
  max_ticks: 800
skills:
  clamp:
    # squeeze the cube between thumb and middle and ring fingers: the operator presses it into them
    type: funnel
    demo: {push_n: 2.0, axis: y, over_s: 1.5}  # 1 N moved Δs less than the threshold on hand v2: no squeeze
    target_dims: [middle.strain.proximal, middle.strain.distal, ring.strain.proximal, ring.strain.distal]
    actuators: [thumb.tip, thumb.scaffold.1]
    threshold: 0.02
    target_mode: change
    entry: {contact: [thumb, ring]}
    memory: memories/cube.clamp.npz
  spin:
    # counter-clockwise about the palm normal. Actuators: the thumb and the middle finger's distal
    # chamber, which carry the open-loop spin found in docs/experiments.md; target dimensions: the
    # two channels on which the demonstration and that spin change Δs the same way.
    type: funnel
    demo: {rotate_deg: 90, axis: z, over_s: 3.0}
    target_dims: [middle.strain.twist, thumb.strain.lateral]
    actuators: [thumb.scaffold.2, thumb.scaffold.3, thumb.tip, middle.distal]
    threshold: 0.04
    probe_amplitude: 0.05
    target_mode: change
    entry: {contact: [thumb, middle]}
    memory: memories/cube.spin.npz
  shift:
    # towards the little finger: sequences/shift.yaml's funnel with a 2 cm demonstration, so that one
    # shift moves the cube the centimetre the task asks (hand v2.3: +12.0 mm; from 10 perturbed starts
    # +10.7 to +13.8 mm, 9/10 with clamp and gait). With shift.yaml's 1 cm it moves 7 mm and had to run
    # twice, and a second shift pushed the swing past 0.55, where the pinched cube snaps over (8/10).
    type: funnel
    demo: {translate_m: 0.02, axis: x, over_s: 2.0}
    target_dims: [ring.strain.twist, ring.strain.proximal]
    actuators: [thumb.scaffold.2, thumb.scaffold.3, little.proximal, little.distal]
    threshold: 0.018  # as sequences/shift.yaml
    probe_amplitude: 0.02
    max_step: 0.03
    patience: 2
    broyden: true
    target_mode: change
    entry: {contact: [thumb, ring]}
    memory: memories/cube.shift.npz
  gait:
    # open loop: the palm folds a little (its bellows brings the little finger in towards the thumb, as
    # the open-loop pass of hand/open_loop.py does), the little finger curls onto the cube, then both
    # ring-finger compartments deflate. Without the fold a cube under 3.8 cm, pinched by the ring pad
    # alone, tumbles as the ring lets go (3.2 cm: turned -75°, tilted 49°; docs/experiments.md).
    type: open_loop
    steps:
      - {set: {palm: 0.3}, over_s: 1.0, hold_s: 0.2}
      - {set: {little.proximal: 0.9, little.distal: 0.15}, over_s: 1.0, hold_s: 0.5}
      - {set: {ring.proximal: 0.0, ring.distal: 0.0}, over_s: 1.0, hold_s: 0.6}
tree:
  sequence: [clamp, spin, shift, gait]
