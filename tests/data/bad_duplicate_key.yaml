format: 1
name: dup
size: [400, 300]
elements:
  infeed: {kind: tray, at: [200, 150]}
  infeed: {kind: bin, at: [100, 100]}
