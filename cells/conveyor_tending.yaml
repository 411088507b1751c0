# Machine tending with parts arriving on a conveyor instead of the infeed tray. The belt comes
# in from the left edge of the table and stops a part at its pick end, within the left arm's
# reach where the infeed tray was; the tester, the good and bad trays and the bin are those of
# machine_tending.yaml. The next part rides up as soon as one is grasped (spacing / speed is
# 0.24 s, less than the tester's door takes to open), so it waits at the end before the arm
# leaves. Needs the episodic-conveyor plugin.
format: 1
name: conveyor_tending
description: >-
  A YuMi tends a test machine: a conveyor brings six parts one at a time; each goes into the
  tester, then into the good or the bad tray by its result; the bin takes overflow. Everything
  is laid out for the left arm; the right arm waits at its home on the right.
size: [1200, 800]
elements:
  yumi:     {kind: yumi, at: [600, 0], heading: 90, home: {left: [450, 330], right: [1000, 250]}}
  conveyor: {kind: conveyor, at: [200, 280], heading: 0, length: 176, width: 60, speed: 250,
             feed: 6, spacing: 60}
  tester:   {kind: test_machine, at: [185, 520], size: [360, 170], test_time: 3.0,
             outcomes: [positive, negative]}
  good:     {kind: tray, at: [580, 380], rows: 2, cols: 3, pitch: 60, parts: empty}
  bad:      {kind: tray, at: [800, 330], rows: 2, cols: 3, pitch: 60, parts: empty}
  overflow: {kind: bin, at: [90, 110], size: [120, 120]}
