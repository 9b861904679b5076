# A MoveIt MotionPlanRequest for the scene next to it (joint-space start and goal).
group_name: panda_arm
start_state:
  joint_state:
    name:
    - panda_joint1
    - panda_joint2
    - panda_joint3
    - panda_joint4
    - panda_joint5
    - panda_joint6
    - panda_joint7
    - panda_finger_joint1
    - panda_finger_joint2
    position:
    - 0.5366
    - 1.1144
    - 1.5454
    - -1.3224
    - -0.1725
    - 0.6797
    - 1.04
    - 0.04
    - 0.04
    header:
      frame_id: panda_link0
goal_constraints:
- joint_constraints:
  - joint_name: panda_joint1
    position: -1.8978
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: panda_joint2
    position: 0.6805
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: panda_joint3
    position: -1.0641
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: panda_joint4
    position: -1.306
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: panda_joint5
    position: -2.4871
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: panda_joint6
    position: 3.0051
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: panda_joint7
    position: -0.5279
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
allowed_planning_time: 5.0
planner_id: RRTConnect
