# The paper's cube reconfiguration (Sec. V-F, Fig. 6): clamp → spin → shift → gait.
# Each feedback skill's target is the last deformation of a demonstration (the operator moves the
# cube with the actuation held); `funnels run` records any missing demonstration before it starts.
sequence: cube_reconfiguration
scene:
  task: cube
  cube_width_m: 0.045
  palm_inclination_deg: 0
  disabled_actuators: []
control:
  rate_hz: 5
  max_jacobians: 5
  max_ticks: 600
skills:
  clamp:
    # squeeze the cube between thumb and middle and ring fingers: the operator presses it into them
    type: funnel
    demo: {push_n: 1.5, axis: y, over_s: 1.5}
    target_dims: [middle.strain.proximal, middle.strain.distal, ring.strain.proximal, ring.strain.distal]
    actuators: [thumb.tip, thumb.scaffold.1]
    threshold: 0.01
    entry: {contact: [thumb, ring]}
    memory: memories/cube.clamp.npz
  spin:
    # counter-clockwise about the palm normal: the thumb rolls and swings, the fingers twist with it
    type: funnel
    demo: {rotate_deg: 90, axis: z, over_s: 3.0}
    target_dims: [ring.strain.twist, ring.strain.lateral, middle.strain.twist, thumb.strain.twist]
    actuators: [thumb.scaffold.2, thumb.scaffold.3, thumb.tip, index.proximal, index.distal]
    threshold: 0.03
    entry: {contact: [thumb, ring]}
    memory: memories/cube.spin.npz
  shift:
    # towards the little finger: the ring finger's four strains as target; thumb and little finger move
    type: funnel
    demo: {translate_m: 0.01, axis: x, over_s: 2.0}
    target_dims: [ring.strain.*]
    actuators: [thumb.tip, thumb.scaffold.1, thumb.scaffold.2, thumb.scaffold.3, little.proximal, little.distal]
    threshold: 0.008
    entry: {contact: [thumb, ring]}
    memory: memories/cube.shift.npz
  gait:
    # open loop: deflate both ring-finger compartments, the cube passes to the little finger
    type: open_loop
    steps: [{set: {ring.proximal: 0.0, ring.distal: 0.0}, over_s: 1.0, hold_s: 0.6}]
tree:
  sequence: [clamp, spin, shift, gait]
