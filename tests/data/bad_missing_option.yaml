format: 1
name: missing_option
size: [400, 300]
elements:
  infeed:
    kind: tray
    rows: 2
