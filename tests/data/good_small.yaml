format: 1
name: small
size: [1200, 800]
elements:
  yumi: {kind: yumi, at: [600, 0], heading: 90, home: {left: [450, 330], right: [1000, 150]}}
  infeed: {kind: tray, at: [330, 430], rows: 2, cols: 3, pitch: 60, parts: full}
  tester: {kind: test_machine, at: [870, 330], test_time: 3.0, outcomes: [positive, negative]}
  overflow: {kind: bin, at: [200, 560], size: [120, 120]}
