# expect: 4 scene.cube_width_m
sequence: x
scene:
  cube_width_m: 0.2
  task: cube
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
tree: g
