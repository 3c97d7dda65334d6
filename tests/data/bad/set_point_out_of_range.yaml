# expect: 4 skills.g.steps.0.set.ring.proximal
sequence: x
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 1.5}}]}
tree: g
scene: {task: cube}  # the task whose names the file uses
