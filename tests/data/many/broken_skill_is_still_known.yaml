# A skill that fails its schema is reported once; the tree naming it is not blamed for it.
# expect: 8 skills.gait.steps.0.over_s ; 12 tree.sequence.1.subtree
sequence: broken_skill
scene: {task: cube}
skills:
  gait:
    type: open_loop
    steps: [{set: {ring.proximal: 0.0}, over_s: -1}]
tree:
  sequence:
    - gait
    - subtree: missing
