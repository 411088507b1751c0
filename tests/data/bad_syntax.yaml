format: 1
name: broken
size: [400, 300]
elements:
  infeed: {kind: tray, at: [200, 150]
