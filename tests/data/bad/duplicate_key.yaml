# expect: 5 skills.g ; schema-accepts: JSON has no duplicate keys
sequence: x
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
  g: {type: open_loop, steps: [{set: {ring.distal: 0.0}}]}
tree: g
scene: {task: cube}  # the task whose names the file uses
