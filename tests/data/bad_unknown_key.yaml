format: 1
name: unknown_key
size: [400, 300]
colour: blue
elements:
  infeed: {kind: tray, at: [200, 150]}
