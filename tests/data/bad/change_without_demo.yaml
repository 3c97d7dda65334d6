# expect: 4 skills.shift
sequence: x
skills:
  shift:
    type: funnel
    target: {ring.strain.twist: 0.1}
    target_dims: [ring.strain.twist]
    actuators: [thumb.tip]
    target_mode: change
tree: shift
scene: {task: cube}  # the task whose names the file uses
