cmake_minimum_required(VERSION 3.8)
project(inhand_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/StepActions.msg"
  "msg/GraspSequence.msg"
  "msg/GraspCandidate.msg"
  "msg/RankedGrasp.msg"
  "msg/Outcome.msg"
  "msg/ModelUpdate.msg"
  "srv/PlanGraspSequence.srv"
  "srv/RankInitialGrasps.srv"
  "srv/ClassifyObject.srv"
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
