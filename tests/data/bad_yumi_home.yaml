format: 1
name: bad_home
size: [1200, 800]
elements:
  yumi: {kind: yumi, at: [600, 0], home: {left: [450, 250], middle: [600, 250]}}
