# An application outside the driftflow tree, as a user writes one: it finds the installed
# package and links driftflow::driftflow, nothing else.
cmake_minimum_required(VERSION 3.25)
project(golden_check LANGUAGES CXX)

find_package(driftflow 0.1 CONFIG REQUIRED)

add_executable(golden_check main.cpp)
target_link_libraries(golden_check PRIVATE driftflow::driftflow)
