# expect: 2 tree
sequence: x
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
scene: {task: cube}  # the task whose names the file uses
