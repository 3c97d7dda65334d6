# expect: 5 (file)
sequence: broken
skills:
  a: {type: open_loop, steps: [{set: {p: 0.1}}
tree: a
scene: {task: cube}  # the task whose names the file uses
