# mao-site: site description -> per-host Cyclone configurations and systemd environment files.
add_executable(mao_site main.cpp)
set_target_properties(mao_site PROPERTIES OUTPUT_NAME mao-site)
target_link_libraries(mao_site PRIVATE mao_config CLI11::CLI11)
