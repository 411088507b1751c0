# The paper's training (Behbahani et al., "Episodic Memory Model…", Fig. "Training process"):
# one part that tests good and one that tests bad, ending with the arm back at the infeed.
# The arm goes in and out of the tester through its door (the tester's `front` slot).
# The cell's tester gives `positive` then `negative`. Teach it with:
#   episodic teach cells/machine_tending.yaml --app machine_tending \
#       --script cells/machine_tending.teach.yaml --headless
format: 1
jog_speed: [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]
jitter: 0
steps:
  # --- part 1: pick, load the tester, test (positive), sort into good
  - jog: {arm: left, to: {element: infeed, slot: next_part}}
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
  - jog: {arm: left, to: {element: infeed, slot: next_part}}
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
  # --- back at the infeed, ready for the next part: the loop closes here
  - jog: {arm: left, to: {element: infeed, slot: next_part}}
