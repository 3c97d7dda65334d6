# expect: 8 skills.shift.threshold
sequence: x
skills:
  shift:
    type: funnel
    demo: {translate_m: 0.01, axis: x}
    target_dims: [ring.strain.*]
    threshold: high
    actuators: [thumb.tip]
tree: shift
scene: {task: cube}  # the task whose names the file uses
