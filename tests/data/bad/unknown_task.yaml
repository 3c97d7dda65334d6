# expect: 4 scene.task
sequence: x
scene:
  task: mujoco_hand
skills:
  hold:
    type: open_loop
    steps: [{set: {thumb.tip: 0.5}}]
tree: hold
