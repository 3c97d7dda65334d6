sequence: pad_squeeze
scene: {task: pad, stiffness: 2.0}
control: {rate_hz: 5, max_ticks: 200}
skills:
  squeeze:
    type: funnel
    target: {pad.squeeze: 0.6, pad.shear: 0.1}
    target_dims: [pad.*]
    actuators: [left, right]
    threshold: 0.01
tree:
  sequence: [squeeze]
