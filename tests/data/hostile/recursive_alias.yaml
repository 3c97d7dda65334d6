# expect: a recursive alias, refused
sequence: loop
scene: &s
  task: cube
  more: *s
tree: x
