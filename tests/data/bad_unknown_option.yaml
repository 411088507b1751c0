format: 1
name: unknown_option
size: [400, 300]
elements:
  infeed: {kind: tray, at: [200, 150], colour: red}
