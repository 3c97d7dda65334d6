# expect: 3 tree.include ; schema-accepts: references across the file or to other files
sequence: a
tree: {include: include_cycle_b.yaml}
scene: {task: cube}  # the task whose names the file uses
