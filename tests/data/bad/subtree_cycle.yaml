# expect: 6 subtrees.a ; schema-accepts: references across the file or to other files
sequence: x
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
subtrees:
  a: {sequence: [g, b]}
  b: {sequence: [a]}
tree: a
scene: {task: cube}  # the task whose names the file uses
