# expect: 3 colour
sequence: x
colour: blue
tree: a
skills:
  a: {type: open_loop, steps: [{set: {palm: 0.1}}]}
scene: {task: cube}  # the task whose names the file uses
