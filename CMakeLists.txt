# RotorFlap: every FMU and the physics library.  Driven by pyproject.toml
# (scikit-build-core) for `pip install .`, or directly by developers:
#   cmake -S . -B build-me && cmake --build build-me -j2   -> build-me/fmus/*.fmu, build-me/lib/
cmake_minimum_required(VERSION 3.18)
project(RotorFlap LANGUAGES C)

option(ROTORFLAP_BUILD_MODEL_FMUS "Build the shipped FMUs (RotorFlap, MulticyclicController) and librfphys" ON)
option(ROTORFLAP_BUILD_TEST_FMUS "Build the test-only FMUs (GlueTest)" OFF)
set(ROTORFLAP_NB 5 CACHE STRING "Number of rotor blades compiled into RotorFlap.fmu")

add_subdirectory(fmu_src)
