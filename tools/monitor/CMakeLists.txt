# airs_monitor: list (discovery), echo (JSON lines) and hz (rate, latency) of
# the contract's topics. Uses airs::ops from tools/record.
add_executable(airs_monitor src/main.cpp src/sample_json.cpp)
target_link_libraries(airs_monitor PRIVATE airs::ops nlohmann_json::nlohmann_json spdlog::spdlog)
airs_set_warnings(airs_monitor)
