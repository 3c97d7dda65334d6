# The paper's cube reconfiguration (Sec. V-F, Fig. 6): clamp → spin → shift → gait, the cube pinched off the palm
# between the thumb and the middle and ring fingertip pads, on hand v5 (v4's side chambers, silicone-soft pads:
# docs/hand.md says what differs from the RH3 and why).
#
# - clamp: a Δs funnel, as in the paper: the operator presses the cube into the fingers, the thumb squeezes until
#   the fingers' bend strains have changed as the push changed them.
# - spin: the hand's own turn, open loop: both side chambers carry the middle and ring pads towards the index
#   finger while the thumb's swing carries its pad towards the little finger, a couple about the palm normal;
#   past the diagonal the squeeze carries the cube on (the hardware's own funnel). As a Δs funnel it is not
#   reproduced on this hand: docs/design-notes.md gives what was measured.
# - shift: open loop, from the turned cube: more swing and roll, the side chambers eased, the little finger
#   curled under the cube. (The shift funnel of sequences/shift.yaml does not move a turned cube.)
# - gait: open loop: the palm folds, the little finger takes the cube, the ring finger lets go.
#
# `funnels run` records the clamp's demonstration before it starts. Judged by the cube (docs/results.md).
sequence: cube_reconfiguration
scene:
  task: cube
  hand: v5
  cube_width_m: 0.045
  grasp: pinch
control:
  rate_hz: 5
  max_jacobians: 5
  max_ticks: 800
skills:
  clamp:
    # squeeze the cube between the thumb and the middle and ring fingers: the operator presses it into them
    type: funnel
    demo: {push_n: 1.0, axis: y, over_s: 1.5}
    target_dims: [middle.strain.proximal, middle.strain.distal, ring.strain.proximal, ring.strain.distal]
    actuators: [thumb.tip, thumb.scaffold.1]
    threshold: 0.02
    target_mode: change
    entry: {contact: [thumb, ring]}
    memory: memories/cube.clamp.npz
  spin:
    # counter-clockwise about the palm normal: the side chambers against the thumb's swing (with its roll,
    # flex and tip) over 10 s, then held while the squeeze carries the cube past the diagonal
    type: open_loop
    steps:
      - set: {middle.side: 0.754, ring.side: 0.869, thumb.scaffold.2: 0.294, thumb.scaffold.3: 0.213,
              thumb.scaffold.1: 0.342, thumb.tip: 0.208}
        over_s: 10.0
        hold_s: 2.0
  shift:
    # towards the little finger: the swing and roll push the turned cube on, the side chambers ease (they would
    # turn it further), the little finger curls under it, the thumb's tip and flex keep the squeeze
    type: open_loop
    steps:
      - set: {thumb.scaffold.2: 0.414, thumb.scaffold.3: 0.294, middle.side: 0.068, ring.side: 0.078,
              little.proximal: 0.43, little.distal: 0.052, thumb.tip: 0.058, thumb.scaffold.1: 0.459}
        over_s: 2.0
        hold_s: 2.0
  gait:
    # the palm folds (its bellows brings the little finger in towards the thumb), the little finger curls onto
    # the cube, then both ring-finger compartments deflate: the little finger and the thumb hold it
    type: open_loop
    steps:
      - {set: {palm: 0.322}, over_s: 1.0, hold_s: 0.2}
      - {set: {little.proximal: 0.673, little.distal: 0.082}, over_s: 1.0, hold_s: 0.5}
      - {set: {ring.proximal: 0.0, ring.distal: 0.0}, over_s: 1.0, hold_s: 0.6}
tree:
  sequence: [clamp, spin, shift, gait]
expect:
  # judged by the cube's pose: what `funnels run` exits 0 for
  max_drop_m: 0.01
  skills:
    spin: {turn_deg: [75.0, 105.0], max_tilt_deg: 15.0}
    shift: {moved_m: {x: [0.01, 0.05]}}
    gait: {touching: [little], not_touching: [ring]}
