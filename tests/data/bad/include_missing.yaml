# expect: 4 tree.sequence.0.include ; schema-accepts: references across the file or to other files
sequence: x
tree:
  sequence: [{include: nowhere.yaml}]
scene: {task: cube}  # the task whose names the file uses
