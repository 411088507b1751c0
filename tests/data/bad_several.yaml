format: 1
name: several
size: [400, 300]
elements:
  infeed: {kind: tray, at: [200, 150], rows: two}
  belt: {kind: conveyor}
