# A separate project that uses the installed kernels: find_package(bracelet) and bracelet::kernels
# (packaging/check_install.sh builds and runs it against a fresh install).
cmake_minimum_required(VERSION 3.20)
project(bracelet_kernels_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(bracelet 0.1 REQUIRED)
add_executable(orient_still main.cpp)
target_link_libraries(orient_still PRIVATE bracelet::kernels)
target_compile_options(orient_still PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)
