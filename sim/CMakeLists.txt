find_package(yaml-cpp REQUIRED)
find_package(Simbody REQUIRED)
find_package(fcl REQUIRED)
gridwalk_library(sim SOURCES src/scene.cpp src/renderer.cpp src/physics.cpp src/gate_simulation.cpp
                 src/courses.cpp src/sweep.cpp src/loop_stages.cpp)
gridwalk_simbody_sources(src/physics.cpp)
target_link_libraries(gridwalk_sim PUBLIC gridwalk::core gridwalk::stereo gridwalk::map gridwalk::loco gridwalk::estimate gridwalk::odometry Eigen3::Eigen
                      PRIVATE yaml-cpp nlohmann_json::nlohmann_json Threads::Threads ${Simbody_LIBRARIES} fcl)
target_include_directories(gridwalk_sim SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(sim_test SOURCES tests/scene_test.cpp tests/renderer_test.cpp tests/courses_test.cpp tests/loop_stages_test.cpp
                LIBS gridwalk::sim gridwalk::loco nlohmann_json::nlohmann_json)
  gridwalk_test(physics_test SOURCES tests/physics_test.cpp tests/simbody_abi_test.cpp
                LIBS gridwalk::sim gridwalk::loco ${Simbody_LIBRARIES})
  target_include_directories(physics_test SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
  gridwalk_simbody_sources(tests/simbody_abi_test.cpp)
  gridwalk_test(gate_sim_test SOURCES tests/gate_simulation_test.cpp LIBS gridwalk::sim gridwalk::loco)
endif()
