# Learning tests of airs::rl (TD3/DDPG, DQN, VAE, TD3-VAE): small problems
# defined in the test, fixed seeds, each policy must beat a uniform random
# one by a stated margin. No DDS; about a minute on 2 cores in all.
airs_add_gtest(learning_rl learning SOURCES test_learning.cpp LIBS airs::rl)
airs_add_gtest(learning_trainer learning SOURCES test_trainer.cpp LIBS airs::trainer yaml-cpp)
# The flat and the reference update implementations agree bit for bit (a few seconds).
airs_add_gtest(learning_update_impl learning SOURCES test_update_impl.cpp LIBS airs::rl)
# The branching DQN head (learning.dqn.action_space: branching) against the flat one (about 10 s).
airs_add_gtest(learning_dqn_branching learning SOURCES test_dqn_branching.cpp
               LIBS airs::rl airs::long_agent_core yaml-cpp)
# The Python loader of docs/topics.md (json + numpy) on the policies as the
# learner exports them, against the agents' C++ DenseNet (a few seconds).
add_executable(policy_export policy_export.cpp)
target_link_libraries(policy_export PRIVATE airs::rl nlohmann_json::nlohmann_json)
airs_set_warnings(policy_export)
if(AIRS_CHECK_PYTHON)  # a Python 3 with numpy (tests/system/CMakeLists.txt)
  add_test(NAME learning.policy_numpy
           COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/policy_numpy_test.py
                   --export $<TARGET_FILE:policy_export> --doc ${PROJECT_SOURCE_DIR}/docs/topics.md
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/policy_numpy)
  set_tests_properties(learning.policy_numpy PROPERTIES LABELS learning TIMEOUT 120)
endif()
