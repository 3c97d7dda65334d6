# expect: 6 skills.spin.demo
sequence: x
skills:
  spin:
    type: funnel
    demo: {translate_m: 0.01, rotate_deg: 90, axis: z}
    target_dims: [ring.strain.twist]
    actuators: [thumb.scaffold.3]
tree: spin
scene: {task: cube}  # the task whose names the file uses
