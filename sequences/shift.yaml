# Shift with the cube pinched off the palm between the thumb and the middle/ring fingertip pads
# (a cube under 3.8 cm between the thumb and the ring pad alone: hand/scenes.py says why).
# Target: the ring finger's twist and proximal strain, changed as the demonstration changed them.
# - Not its lateral strain (the paper used all four): the operator translates the cube without
#   tilting it, but the thumb's swing always tilts it a little, which bends the ring finger sideways
#   the other way; with lateral in the target no actuation reaches it (1 of 12 inclinations
#   succeeded, against 11 of 12 without at the same settings, docs/experiments.md).
# - Not its distal strain: at some inclinations and widths it moves the other way from the
#   demonstration as the cube goes on. Without it the target can be tightened to 0.015, and the
#   funnel then carries the cube 5.3-6.6 mm instead of stopping near 5 mm (docs/experiments.md).
# Actuators: the thumb's swing and roll, which move the pinched cube along ±x, and the little
# finger, as in the paper (it reaches only cubes wider than 4.5 cm in this grasp). The thumb's tip
# and flex are left out: they set the squeeze, and a funnel that loosens the pinch drops the cube.
# Small probes, larger steps, patience 2 and Broyden refinement were the best of the sweeps in
# docs/experiments.md.
sequence: shift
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
    target_dims: [ring.strain.twist, ring.strain.proximal]
    actuators: [thumb.scaffold.2, thumb.scaffold.3, little.proximal, little.distal]
    threshold: 0.018  # hand v2.2: at 0.015 the 5.5 and 6 cm cubes ended at 0.018-0.021 (object size 6/8) with the cube 7.2-7.9 mm along
    probe_amplitude: 0.02
    max_step: 0.03  # 1.5× the probe: 0.04 overshot at 180–210° and the ring pad slipped; steps as small as the probes crept back at 300°
    patience: 2
    broyden: true
    target_mode: change  # the demonstrated change of Δs, from wherever the skill starts (see docs)
    entry: {contact: [thumb, ring]}
    max_ticks: 300
    memory: memories/shift.npz
tree: shift
