# expect: 13 skills.a.demo ; schema-accepts: depends on scene.task
sequence: x
scene:
  task: linear
  sensors: [s.a]
  actuators: [p]
  jacobian: [[1.0]]
skills:
  a:
    type: funnel
    target_dims: [s.a]
    actuators: [p]
    demo: {push_n: 1.0, axis: x}
tree: a
