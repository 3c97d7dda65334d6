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
    # hand v3's pinch squeezes less than v2.3's (the thumb 0.88 N at 4.5 cm, v2.3's 1.56 N) and gives way under
    # the 2 N push that v2.3 needed (there 1 N moved Δs less than the threshold: no squeeze); 1.5 N too
    demo: {push_n: 1.0, axis: y, over_s: 1.5}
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
    # towards the little finger: sequences/shift.yaml's funnel with a longer demonstration, so that one shift
    # moves the cube the centimetre the task asks. Hand v3, 10 perturbed starts (`funnels experiment robustness`,
    # docs/experiments.md): with 1.5 cm the cube moves +9.6 to +12.5 mm, 9 of 10 by 1 cm or more; with 2 cm
    # (hand v2.3's), +15 mm, but 4 of 10 tumble over (turned about 100°); with 1.75 cm, 2 of 10 fail; with 1.2 cm,
    # +8.5 to +10.5 mm. (On v2.3 shift.yaml's 1 cm moved it 7 mm, and a second shift snapped it over.)
    type: funnel
    demo: {translate_m: 0.015, axis: x, over_s: 2.0}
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
    # open loop: the palm folds (its bellows brings the little finger in towards the thumb), the little
    # finger curls onto the cube, then both ring-finger compartments deflate: hand v3's open-loop pass
    # (hand.open_loop.PASSES). Without the fold a cube under 3.8 cm, pinched by the ring pad alone, tumbles
    # as the ring lets go (hand v2.3 at 3.2 cm: turned -75°, tilted 49°; docs/experiments.md).
    type: open_loop
    steps:
      - {set: {palm: 0.52}, over_s: 1.0, hold_s: 0.2}
      - {set: {little.proximal: 0.683, little.distal: 0.054}, over_s: 1.0, hold_s: 0.5}
      - {set: {ring.proximal: 0.0, ring.distal: 0.0}, over_s: 1.0, hold_s: 0.6}
tree:
  sequence: [clamp, spin, shift, gait]
