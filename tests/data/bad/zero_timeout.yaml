# expect: 6 tree.ticks
sequence: x
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
tree: {timeout: g,
       ticks: 0}
scene: {task: cube}  # the task whose names the file uses
