# Teaching the conveyor cell: the paper's training (Behbahani et al., "Episodic Memory Model…",
# Fig. "Training process") with parts from the conveyor: one part that tests good and one that
# tests bad, ending with the arm back at the conveyor's pick end. The demonstration starts
# with a part waiting there (the conveyor is `part_at_end`, the learned trigger); the next
# part rides up while the arm is still at the pick end. The arm goes in and out of the tester
# through its door (the tester's `front` slot). The cell's tester gives `positive` then
# `negative`. Teach it with (episodic-conveyor installed):
#   episodic teach cells/conveyor_tending.yaml --app conveyor_tending \
#       --script cells/conveyor_tending.teach.yaml --headless
format: 1
jog_speed: 100
jitter: 0
steps:
  # --- part 1: pick, load the tester, test (positive), sort into good
  - jog: {arm: left, to: {element: conveyor, slot: next_part}}
  - grip: {arm: left, do: close}
  - command: {element: tester, do: open_door}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: tester}}
  - grip: {arm: left, do: open}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: home}
  - command: {element: tester, do: close_door}
  - command: {element: tester, do: start_test}
  - wait: {element: tester, state: [result_positive, result_negative], timeout: 30}
  - command: {element: tester, do: open_door}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: tester}}
  - grip: {arm: left, do: close}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: good, slot: next_free}}
  - grip: {arm: left, do: open}
  - command: {element: tester, do: close_door}
  # --- part 2: the same, the test is negative, sort into bad
  - jog: {arm: left, to: {element: conveyor, slot: next_part}}
  - grip: {arm: left, do: close}
  - command: {element: tester, do: open_door}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: tester}}
  - grip: {arm: left, do: open}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: home}
  - command: {element: tester, do: close_door}
  - command: {element: tester, do: start_test}
  - wait: {element: tester, state: [result_positive, result_negative], timeout: 30}
  - command: {element: tester, do: open_door}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: tester}}
  - grip: {arm: left, do: close}
  - jog: {arm: left, to: {element: tester, slot: front}}
  - jog: {arm: left, to: {element: bad, slot: next_free}}
  - grip: {arm: left, do: open}
  - command: {element: tester, do: close_door}
  # --- back at the conveyor's pick end, where the next part waits: the loop closes here
  - jog: {arm: left, to: {element: conveyor, slot: next_part}}
