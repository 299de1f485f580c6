# mao_cosmos_backend: CosmosDrive, the COSMOS DriveBackend of the actuator.
# Included from the top-level CMakeLists.txt (services/mao_actuator/CMakeLists.txt
# is the lead's); to wire it in, link mao_actuator_service to mao_cosmos_backend
# (or move these lines there).
add_library(mao_cosmos_backend ${CMAKE_CURRENT_LIST_DIR}/cosmos_backend.cpp)
target_include_directories(mao_cosmos_backend PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mao_cosmos_backend PUBLIC mao_cosmos_net mao_control)
