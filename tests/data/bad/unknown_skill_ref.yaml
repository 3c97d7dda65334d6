# expect: 6 tree.sequence.1 ; schema-accepts: names are not the schema's to know
sequence: x
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
tree:
  sequence: [g, spin]
scene: {task: cube}  # the task whose names the file uses
