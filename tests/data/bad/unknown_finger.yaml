# expect: 9 skills.shift.entry.contact.1 ; schema-accepts: names are not the schema's to know
sequence: x
skills:
  shift:
    type: funnel
    demo: {translate_m: 0.01, axis: x}
    target_dims: [ring.strain.*]
    actuators: [thumb.tip]
    entry: {contact: [thumb, pinky]}
tree: shift
scene: {task: cube}  # the task whose names the file uses
