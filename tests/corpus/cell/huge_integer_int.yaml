format: 1
name: machine_tending
description: >-
  A YuMi tends a test machine: parts from the infeed tray go into the tester, then into the
  good or the bad tray by their result; the bin takes overflow. Everything is laid out for
  the left arm; the right arm waits at its home on the right.
size: [1200, 800]
elements:
  yumi:     {kind: yumi, at: [600, 0], heading: 90, home: {left: [450, 330], right: [1000, 250]}}
  infeed:   {kind: tray, at: [160, 280], rows: 10000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000, cols: 3, pitch: 60, parts: full}
  tester:   {kind: test_machine, at: [185, 520], size: [360, 170], test_time: 3.0,
             outcomes: [positive, negative]}
  good:     {kind: tray, at: [580, 380], rows: 2, cols: 3, pitch: 60, parts: empty}
  bad:      {kind: tray, at: [800, 330], rows: 2, cols: 3, pitch: 60, parts: empty}
  overflow: {kind: bin, at: [90, 110], size: [120, 120]}
