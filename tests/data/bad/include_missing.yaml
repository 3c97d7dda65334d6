# expect: 4 tree.sequence.0.include
sequence: x
tree:
  sequence: [{include: nowhere.yaml}]
