format: 1
name: machine_tending
cell: machine_tending
cell_file: cells/machine_tending.yaml
created: '2026-12-17T13:07:36Z'
updated: '2026-12-17T13:07:36Z'
elements:
  bad:
    kind: tray
    machine: tray
  good:
    kind: tray
    machine: tray
  infeed:
    kind: tray
    machine: tray
  tester:
    kind: test_machine
    machine: test_machine
  yumi.left_arm:
    kind: yumi
    machine: yumi_arm
  yumi.left_gripper:
    kind: yumi
    machine: smart_gripper
trigger:
- infeed=full
first: s1
states:
- id: s1
  type: RM
  arm: yumi.left_arm
  label: move left arm → pick from infeed
  do:
  - do: move_to
    element: yumi.left_arm
    target:
      element: infeed
      interaction: pick from
      slot: next_part
  allowed:
  - - infeed
    - giving_object
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - closing
  duration_s: 3.74
  learned_from:
  - episode: 20261217T130732543
    t:
    - 0.01
    - 3.75
- id: s2
  type: GM
  arm: yumi.left_arm
  label: close left gripper
  do:
  - do: close
    element: yumi.left_gripper
  allowed:
  - - infeed
    - giving_object
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - closing
  - - yumi.left_gripper
    - holding
  duration_s: 0.44
  learned_from:
  - episode: 20261217T130732543
    t:
    - 3.6
    - 4.04
  - episode: 20261217T130732543
    t:
    - 29.25
    - 29.69
- id: s3
  type: CMD
  label: 'tester: open_door'
  do:
  - do: move_to
    element: tester
  allowed:
  - - tester
    - ready_to_get
  - - yumi.left_arm
    - moving
  - - yumi.left_gripper
    - holding
  duration_s: 0.5
  learned_from:
  - episode: 20261217T130732543
    t:
    - 4.04
    - 4.54
  - episode: 20261217T130732543
    t:
    - 29.69
    - 30.19
- id: s4
  type: RM
  arm: yumi.left_arm
  label: move left arm → put into tester
  do:
  - do: move_to
    element: yumi.left_arm
    target:
      element: tester
      interaction: put into
    via:
    - - tester
      - front
  allowed:
  - - infeed
    - partial
  - - tester
    - getting_object
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - opening
  duration_s: 3.91
  learned_from:
  - episode: 20261217T130732543
    t:
    - 4.55
    - 8.46
  - episode: 20261217T130732543
    t:
    - 30.2
    - 33.61
- id: s5
  type: GM
  arm: yumi.left_arm
  label: open left gripper
  do:
  - do: open
    element: yumi.left_gripper
  allowed:
  - - tester
    - getting_object
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - open
  - - yumi.left_gripper
    - opening
  duration_s: 0.44
  learned_from:
  - episode: 20261217T130732543
    t:
    - 8.31
    - 8.75
  - episode: 20261217T130732543
    t:
    - 33.46
    - 33.9
- id: s6
  type: RM
  arm: yumi.left_arm
  label: move left arm → home
  do:
  - do: move_to
    element: yumi.left_arm
    target:
      pose: home
    via:
    - - tester
      - front
  allowed:
  - - tester
    - part_loaded
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  duration_s: 3.7
  learned_from:
  - episode: 20261217T130732543
    t:
    - 8.76
    - 12.46
  - episode: 20261217T130732543
    t:
    - 33.91
    - 37.61
- id: s7
  type: CMD
  label: 'tester: close_door'
  do:
  - do: close_door
    element: tester
  allowed:
  - - tester
    - machine_full
  - - tester
    - test_running
  - - yumi.left_arm
    - standstill
  duration_s: 0.5
  learned_from:
  - episode: 20261217T130732543
    t:
    - 12.31
    - 12.81
  - episode: 20261217T130732543
    t:
    - 37.46
    - 37.96
- id: s8
  type: CMD
  label: 'tester: start_test'
  do:
  - do: start_test
    element: tester
  allowed:
  - - tester
    - machine_full
  - - tester
    - result_negative
  - - tester
    - result_positive
  - - tester
    - test_running
  duration_s: 0.0
  learned_from:
  - episode: 20261217T130732543
    t:
    - 12.81
    - 12.81
  - episode: 20261217T130732543
    t:
    - 37.96
    - 37.96
- id: s9
  type: SS
  label: wait for tester
  do:
  - do: wait
  allowed:
  - - tester
    - machine_full
  - - tester
    - result_negative
  - - tester
    - result_positive
  - - tester
    - test_running
  duration_s: 3.0
  learned_from:
  - episode: 20261217T130732543
    t:
    - 12.81
    - 15.81
  - episode: 20261217T130732543
    t:
    - 37.96
    - 40.96
- id: s10
  type: CMD
  label: 'tester: open_door'
  do:
  - do: open_door
    element: tester
  allowed:
  - - tester
    - ready_to_give
  - - tester
    - result_positive
  - - yumi.left_arm
    - moving
  duration_s: 0.5
  learned_from:
  - episode: 20261217T130732543
    t:
    - 15.81
    - 16.31
- id: s11
  type: RM
  arm: yumi.left_arm
  label: move left arm → take from tester
  do:
  - do: move_to
    element: yumi.left_arm
    target:
      element: tester
      interaction: take from
    via:
    - - tester
      - front
  allowed:
  - - tester
    - giving_object
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - closing
  duration_s: 3.7
  learned_from:
  - episode: 20261217T130732543
    t:
    - 16.32
    - 20.02
- id: s12
  type: GM
  arm: yumi.left_arm
  label: close left gripper
  do:
  - do: close
    element: yumi.left_gripper
  allowed:
  - - tester
    - giving_object
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - closing
  - - yumi.left_gripper
    - holding
  duration_s: 0.44
  learned_from:
  - episode: 20261217T130732543
    t:
    - 19.87
    - 20.31
