# A downstream project that uses only the installed dynojepp package.
cmake_minimum_required(VERSION 3.18)
project(dynojepp_consumer LANGUAGES CXX)

find_package(dynojepp 0.1 CONFIG REQUIRED)

add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE dynojepp::dynojepp)
