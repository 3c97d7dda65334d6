# The paper's cube reconfiguration (Sec. V-F). The scene block is read today by `funnels scene`;
# skills and tree follow the shape in DESIGN.md and are executed once the tree executor lands.
sequence: cube_reconfiguration
scene:
  task: cube
  cube_width_m: 0.045
  palm_inclination_deg: 0
  disabled_actuators: []
