# expect: 9 skills.shift.thresold
sequence: x
skills:
  shift:
    type: funnel
    demo: {translate_m: 0.01, axis: x}
    target_dims: [ring.strain.*]
    actuators: [thumb.tip]
    thresold: 0.05
tree: shift
scene: {task: cube}  # the task whose names the file uses
