"""Robot geometry for the two-arm pick-and-place planner.

Plain functions and frozen values that the planner's geometric predicates
call; nothing here knows about the planner. Start from `workcell.Workcell`
(scene + kinematics + collision checking) and `primitives` (plan_pick,
plan_place, plan_move_hand_away and their apply_* effects).

Modules, one idea each:
  pose          rigid transforms (Pose) and upright object poses
  scene         TOML scene files -> frozen dataclasses; SceneError
  scene_xml     RA-L 2018 benchmark XML scenes -> frozen dataclasses
  meshes        OBJ triangle meshes and their FCL and PyBullet shapes
  state         the immutable geometric state
  world         one PyBullet DIRECT client: FK, IK, limits, fingers
  link_geometry convex hulls of the URDF's collision meshes
  collision     FCL collision checking of one moving arm
  motion        RRT-Connect (OMPL) and straight TCP lines
  grasping      grasp set + sampled yaw -> TCP poses
  placement     region sampling and footprint tests
  witnesses     what a successful predicate found
  primitives    the predicates and their effects
  workcell      scene + world + checker + settings in one value
"""
