cmake_minimum_required(VERSION 3.20)
project(azimuth_consumer LANGUAGES CXX)
find_package(azimuth 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE azimuth::core)
# The host libraries too: the live path (the last of them, with the most dependencies).
add_executable(consumer_live live.cpp)
target_link_libraries(consumer_live PRIVATE azimuth::live)
