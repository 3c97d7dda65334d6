# expect: 4 scene.disabled_actuators.0 ; schema-accepts: names are not the schema's to know
sequence: x
scene:
  disabled_actuators: [thumb.toe]
  task: cube
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
tree: g
