# Toolchain file for the host (x86_64 Debian 12, system g++). Selecting it is optional: it only pins
# the compilers so that a host build is explicit in scripts.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER gcc)
set(CMAKE_CXX_COMPILER g++)
