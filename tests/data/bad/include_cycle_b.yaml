# expect: 3 tree.include
sequence: b
tree: {include: include_cycle_a.yaml}
