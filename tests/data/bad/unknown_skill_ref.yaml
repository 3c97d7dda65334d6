# expect: 6 tree.sequence.1
sequence: x
skills:
  g: {type: open_loop, steps: [{set: {ring.proximal: 0.0}}]}
tree:
  sequence: [g, spin]