- id: s13
  type: RM
  arm: yumi.left_arm
  label: move left arm → place into good
  do:
  - do: move_to
    element: yumi.left_arm
    target:
      element: good
      interaction: place into
      slot: next_free
    via:
    - - tester
      - front
  allowed:
  - - good
    - getting_object
  - - tester
    - ready_to_get
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - opening
  duration_s: 4.4
  learned_from:
  - episode: 20261217T130732543
    t:
    - 20.32
    - 24.72
- id: s14
  type: GM
  arm: yumi.left_arm
  label: open left gripper
  do:
  - do: open
    element: yumi.left_gripper
  allowed:
  - - good
    - getting_object
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - open
  - - yumi.left_gripper
    - opening
  duration_s: 0.44
  learned_from:
  - episode: 20261217T130732543
    t:
    - 24.57
    - 25.01
- id: s15
  type: CMD
  label: 'tester: close_door'
  do:
  - do: close_door
    element: tester
  allowed:
  - - tester
    - machine_empty
  - - yumi.left_arm
    - moving
  - - yumi.left_gripper
    - open
  duration_s: 0.5
  learned_from:
  - episode: 20261217T130732543
    t:
    - 25.01
    - 25.51
  - episode: 20261217T130732543
    t:
    - 52.37
    - 52.87
- id: s16
  type: RM
  arm: yumi.left_arm
  label: move left arm → pick from infeed
  do:
  - do: move_to
    element: yumi.left_arm
    target:
      element: infeed
      interaction: pick from
      slot: next_part
  allowed:
  - - bad
    - partial
  - - good
    - partial
  - - infeed
    - giving_object
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - closing
  duration_s: 5.37
  learned_from:
  - episode: 20261217T130732543
    t:
    - 25.52
    - 29.4
  - episode: 20261217T130732543
    t:
    - 52.88
    - 58.25
- id: s25
  type: CMD
  label: 'tester: open_door'
  do:
  - do: open_door
    element: tester
  allowed:
  - - tester
    - ready_to_give
  - - tester
    - result_negative
  - - yumi.left_arm
    - moving
  duration_s: 0.5
  learned_from:
  - episode: 20261217T130732543
    t:
    - 40.96
    - 41.46
- id: s26
  type: RM
  arm: yumi.left_arm
  label: move left arm → take from tester
  do:
  - do: move_to
    element: yumi.left_arm
    target:
      element: tester
      interaction: take from
    via:
    - - tester
      - front
  allowed:
  - - tester
    - giving_object
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - closing
  duration_s: 3.7
  learned_from:
  - episode: 20261217T130732543
    t:
    - 41.47
    - 45.17
- id: s27
  type: GM
  arm: yumi.left_arm
  label: close left gripper
  do:
  - do: close
    element: yumi.left_gripper
  allowed:
  - - tester
    - giving_object
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - closing
  - - yumi.left_gripper
    - holding
  duration_s: 0.44
  learned_from:
  - episode: 20261217T130732543
    t:
    - 45.02
    - 45.46
- id: s28
  type: RM
  arm: yumi.left_arm
  label: move left arm → place into bad
  do:
  - do: move_to
    element: yumi.left_arm
    target:
      element: bad
      interaction: place into
      slot: next_free
    via:
    - - tester
      - front
  allowed:
  - - bad
    - getting_object
  - - tester
    - ready_to_get
  - - yumi.left_arm
    - moving
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - opening
  duration_s: 6.61
  learned_from:
  - episode: 20261217T130732543
    t:
    - 45.47
    - 52.08
- id: s29
  type: GM
  arm: yumi.left_arm
  label: open left gripper
  do:
  - do: open
    element: yumi.left_gripper
  allowed:
  - - bad
    - getting_object
  - - yumi.left_arm
    - standstill
  - - yumi.left_gripper
    - open
  - - yumi.left_gripper
    - opening
  duration_s: 0.44
  learned_from:
  - episode: 20261217T130732543
    t:
    - 51.93
    - 52.37
transitions:
- from: s1
  to: s2
  when:
  - infeed=giving_object
- from: s2
  to: s3
  when:
  - yumi.left_gripper=holding
- from: s3
  to: s4
  when:
  - tester=ready_to_get
- from: s4
  to: s5
  when:
  - tester=getting_object
- from: s5
  to: s6
  when:
  - yumi.left_gripper=open
- from: s6
  to: s7
  when: []
- from: s7
  to: s8
  when:
  - tester=machine_full
- from: s8
  to: s9
  when:
  - tester=test_running
- from: s9
  to: s10
  when:
  - tester=result_positive
- from: s9
  to: s25
  when:
  - tester=result_negative
- from: s10
  to: s11
  when:
  - tester=ready_to_give
- from: s11
  to: s12
  when:
  - tester=giving_object
- from: s12
  to: s13
  when:
  - yumi.left_gripper=holding
- from: s13
  to: s14
  when:
  - good=getting_object
- from: s14
  to: s15
  when:
  - yumi.left_gripper=open
- from: s15
  to: s16
  when:
  - tester=machine_empty
- from: s16
  to: s2
  when:
  - infeed=giving_object
- from: s25
  to: s26
  when:
  - tester=ready_to_give
- from: s26
  to: s27
  when:
  - tester=giving_object
- from: s27
  to: s28
  when:
  - yumi.left_gripper=holding
- from: s28
  to: s29
  when:
  - bad=getting_object
- from: s29
  to: s15
  when:
  - yumi.left_gripper=open
allowed_extra: {}
episodes:
- episodes/20261217T130732543.jsonl
