# expect: 9 skills.shift.target_mode
sequence: x
skills:
  shift:
    type: funnel
    demo: {translate_m: 0.01, axis: x}
    target_dims: [ring.strain.*]
    actuators: [thumb.tip]
    target_mode: relative
tree: shift
scene: {task: cube}  # the task whose names the file uses
