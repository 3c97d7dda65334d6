# Table-top sliding (Sec. V-G, Fig. 7): the hand on a Franka Panda presses an object and slides it.
# press: lower the hand (arm.z) until the ring finger's demonstrated deformation is reached, with
# one probed Jacobian of arm.z. slide: the arm moves 50 cm sideways (open loop, arm.x; the paper's
# Fig. 7: "50 cm along a table") while a tracking funnel keeps the same deformation with arm.z and
# the same Jacobian; the table falls away under the slide (6°, 5.3 cm over 50 cm), so without
# feedback the force decays, leaves its band and the contact is lost after about 25 cm.
# `--set scene.object=low|mid|tall` chooses the object (3, 5, 8 cm).
sequence: table_sliding
scene: {task: table, object: mid}
control: {rate_hz: 5, max_ticks: 400}
skills:
  press:
    type: funnel
    demo: {translate_m: -0.035, axis: z, over_s: 1.5}  # the operator lifts the object into the fingers
    target_dims: [ring.strain.proximal, ring.strain.distal]  # what pressing bends; one actuator reaches two
    actuators: [arm.z]
    threshold: 0.04  # hand v2 settles within a period, and so shows the fingertips' stick-slip on the
                     # object's top: pressed by the arm the error comes within 0.035 of the target, then
                     # wanders 0.035–0.08 (0.02, v1's threshold, is never met on v2)
    probe_amplitude: -0.05  # explore downwards first, far enough to press: lifting would lose the contact the
                            # Jacobian needs, and at -0.02 the fingertips hardly touch (0.2 N), so the probe
                            # read stick-slip, not the press (hand v2.2: no progress after 2 Jacobians)
    max_jacobians: 2
    patience: 2  # the arm reaches a new target within one period, the fingers a little later
    memory: memories/table.press.npz
  hold:
    type: funnel
    target_from: press          # the same funnel: press's target and its Jacobian
    target_dims: [ring.strain.proximal, ring.strain.distal]  # what pressing bends; one actuator reaches two
    actuators: [arm.z]
    threshold: 0.01
    probe_amplitude: -0.05  # as press's
    track: true
    patience: 10            # 2 s without progress would probe anew: the test asserts none is needed mid-slide
  sideways:
    type: open_loop
    steps: [{set: {arm.x: 0.954545}, over_s: 20.0}]  # +50 cm (arm.x spans ±55 cm), 2.5 cm/s
tree:
  sequence:
    - press
    - {parallel: [hold, sideways], policy: success_on_one, name: slide}
