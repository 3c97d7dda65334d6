# One mistake of each kind (schema, tree, names): `validate` reports all of them in one pass.
# expect: 10 skills.shift.threshold ; 19 tree.sequence.1 ; 15 skills.relax.steps.0.set.ring.proximall ; 21 tree.sequence.3
sequence: three_mistakes
scene: {task: cube, grasp: pinch}
skills:
  shift:
    type: funnel
    demo: {translate_m: 0.01}
    target_dims: [ring.strain.twist]
    threshold: -1                       # schema: must be above 0
    actuators: [thumb.scaffold.2]
  relax:
    type: open_loop
    steps:
      - set: {ring.proximall: 0.0}      # names: no such actuator
tree:
  sequence:
    - shift
    - {sequence: [shift], fallback: [shift]}   # tree: two kinds in one node
    - relax
    - nowhere                           # names: no such skill
