# expect: 15 skills.follow.target_from ; schema-accepts: a cross-reference, which validate checks
sequence: x
skills:
  given:
    type: funnel
    target: {ring.strain.twist: 0.1}
    target_dims: [ring.strain.twist]
    actuators: [thumb.tip]
  follow:
    type: funnel
    target_dims: [ring.strain.twist]
    actuators: [thumb.tip]
    # `given` has an explicit target and no demonstration to share
    max_ticks: 10
    target_from: given
tree: {sequence: [given, follow]}
scene: {task: cube}  # the task whose names the file uses
