# expect: 4 skills.shift
sequence: x
skills:
  shift:
    type: funnel
    target_dims: [ring.strain.*]
    actuators: [thumb.tip]
tree: shift
scene: {task: cube}  # the task whose names the file uses
