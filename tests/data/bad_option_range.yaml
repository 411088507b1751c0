format: 1
name: bad_range
size: [400, 300]
elements:
  infeed: {kind: tray, at: [200, 150], rows: 0}
