# expect: 3 tree.include ; schema-accepts: references across the file or to other files
sequence: b
tree: {include: include_cycle_a.yaml}
scene: {task: cube}  # the task whose names the file uses
