# expect: 19 skills.third.target_from ; schema-accepts: a cross-reference, which validate checks
sequence: x
skills:
  first:
    type: funnel
    demo: {translate_m: 0.01}
    target_dims: [ring.strain.twist]
    actuators: [thumb.tip]
  second:
    type: funnel
    target_from: first
    target_dims: [ring.strain.twist]
    actuators: [thumb.tip]
  third:
    type: funnel
    target_dims: [ring.strain.twist]
    actuators: [thumb.tip]
    # a chain: second shares first's target, third would share second's
    target_from: second
tree: {sequence: [first, second, third]}
scene: {task: cube}  # the task whose names the file uses
