# expect: 6 tree
sequence: x
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
tree:
  loop: [g, g]
scene: {task: cube}  # the task whose names the file uses
