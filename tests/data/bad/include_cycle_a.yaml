# expect: 3 tree.include
sequence: a
tree: {include: include_cycle_b.yaml}
