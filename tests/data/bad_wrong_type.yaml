format: 1
name: wrong_type
size: [400, 300]
elements:
  infeed: {kind: tray, at: [200, 150], rows: two}
