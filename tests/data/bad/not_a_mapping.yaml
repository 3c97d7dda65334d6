# expect: 2 (file)
- sequence: x
- tree: a
