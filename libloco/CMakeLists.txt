find_package(Simbody REQUIRED)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(assimp REQUIRED)  # collision meshes' bounds (COLLADA, STL, OBJ, ...)
gridwalk_library(loco SOURCES src/robot_model.cpp src/simbody_robot.cpp src/leg_ik.cpp src/preview_control.cpp src/walk_plan.cpp
                              src/view_control.cpp src/silhouette.cpp src/pattern_generator.cpp
                              src/movable_space.cpp src/step_planner.cpp src/plan_steps.cpp src/lateral_path.cpp src/robot_config.cpp src/mesh_bounds.cpp)
gridwalk_simbody_sources(src/robot_model.cpp src/simbody_robot.cpp)
target_link_libraries(gridwalk_loco PUBLIC gridwalk::core Eigen3::Eigen PRIVATE ${Simbody_LIBRARIES} ${urdfdom_LIBRARIES} yaml-cpp assimp::assimp)
target_include_directories(gridwalk_loco SYSTEM PRIVATE ${Simbody_INCLUDE_DIR} ${urdfdom_INCLUDE_DIRS})
target_compile_definitions(gridwalk_loco
  PRIVATE GRIDWALK_ROBOT_URDF="${PROJECT_SOURCE_DIR}/datasets/robot/gridwalker.urdf"
          GRIDWALK_INSTALLED_ROBOT_URDF="${CMAKE_INSTALL_FULL_DATADIR}/gridwalk/robot/gridwalker.urdf")
install(FILES ${PROJECT_SOURCE_DIR}/datasets/robot/gridwalker.urdf DESTINATION ${CMAKE_INSTALL_DATADIR}/gridwalk/robot)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/datasets/walks DESTINATION ${CMAKE_INSTALL_DATADIR}/gridwalk)
if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(loco_test SOURCES tests/robot_model_test.cpp tests/leg_ik_test.cpp tests/pattern_test.cpp tests/step_planner_test.cpp tests/robot_config_test.cpp LIBS gridwalk::loco)
  target_compile_definitions(loco_test PRIVATE GRIDWALK_ROBOT_URDF="${PROJECT_SOURCE_DIR}/datasets/robot/gridwalker.urdf")
  target_include_directories(loco_test SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
  target_link_libraries(loco_test PRIVATE ${urdfdom_LIBRARIES} Threads::Threads)
endif()
