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
