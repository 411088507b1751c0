format: 1
name: unknown_kind
size: [400, 300]
elements:
  belt: {kind: conveyor, at: [200, 150]}
