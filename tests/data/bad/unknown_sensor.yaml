# expect: 7 skills.shift.target_dims.0 ; schema-accepts: names are not the schema's to know
sequence: x
skills:
  shift:
    type: funnel
    demo: {translate_m: 0.01, axis: x}
    target_dims: [ring.strain.bend]
    actuators: [thumb.tip]
tree: shift
scene: {task: cube}  # the task whose names the file uses
