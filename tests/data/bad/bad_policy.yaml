# expect: 7 tree.policy
sequence: x
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
tree:
  parallel: [g, g]
  policy: all
scene: {task: cube}  # the task whose names the file uses
