format: 1
name: bad_option
size: [400, 300]
elements:
  tester: {kind: test_machine, at: [200, 150], outcomes: [positive, maybe]}
