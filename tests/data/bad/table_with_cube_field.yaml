# expect: 5 scene.palm_inclination_deg
sequence: x
scene:
  task: table
  palm_inclination_deg: 30
skills:
  hold:
    type: open_loop
    steps: [{set: {arm.z: 0.5}}]
tree: hold
