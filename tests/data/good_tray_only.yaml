format: 1
name: tray_only
size: [400, 300]
elements:
  infeed: {kind: tray, at: [200, 150]}
